// The lights (median cut's, a split sun's, or stratified mode's regions)
// and their interleaving over a pixel's samples.

struct Light {
    // Unit vector toward the light, world space.
    direction: vec3f,
    // Stratified mode: where the region's alias tables start in `strata`.
    tables: u32,
    irradiance: vec3f,
    // Stratified mode: the region's share of the map's sampling weight
    // (luminance x sin theta), the probability that sample_environment
    // lands in it.
    mass: f32,
    // The region: x0, y0, x1, y1 in sampling cells (stratified mode, the
    // one reader; upload_lights leaves it in map texels, unread).
    region: vec4u,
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
