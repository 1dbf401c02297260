// The frame: its parameters, the accumulator, the pixel of an invocation
// and its camera rays.

struct Params {
    // Camera: rays are forward + ndc.x * right + ndc.y * up, where right and
    // up are pre-scaled by tan(yfov / 2) (and the aspect ratio).
    eye: vec3f,
    width: u32,
    right: vec3f,
    height: u32,
    up: vec3f,
    // This dispatch covers rows row_offset .. row_offset + rows ...
    row_offset: u32,
    forward: vec3f,
    // ... and samples first_sample .. first_sample + samples of each pixel.
    first_sample: u32,
    // Columns of the rotation taking map-space directions to world space.
    world_from_map_x: vec4f,
    world_from_map_y: vec4f,
    world_from_map_z: vec4f,
    env_width: u32,
    env_height: u32,
    light_count: u32,
    rows: u32,
    env_scale: f32,
    // Integral of the sampling weights (luminance x sin theta) over [0,1]^2.
    env_integral: f32,
    // Shadow rays start this far along the geometric normal (plus a part
    // relative to the hit point's magnitude).
    ray_epsilon: f32,
    samples: u32,
    seed: u32,
    // Median cut: this dispatch sums lights light_offset .. light_end. The
    // dispatch with light_offset 0 also adds the background and coverage.
    light_offset: u32,
    light_end: u32,
    // Interleaved sampling: each sample evaluates every light_interleave-th
    // light (see median_cut.wgsl); 1 evaluates all.
    light_interleave: u32,
    // A struct member of a uniform block: 16-byte aligned.
    env_layout: EnvLayout,
    // Environment mode: 1 adds BRDF sampling, combined with the map's by MIS.
    mis: u32,
    // The side of the map's sampling cells in texels (EnvSampler): the
    // tables and the strata count cells of env_cell x env_cell texels.
    env_cell: u32,
    // Which looks at each ray hit some material needs (accept_hit): 1 alpha
    // (every ray), 2 single-sided (camera rays).
    surface_tests: u32,
    // Median cut: 1 takes the specular lobe from BRDF samples of the map.
    specular_map: u32,
    // Invocation row r shades row row_offset + (r x row_stride) mod rows
    // (pixel_index; mediancut_gpu::frame::plan::row_stride).
    row_stride: u32,
    // The width of a camera ray's cone per unit distance, for texture
    // filtering (surface_at): a pixel's angle, at any number of samples (a
    // footprint that shrank with more samples, as pbrt's differentials do,
    // would make renders of different spp converge to different images,
    // and the median cut study compare texture filters, not lighting).
    texture_cone: f32,
    // Median cut and stratified: the draw slots of the energy allocation
    // (lights.wgsl, draw_light); 0: the lights themselves, one a slot.
    light_draws: u32,
    // Environment mode with MIS: the distribution the map's samples come
    // from, the compensated one (envmap.wgsl) or env_layout's again, and
    // the integral of its weights.
    mis_integral: f32,
    mis_layout: EnvLayout,
    // Camera rays by rasterization (raster.wgsl, trace_camera below): the
    // block's offset of the sample points within their cells, and the
    // cells along a pixel's side; raster_side 0 traces the camera rays.
    raster_jitter: vec2f,
    raster_side: u32,
    // Stratified mode: 1 adds the unshadowed control variate (stratified.wgsl).
    control_variate: u32,
}

// rays: [0] and [1] are the low and high words of the shadow ray count.
struct Accumulator {
    rays: array<atomic<u32>, 4>,
    pixels: array<vec4f>,
}

// This invocation's pixel, or NO_HIT outside the dispatch's rows.
fn pixel_index(gid: vec3u) -> u32 {
    if (gid.x >= params.width || gid.y >= params.rows) {
        return NO_HIT;
    }
    // Rows are permuted within the dispatch so that any contiguous range of
    // workgroups (lavapipe gives each thread one) spans the whole band: in
    // order, one thread got the sky and the other the ground. rows is at
    // most MAX_IMAGE_SIDE (16384), so the product stays below 2^32.
    let y = params.row_offset + (gid.y * params.row_stride) % params.rows;
    if (y >= params.height) {
        return NO_HIT;
    }
    return y * params.width + gid.x;
}

struct CameraRay {
    origin: vec3f,
    direction: vec3f,
}

// The camera ray through raster position (x, y) + sub, sub in [0, 1)^2.
fn camera_ray(x: u32, y: u32, sub: vec2f) -> CameraRay {
    let ndc_x = 2.0 * (f32(x) + sub.x) / f32(params.width) - 1.0;
    let ndc_y = 1.0 - 2.0 * (f32(y) + sub.y) / f32(params.height);
    let d = normalize(params.forward + ndc_x * params.right + ndc_y * params.up);
    return CameraRay(params.eye, d);
}

// What a camera sample leaves for the lighting: the ray's direction, what
// it hit, and the sample's random numbers after the pixel jitter.
struct CameraSample {
    direction: vec3f,
    hit: Hit,
    rng: u32,
}

// Point i of the first 4^b points of the (0, 2)-sequence in base 2 (the
// first two dimensions of Sobol's), as a cell of the 2^b x 2^b grid: every
// such point set holds one point a cell, and so does every aligned run of
// 4^a of its points (a <= b), a coarser grid.
fn sobol_cell(i: u32, bits: u32) -> vec2u {
    if (bits == 0u) {
        return vec2u(0u);
    }
    var x = 0u;
    var y = 0u;
    var v = 1u << 31u;
    var w = 1u << 31u;
    for (var j = i; j != 0u; j >>= 1u) {
        if ((j & 1u) != 0u) {
            x ^= v;
            y ^= w;
        }
        v >>= 1u;
        w ^= w >> 1u;
    }
    return vec2u(x, y) >> vec2u(32u - bits);
}

// Trace camera sample `sample` of this invocation's pixel, uniform within
// it (a box filter). Its random numbers depend only on pixel and sample,
// so a dispatch over another chunk of lights retraces the same ray.
//
// With the camera raster (params.raster_side = k > 0), the samples of a
// pixel come in blocks of k^2, one a cell of a k x k grid over the pixel
// at the block's offset (params.raster_jitter) within its cell; the
// rasterizer has found what each cell's point sees (raster.wgsl). Sample s
// takes cell sobol_cell(s mod k^2 xor r), with r drawn per pixel and
// block: each sample is then uniform over the pixel, as with a jitter of
// its own, while a pixel's samples of a block cover the cells evenly
// (stratified, every power-of-four run of them too). The ray is
// intersected with the triangle the rasterizer saw, exactly as the
// tracers intersect it, and traced only where they disagree (a sample
// point on the triangle's very edge) or where an alpha-tested or blended
// triangle stands in front (RASTER_ALPHA).
fn trace_camera(pixel: u32, sample: u32) -> CameraSample {
    var rng = rng_seed(pixel, sample, params.seed);
    opacity_salt = pcg_hash(rng ^ 0x5bd1e995u);
    let x = pixel % params.width;
    let y = pixel / params.width;
    // Drawn in both cases, so that the lighting's random numbers are the same.
    let jitter = vec2f(rng_next(&rng), rng_next(&rng));
    let k = params.raster_side;
    if (k == 0u) {
        let ray = camera_ray(x, y, jitter);
        let hit = trace_closest(ray.origin, ray.direction, 0.0, T_INF);
        return CameraSample(ray.direction, hit, rng);
    }
    let bits = firstTrailingBit(k);
    let block = k * k;
    let scramble = pcg_hash(pixel ^ pcg_hash((sample / block) ^ pcg_hash(params.seed ^ 0x68e31da4u)));
    let cell = sobol_cell((sample % block) ^ (scramble & (block - 1u)), bits);
    let ray = camera_ray(x, y, (vec2f(cell) + params.raster_jitter) / f32(k));
    let seen = textureLoad(visibility, vec2u(x * k + cell.x, y * k + cell.y)).x;
    if (seen == RASTER_ALPHA) {
        return CameraSample(ray.direction, trace_closest(ray.origin, ray.direction, 0.0, T_INF), rng);
    }
    var hit = Hit(T_INF, NO_HIT, 0.0, 0.0);
    if (seen != NO_HIT) {
        let exact = intersect_triangle(triangle_at(seen), ray.origin, ray.direction, 0.0, T_INF);
        if (exact.w > 0.0) {
            hit = Hit(exact.x, seen, exact.y, exact.z);
        } else {
            return CameraSample(ray.direction, trace_closest(ray.origin, ray.direction, 0.0, T_INF), rng);
        }
    }
    return CameraSample(ray.direction, hit, rng);
}

// Add to the 64-bit shadow-ray counter (low word, carry into the high word).
fn count_shadow_rays(n: u32) {
    if (n == 0u) {
        return;
    }
    let old = atomicAdd(&accumulator.rays[0], n);
    if (old > 0xffffffffu - n) {
        atomicAdd(&accumulator.rays[1], 1u);
    }
}
