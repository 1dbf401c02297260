// Environment lighting, the ground truth: Lo = integral of albedo / pi
// L(w) max(0, n . w) V(x, w) dw. Per camera sample, one importance sample
// of the map (luminance x sin theta) and one shadow ray; with params.mis,
// also one cosine-weighted sample of the hemisphere and its shadow ray,
// the two combined by the power heuristic (Veach 1997; pbrt-v4's
// LightSampler + BSDF sampling), which tames the map sampling's noise on
// surfaces that face away from its bright parts. Estimates add up over
// dispatches; the host divides by the samples taken, so the average is
// exact at any point.
//
// With lights uploaded beside the map (params.light_count > 0: a sun split
// from its map, the map its residual), each is added as a delta light with
// one shadow ray, interleaved over the samples and chunked over dispatches
// as in median_cut.wgsl; delta lights need no MIS. Only the first chunk
// adds the map's samples, the background and the coverage.

// The power heuristic's weight of a strategy of density a against b.
fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    let b2 = b * b;
    if (a2 + b2 <= 0.0) {
        return 0.0;
    }
    return a2 / (a2 + b2);
}

// A cosine-weighted direction about the unit normal n (Malley's method, in
// the orthonormal basis of Duff et al. 2017); its density is cos / pi.
fn sample_cosine(n: vec3f, u: vec2f) -> vec3f {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = vec3f(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bt = vec3f(b, sign + n.y * n.y * a, -n.y);
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    return normalize(r * cos(phi) * t + r * sin(phi) * bt + sqrt(max(0.0, 1.0 - u.x)) * n);
}

@compute @workgroup_size(64, 1, 1)
fn environment(@builtin(global_invocation_id) gid: vec3u) {
    let pixel = pixel_index(gid);
    if (pixel == NO_HIT) {
        return;
    }
    let mis = params.mis != 0u;
    let first_chunk = params.light_offset == 0u;
    let stride = max(params.light_interleave, 1u);
    let rotation = interleave_rotation(pixel, stride);
    var sum = vec4f(0.0);
    var shadow_rays = 0u;
    for (var s = 0u; s < params.samples; s++) {
        let sample = params.first_sample + s;
        let camera = trace_camera(pixel, gid, sample);
        if (camera.hit.triangle == NO_HIT) {
            if (first_chunk) {
                sum += vec4f(background(camera.direction), 0.0);
            }
            continue;
        }
        var rng = camera.rng;
        let surface = surface_at(camera.hit, camera.direction);
        let f = surface.albedo * INV_PI;
        var radiance = vec3f(0.0);
        // The delta lights beside the map.
        if (params.light_count > 0u) {
            var irradiance = vec3f(0.0);
            for (var k = first_light(sample, rotation, stride); k < params.light_end; k += stride) {
                let l = lights[k];
                let cos_l = dot(surface.normal, l.direction);
                if (cos_l > 0.0) {
                    shadow_rays += 1u;
                    if (!occluded(surface.origin, l.direction, 0.0, T_INF)) {
                        irradiance += l.irradiance * cos_l;
                    }
                }
            }
            radiance += f * f32(stride) * irradiance;
        }
        if (!first_chunk) {
            sum += vec4f(radiance, 0.0);
            continue;
        }
        // The map's strategy.
        let u = vec2f(rng_next(&rng), rng_next(&rng));
        let light = sample_environment(u);
        let cos_light = dot(surface.normal, light.direction);
        if (cos_light > 0.0 && light.pdf > 0.0) {
            shadow_rays += 1u;
            if (!occluded(surface.origin, light.direction, 0.0, T_INF)) {
                var weight = 1.0;
                if (mis) {
                    weight = power_heuristic(light.pdf, cos_light * INV_PI);
                }
                radiance += f * light.radiance * (weight * cos_light / light.pdf);
            }
        }
        // The cosine strategy: f L cos / (cos / pi) = albedo L, weighted.
        if (mis) {
            let uc = vec2f(rng_next(&rng), rng_next(&rng));
            let d = sample_cosine(surface.normal, uc);
            let cos_d = dot(surface.normal, d);
            if (cos_d > 0.0) {
                shadow_rays += 1u;
                if (!occluded(surface.origin, d, 0.0, T_INF)) {
                    let weight = power_heuristic(cos_d * INV_PI, environment_pdf(d));
                    radiance += surface.albedo * background(d) * weight;
                }
            }
        }
        sum += vec4f(radiance, 1.0);
    }
    count_shadow_rays(shadow_rays);
    accumulator.pixels[pixel] += sum;
}
