// The lights (median cut's, a split sun's, or stratified mode's regions)
// and their interleaving over a pixel's samples.

struct Light {
    // Unit vector toward the light, world space.
    direction: vec3f,
    // Stratified mode: where the region's alias tables start in `strata`.
    tables: u32,
    irradiance: vec3f,
    // The light's share of the energy, the odds with which draw_light
    // takes it: median cut's its irradiance's luminance over all lights';
    // stratified mode's the region's share of the map's sampling weight
    // (luminance x sin theta), the probability that sample_environment
    // lands in it.
    mass: f32,
    // The region: x0, y0, x1, y1 in sampling cells (stratified mode, the
    // one reader; upload_lights leaves it in map texels, unread).
    region: vec4u,
    // Stratified mode: the region's first moment, integral of L(w) w dOmega
    // over it in map space, a row a channel (R, G, B in xyz): the mean of a
    // draw's L w / pdf (the control variate's, stratified.wgsl).
    moment: array<vec4f, 3>,
    // Stratified mode: a cone in map space that holds the region, its axis
    // (xyz) and the sine of its half-angle (w; 2 where it is wider than a
    // hemisphere). A surface with map-space normal n has the whole region
    // below its horizon where dot(n, axis) <= -w (stratified.wgsl).
    cone: vec4f,
}

// Interleaved sampling (median_cut.wgsl): the rotation of the light cycle
// of length `stride` for a pixel, shared by each run of 8 pixels of a row
// (the SIMD lanes lavapipe runs together), drawn from the seed. Neighbouring
// invocations then trace their shadow rays toward the same light, which
// made median cut and stratified renders 22-29 % faster on lavapipe than a
// rotation per pixel (as fast as one rotation for the whole image); runs
// differ, so that a frame of fewer
// than `stride` samples (the viewer's first ones) shows every light
// somewhere rather than one light everywhere. A finished frame's pixels
// are the same in distribution either way: their sub-pixel positions are
// drawn per pixel.
fn interleave_rotation(pixel: u32, stride: u32) -> u32 {
    let x = pixel % params.width;
    let y = pixel / params.width;
    return pcg_hash(((y << 11u) + (x >> 3u)) ^ pcg_hash(params.seed)) % stride;
}

// The first light of this dispatch's chunk that sample `sample` evaluates:
// the lights k with k mod stride = (sample + rotation) mod stride.
fn first_light(sample: u32, rotation: u32, stride: u32) -> u32 {
    let phase = (sample % stride + rotation) % stride;
    return params.light_offset + (phase + stride - params.light_offset % stride) % stride;
}

// -- Shadow rays in proportion to energy (params.light_draws = D > 0). --
//
// The loops of median_cut.wgsl and stratified.wgsl then run over D draw
// slots instead of the lights, interleaved over the pixel's samples as the
// lights are (I = light_interleave samples share the D slots, D / I each).
// Slot k stands at t = (k + jitter) / D on the lights' cumulative shares
// (light_cdf: light i holds [light_cdf[i], light_cdf[i + 1])), so that the
// D slots of a cycle are a systematic sample of the lights in proportion to
// their energy, and each sample's own slots, spread over [0, 1) a stride I
// apart, a stratified one. The sun's few lights then get a shadow ray at
// most samples, where interleaving gave each light one a pixel. A slot's
// weight 1 / (D p), p the light's odds, keeps the expectation of every
// light at every sample, and is bounded: p follows the light's energy.

struct LightDraw {
    index: u32,
    // 1 / (D p), 0 for a light without odds (only through rounding).
    weight: f32,
}

// The slots' offset on [0, 1) of a pixel's cycle of samples `cycle`
// (sample / light_interleave), shared like interleave_rotation by each run
// of 8 pixels (so that neighbouring lanes draw the same lights), and
// drawn afresh each cycle, so that a pixel's estimate converges with its
// samples whatever the cycle's length (every chunk of a sample agrees).
fn draw_jitter(pixel: u32, cycle: u32) -> f32 {
    let x = pixel % params.width;
    let y = pixel / params.width;
    let run = pcg_hash(((y << 11u) + (x >> 3u)) ^ pcg_hash(params.seed ^ 0x2545f491u));
    let h = pcg_hash(run ^ pcg_hash(cycle));
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

// The light of draw slot `slot`: the last light i with light_cdf[i] <= t,
// by bisection over the light_count + 1 entries (at most log2 of the light
// count + 1 steps: the interval halves each time).
fn draw_light(slot: u32, jitter: f32) -> LightDraw {
    let t = min((f32(slot) + jitter) / f32(params.light_draws), 0.99999994);
    var lo = 0u;
    var hi = params.light_count;
    loop {
        if (hi - lo <= 1u) {
            break;
        }
        let mid = (lo + hi) / 2u;
        if (light_cdf[mid] <= t) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let p = light_cdf[lo + 1u] - light_cdf[lo];
    return LightDraw(lo, select(0.0, 1.0 / (f32(params.light_draws) * p), p > 0.0));
}

// The light slot `k` of a lighting loop stands for: with the energy
// allocation a drawn one and its weight, else light k itself, weight 1.
fn light_of_slot(k: u32, jitter: f32) -> LightDraw {
    if (params.light_draws > 0u) {
        return draw_light(k, jitter);
    }
    return LightDraw(k, 1.0);
}
