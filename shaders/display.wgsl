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
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// The renderer's accumulator, read only (ray counts, then per-pixel sums).
struct AccumulatorView {
    rays: array<u32, 4>,
    pixels: array<vec4f>,
}

@group(0) @binding(0) var<uniform> display_params: DisplayParams;
@group(0) @binding(1) var<storage, read> sums: AccumulatorView;
@group(0) @binding(2) var output: texture_storage_2d<rgba8unorm, write>;

fn srgb_encode(x: f32) -> f32 {
    if (x <= 0.0031308) {
        return 12.92 * x;
    }
    return 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

@compute @workgroup_size(64, 1, 1)
fn display(@builtin(global_invocation_id) gid: vec3u) {
    if (gid.x >= display_params.width || gid.y >= display_params.height) {
        return;
    }
    var n = display_params.samples;
    if (gid.y < display_params.rows_ahead) {
        n += 1u;
    }
    var c = vec3f(0.0);
    if (n > 0u) {
        let s = sums.pixels[gid.y * display_params.width + gid.x];
        c = clamp(s.rgb / f32(n) * display_params.scale, vec3f(0.0), vec3f(1.0));
    }
    let encoded = vec4f(srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z), 1.0);
    textureStore(output, vec2i(gid.xy), encoded);
}
