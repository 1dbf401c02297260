// Environment lighting, the ground truth: Lo = integral of f(v, w)
// L(w) max(0, n . w) V(x, w) dw. Per camera sample, one importance sample
// of the map (luminance x sin theta) and one shadow ray; with params.mis,
// also one sample of the BRDF (sample_brdf: cosine for the diffuse lobe,
// GGX visible normals for the specular one) and its shadow ray, the two
// combined by the power heuristic (Veach 1997; pbrt-v4's LightSampler +
// BSDF sampling), which tames the map sampling's noise on surfaces that
// face away from its bright parts and on glossy ones. Estimates add up over
// dispatches; the host divides by the samples taken, so the average is
// exact at any point.
//
// With lights uploaded beside the map (params.light_count > 0: a sun split
// from its map, the map its residual), each is added as a delta light with
// one shadow ray, interleaved over the samples and chunked over dispatches
// as in median_cut.wgsl; delta lights need no MIS. Only the first chunk
// adds the map's samples, the background and the coverage.

fn environment_radiance(at: ShadePoint, shadow_rays: ptr<function, u32>) -> vec3f {
    let surface = at.surface;
    var radiance = vec3f(0.0);
    if (params.light_count > 0u) {
        radiance += lights_radiance(at, shadow_rays);
    }
    if (!at.first_chunk) {
        return radiance;
    }
    let mis = params.mis != 0u;
    // Under MIS, the compensated distribution (envmap.wgsl's env_tables).
    let tables = env_tables(mis);
    var rng = at.rng;
    // The map's strategy.
    let light = sample_environment(&rng, tables);
    let cos_light = dot(surface.normal, light.direction);
    if (cos_light > 0.0 && light.pdf > 0.0) {
        *shadow_rays += 1u;
        if (!occluded(surface.origin, light.direction, 0.0, T_INF)) {
            var weight = 1.0;
            if (mis) {
                weight = power_heuristic(light.pdf, brdf_pdf(surface, light.direction));
            }
            radiance += brdf(surface, light.direction) * light.radiance * (weight * cos_light / light.pdf);
        }
    }
    // The BRDF's strategy: f L cos / pdf, weighted.
    if (mis) {
        let uc = vec2f(rng_next(&rng), rng_next(&rng));
        let lobe = rng_next(&rng);
        let d = sample_brdf(surface, uc, lobe);
        let cos_d = dot(surface.normal, d);
        let pdf = brdf_pdf(surface, d);
        if (cos_d > 0.0 && pdf > 0.0) {
            *shadow_rays += 1u;
            if (!occluded(surface.origin, d, 0.0, T_INF)) {
                let weight = power_heuristic(pdf, environment_pdf(d, tables));
                radiance += brdf(surface, d) * background(d) * (weight * cos_d / pdf);
            }
        }
    }
    return radiance;
}
