// Environment lighting, the ground truth: Lo = integral of albedo / pi
// L(w) max(0, n . w) V(x, w) dw, one importance sample of the map (and one
// shadow ray) per camera sample. Estimates add up over dispatches; the host
// divides by the samples taken, so the average is exact at any point.

@compute @workgroup_size(64, 1, 1)
fn environment(@builtin(global_invocation_id) gid: vec3u) {
    let pixel = pixel_index(gid);
    if (pixel == NO_HIT) {
        return;
    }
    let x = gid.x;
    let y = gid.y + params.row_offset;
    var sum = vec4f(0.0);
    var shadow_rays = 0u;
    for (var s = 0u; s < params.samples; s++) {
        var rng = rng_seed(pixel, params.first_sample + s, params.seed);
        let ray = camera_ray(x, y, &rng);
        let hit = trace_closest(ray.origin, ray.direction, 0.0, T_INF);
        if (hit.triangle == NO_HIT) {
            sum += vec4f(background(ray.direction), 0.0);
            continue;
        }
        let surface = surface_at(hit, ray.direction);
        let u = vec2f(rng_next(&rng), rng_next(&rng));
        let light = sample_environment(u);
        let cos_theta = dot(surface.normal, light.direction);
        var radiance = vec3f(0.0);
        if (cos_theta > 0.0 && light.pdf > 0.0) {
            shadow_rays += 1u;
            if (!occluded(surface.origin, light.direction, 0.0, T_INF)) {
                radiance = surface.albedo * INV_PI * light.radiance * (cos_theta / light.pdf);
            }
        }
        sum += vec4f(radiance, 1.0);
    }
    count_shadow_rays(shadow_rays);
    accumulator.pixels[pixel] += sum;
}
