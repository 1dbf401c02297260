// Display: the accumulator divided by each pixel's samples, exposed and
// sRGB-encoded into an rgba8unorm texture that egui draws directly (egui
// expects gamma-encoded, non-sRGB-aware textures). Runs on the app's device,
// so the image never travels through the CPU.

struct DisplayParams {
    width: u32,
    height: u32,
    // Every pixel has this many samples; rows above `rows_ahead` one more.
    samples: u32,
    rows_ahead: u32,
    // 2^exposure.
    scale: f32,
    // The second frame of a difference view: its samples and rows ahead.
    samples_b: u32,
    rows_ahead_b: u32,
    _pad0: u32,
}

// The renderer's accumulator, read only (ray counts, then per-pixel sums).
struct AccumulatorView {
    rays: array<u32, 4>,
    pixels: array<vec4f>,
}

fn srgb_encode(x: f32) -> f32 {
    if (x <= 0.0031308) {
        return 12.92 * x;
    }
    return 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

// The samples a pixel of row y has: every row `samples`, rows above
// `rows_ahead` one more.
fn samples_at(samples: u32, rows_ahead: u32, y: u32) -> u32 {
    return samples + select(0u, 1u, y < rows_ahead);
}

// The colour of a pixel that one of the two frames has not reached yet.
const NOT_YET: vec3f = vec3f(0.02, 0.03, 0.06);

// A heat map of |A - B| relative to B's luminance: black (none) through
// red and yellow to white (100 % or more); rows either frame has not
// rendered yet are a dark blue-grey, not an error.
@compute @workgroup_size(WORKGROUP_SIZE, 1, 1)
fn difference(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= display_params.width || gid.y >= display_params.height) {
        return;
    }
    let i = gid.y * display_params.width + gid.x;
    let na = samples_at(display_params.samples, display_params.rows_ahead, gid.y);
    let nb = samples_at(display_params.samples_b, display_params.rows_ahead_b, gid.y);
    if (na == 0u || nb == 0u) {
        textureStore(output, vec2i(gid.xy), vec4f(NOT_YET, 1.0));
        return;
    }
    let a = sums.pixels[i].rgb / f32(na);
    let b = sums_b.pixels[i].rgb / f32(nb);
    let luminance = vec3f(0.2126, 0.7152, 0.0722);
    let e = clamp(abs(dot(a - b, luminance)) / max(dot(b, luminance), 1e-3), 0.0, 1.0);
    let t = 3.0 * e;
    let c = vec3f(min(t, 1.0), clamp(t - 1.0, 0.0, 1.0), clamp(t - 2.0, 0.0, 1.0));
    textureStore(output, vec2i(gid.xy), vec4f(c, 1.0));
}

@compute @workgroup_size(WORKGROUP_SIZE, 1, 1)
fn display(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= display_params.width || gid.y >= display_params.height) {
        return;
    }
    let n = samples_at(display_params.samples, display_params.rows_ahead, gid.y);
    var c = vec3f(0.0);
    if (n > 0u) {
        let s = sums.pixels[gid.y * display_params.width + gid.x];
        c = clamp(s.rgb / f32(n) * display_params.scale, vec3f(0.0), vec3f(1.0));
    }
    let encoded = vec4f(srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z), 1.0);
    textureStore(output, vec2i(gid.xy), encoded);
}
