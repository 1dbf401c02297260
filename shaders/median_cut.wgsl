// Median cut lighting: Lo = sum_k f(v, l_k) E_k max(0, n . l_k) V(x, l_k),
// one shadow ray per light facing the surface (lighting.wgsl calls it).
//
// Interleaved sampling (Keller & Heidrich 2001): with I = light_interleave,
// pixel sample g evaluates the lights k with k mod I = (g + r) mod I, r a
// rotation shared by runs of 8 pixels (interleave_rotation), each weighted
// by I. Over I consecutive samples every light is evaluated exactly once,
// at one of the pixel's
// sub-pixel positions, so the pixel's average is the full light sum (exact
// on a flat, unshadowed surface) with n shadow rays per pixel instead of
// n x I. I = 1 evaluates every light at every sample. With the energy
// allocation (params.light_draws > 0) the loop runs over draw slots, each a
// light drawn in proportion to its energy and weighted (lights.wgsl).

// The radiance this sample's lights of the dispatch's chunk reflect,
// weighted by the stride, with one shadow ray toward each light faced.
fn lights_radiance(at: ShadePoint, shadow_rays: ptr<function, u32>) -> vec3f {
    var radiance = vec3f(0.0);
    for (var k = first_light(at.sample, at.rotation, at.stride); k < params.light_end; k += at.stride) {
        let drawn = light_of_slot(k, at.jitter);
        let light = lights[drawn.index];
        let cos_theta = dot(at.surface.normal, light.direction);
        if (cos_theta <= 0.0) {
            continue;
        }
        *shadow_rays += 1u;
        if (!occluded(at.surface.origin, light.direction, 0.0, T_INF)) {
            var f = brdf(at.surface, light.direction);
            if (params.specular_map != 0u) {
                f = brdf_diffuse(at.surface, light.direction);
            }
            radiance += drawn.weight * f * light.irradiance * cos_theta;
        }
    }
    return f32(at.stride) * radiance;
}

// With params.specular_map (`--specular environment`): the specular lobe
// from one sample of its own (GGX visible normals) per camera sample,
// looking up the map, with a shadow ray: f_s L cos / pdf_s, where f_s is
// brdf() less its diffuse lobe. An unbiased estimate of the specular part
// of the environment lighting; the lights keep the diffuse part.
fn specular_from_map(at: ShadePoint, shadow_rays: ptr<function, u32>) -> vec3f {
    let surface = at.surface;
    if (params.specular_map == 0u || surface.model == MODEL_LAMBERTIAN || !at.first_chunk) {
        return vec3f(0.0);
    }
    var rng = pcg_hash(at.rng ^ 0x68e31da4u);
    let l = sample_specular(surface, vec2f(rng_next(&rng), rng_next(&rng)));
    let cos_l = dot(surface.normal, l);
    let pdf = specular_pdf(surface, l);
    if (cos_l <= 0.0 || pdf <= 0.0) {
        return vec3f(0.0);
    }
    *shadow_rays += 1u;
    if (occluded(surface.origin, l, 0.0, T_INF)) {
        return vec3f(0.0);
    }
    let specular = brdf(surface, l) - brdf_diffuse(surface, l);
    return specular * background(l) * (cos_l / pdf);
}
