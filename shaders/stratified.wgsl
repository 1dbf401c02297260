// Stratified lighting: the median cut regions as strata of the map. For
// each camera sample, one direction is drawn inside each region from the
// map's own distribution restricted to it (sample_region), with one shadow
// ray, and weighted by 1 / pdf:
//
//   Lo = albedo / pi * sum_k L(w_k) max(0, n . w_k) V(x, w_k) / pdf_k(w_k)
//
// Each term estimates the region's share of the lighting integral without
// bias, so the sum converges to the environment ground truth, while
// stratifying over the regions removes most of importance sampling's
// noise. The regions are interleaved over the pixel's samples as in
// median_cut.wgsl (each weighted by the stride), and chunked the same way.

@compute @workgroup_size(64, 1, 1)
fn stratified(@builtin(global_invocation_id) gid: vec3u) {
    let pixel = pixel_index(gid);
    if (pixel == NO_HIT) {
        return;
    }
    // Only the first chunk of lights adds the background and the coverage.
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
        let surface = surface_at(camera.hit, camera.direction);
        var radiance = vec3f(0.0);
        for (var k = first_light(sample, rotation, stride); k < params.light_end; k += stride) {
            let light = lights[k];
            if (light.mass <= 0.0) {
                continue;
            }
            // Random numbers of their own per region, the same whichever
            // chunk the region falls in.
            var rng = pcg_hash(camera.rng ^ pcg_hash(k));
            let u = vec2f(rng_next(&rng), rng_next(&rng));
            let d = sample_region(light, u);
            let cos_theta = dot(surface.normal, d.direction);
            if (cos_theta <= 0.0 || d.pdf <= 0.0) {
                continue;
            }
            shadow_rays += 1u;
            if (!occluded(surface.origin, d.direction, 0.0, T_INF)) {
                radiance += d.radiance * (cos_theta / d.pdf);
            }
        }
        sum += vec4f(surface.albedo * INV_PI * f32(stride) * radiance, select(0.0, 1.0, first_chunk));
    }
    count_shadow_rays(shadow_rays);
    accumulator.pixels[pixel] += sum;
}
