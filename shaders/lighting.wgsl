// The one lighting kernel: camera rays, what a miss sees, coverage and
// accumulation. The lighting at a hit is the pipeline's, chosen by the
// override LIGHTING: median_cut.wgsl, environment.wgsl, stratified.wgsl or
// engine.wgsl.
//
// Lights are interleaved over a pixel's samples (median_cut.wgsl) and
// chunked over dispatches: each dispatch sums lights light_offset ..
// light_end, retracing the same camera ray (its random numbers depend only
// on pixel and sample), which bounds the work of one invocation (GPU
// watchdogs; lavapipe on Mesa 22.3 silently ended very long invocations).
// Only the first chunk adds the background, the coverage, and what does not
// come from the lights. Estimates add up over dispatches; the host divides
// by the samples taken, so the average is exact at any point.

override LIGHTING: u32 = 0u;

// Where a lighting evaluates one camera sample.
struct ShadePoint {
    surface: Surface,
    // The sample's random numbers after the pixel jitter.
    rng: u32,
    sample: u32,
    rotation: u32,
    stride: u32,
    // The energy allocation's slot offset (lights.wgsl, draw_jitter).
    jitter: f32,
    first_chunk: bool,
}

@compute @workgroup_size(WORKGROUP_SIZE, 1, 1)
fn lighting(@builtin(global_invocation_id) gid: vec3u) {
    let pixel = pixel_index(gid);
    if (pixel == NO_HIT) {
        return;
    }
    let first_chunk = params.light_offset == 0u;
    let stride = max(params.light_interleave, 1u);
    let rotation = interleave_rotation(pixel, stride);

    var sum = vec4f(0.0);
    var shadow_rays = 0u;
    // Stratified mode's tally of its draws, for its control variate
    // (stratified.wgsl).
    var tally = ControlTally(0.0, 0.0, vec3f(0.0), vec3f(0.0), vec3f(0.0));
    for (var s = 0u; s < params.samples; s++) {
        let sample = params.first_sample + s;
        let camera = trace_camera(pixel, sample);
        if (camera.hit.triangle == NO_HIT) {
            if (first_chunk) {
                sum += vec4f(background_seen(camera.direction), 0.0);
            }
            continue;
        }
        var jitter = 0.0;
        if (params.light_draws > 0u) {
            jitter = draw_jitter(pixel, sample / stride);
        }
        let at = ShadePoint(surface_at(camera.hit, camera.direction), camera.rng, sample, rotation, stride, jitter, first_chunk);
        var radiance = vec3f(0.0);
        switch LIGHTING {
            case LIGHTING_ENVIRONMENT: {
                radiance = environment_radiance(at, &shadow_rays);
            }
            case LIGHTING_STRATIFIED: {
                radiance = stratified_radiance(at, &shadow_rays, &tally);
            }
            case LIGHTING_ENGINE: {
                radiance = engine_radiance(at, &shadow_rays);
            }
            default: {
                radiance = lights_radiance(at, &shadow_rays) + specular_from_map(at, &shadow_rays);
            }
        }
        // What the surface emits, seen by the camera (it lights nothing
        // else: only direct light from the map and the lights is traced).
        if (first_chunk) {
            radiance += at.surface.emission;
        }
        sum += vec4f(radiance, select(0.0, 1.0, first_chunk));
    }
    if (LIGHTING == LIGHTING_STRATIFIED) {
        sum += vec4f(control_total(tally), 0.0);
    }
    count_shadow_rays(shadow_rays);
    accumulator.pixels[pixel] += sum;
}
