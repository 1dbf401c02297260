// Median cut lighting: Lo = albedo / pi * sum_k E_k max(0, n . l_k) V(x, l_k),
// one shadow ray per light facing the surface. Camera samples are jittered
// within the pixel (box filter); rays that miss see the environment map.
//
// Interleaved sampling (Keller & Heidrich 2001): with I = light_interleave,
// pixel sample g evaluates the lights k with k = (g + r) mod I, r a rotation
// that differs from pixel to pixel, each weighted by I. Over I consecutive
// samples every light is evaluated exactly once, at one of the pixel's
// sub-pixel positions, so the pixel's average is the full light sum (exact
// on a flat, unshadowed surface) with n shadow rays per pixel instead of
// n x I. I = 1 evaluates every light at every sample.
//
// Each dispatch sums a chunk of the lights, retracing the same camera ray
// (its random numbers depend only on pixel and sample): this bounds the work
// of one invocation, which keeps long light lists under GPU watchdogs and
// works around lavapipe (Mesa 22.3) silently ending very long invocations.

@compute @workgroup_size(64, 1, 1)
fn median_cut(@builtin(global_invocation_id) gid: vec3u) {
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
        var irradiance = vec3f(0.0);
        for (var k = first_light(sample, rotation, stride); k < params.light_end; k += stride) {
            let light = lights[k];
            let cos_theta = dot(surface.normal, light.direction);
            if (cos_theta <= 0.0) {
                continue;
            }
            shadow_rays += 1u;
            if (!occluded(surface.origin, light.direction, 0.0, T_INF)) {
                irradiance += light.irradiance * cos_theta;
            }
        }
        sum += vec4f(surface.albedo * INV_PI * f32(stride) * irradiance, select(0.0, 1.0, first_chunk));
    }
    count_shadow_rays(shadow_rays);
    accumulator.pixels[pixel] += sum;
}
