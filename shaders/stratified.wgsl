// Stratified lighting: the median cut regions as strata of the map. For
// each camera sample, one direction is drawn inside each region from the
// map's own distribution restricted to it (sample_region), with one shadow
// ray, and weighted by 1 / pdf:
//
//   Lo = sum_k f(v, w_k) L(w_k) max(0, n . w_k) V(x, w_k) / pdf_k(w_k)
//
// Each term estimates the region's share of the lighting integral without
// bias, so the sum converges to the environment ground truth, while
// stratifying over the regions removes most of importance sampling's
// noise. The regions are interleaved over the pixel's samples as in
// median_cut.wgsl (each weighted by the stride), and chunked the same way
// (lighting.wgsl calls it); with the energy allocation the loop runs over
// draw slots, each a region drawn by its mass (then the estimate is the
// map's own importance sample, stratified by the regions).

fn stratified_radiance(at: ShadePoint, shadow_rays: ptr<function, u32>) -> vec3f {
    let surface = at.surface;
    var radiance = vec3f(0.0);
    for (var k = first_light(at.sample, at.rotation, at.stride); k < params.light_end; k += at.stride) {
        // With the energy allocation, a region drawn by its mass (lights.wgsl).
        let drawn = light_of_slot(k, at.jitter);
        let light = lights[drawn.index];
        if (light.mass <= 0.0) {
            continue;
        }
        // Random numbers of their own per region, the same whichever
        // chunk the region falls in.
        var rng = pcg_hash(at.rng ^ pcg_hash(k));
        let u = vec4f(rng_next(&rng), rng_next(&rng), rng_next(&rng), rng_next(&rng));
        let d = sample_region(light, u);
        let cos_theta = dot(surface.normal, d.direction);
        if (cos_theta <= 0.0 || d.pdf <= 0.0) {
            continue;
        }
        *shadow_rays += 1u;
        if (!occluded(surface.origin, d.direction, 0.0, T_INF)) {
            radiance += drawn.weight * brdf(surface, d.direction) * d.radiance * (cos_theta / d.pdf);
        }
    }
    return f32(at.stride) * radiance;
}
