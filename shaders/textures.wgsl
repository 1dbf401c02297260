// The glTF textures: for texture t, a header of TEXTURE_HEADER_WORDS words
// at TEXTURE_HEADER_WORDS x t in `textures`: texel offset, width, height,
// wrap_s | wrap_t << 16 (| 1 << LINEAR_TEXTURE_BIT for linear texels), its
// KHR_texture_transform as six f32 bits (row-major 2x3), and its mip level
// count; the texels (packed RGBA8) of each level in turn follow the
// headers (mediancut_core::scene::Texture::mip_chain). Bilinear and
// trilinear lookups, as mediancut_core::scene::Texture's.

fn srgb_to_linear(c: f32) -> f32 {
    if (c <= 0.04045) {
        return c / 12.92;
    }
    return pow((c + 0.055) / 1.055, 2.4);
}

// A packed RGBA8 texel as linear RGBA; colour decoded from sRGB unless linear.
fn decode_texel(t: u32, linear: bool) -> vec4f {
    let c = unpack4x8unorm(t);
    if (linear) {
        return c;
    }
    return vec4f(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z), c.w);
}

fn wrap_index(i: i32, n: u32, mode: u32) -> u32 {
    let ni = i32(n);
    if (mode == 1u) {
        return u32(clamp(i, 0, ni - 1));
    }
    if (mode == 2u) {
        let period = 2 * ni;
        let m = ((i % period) + period) % period;
        return u32(select(period - 1 - m, m, m < ni));
    }
    return u32(((i % ni) + ni) % ni);
}

// A footprint that selects the full-resolution image.
const NO_FOOTPRINT: f32 = -1e30;

// Bilinear lookup of linear colour in the full-resolution image, as
// mediancut_core::scene::Texture::sample (the alpha tests of camera and
// shadow rays).
fn sample_texture(t: u32, uv: vec2f) -> vec4f {
    return sample_texture_footprint(t, uv, NO_FOOTPRINT);
}

// Trilinear lookup between the mip levels around the level of detail of a
// footprint of `footprint_log2` (log2 of the length in texture coordinates a
// ray cone spans, see surface_at), as Texture::sample_footprint.
fn sample_texture_footprint(t: u32, uv: vec2f, footprint_log2: f32) -> vec4f {
    let header = TEXTURE_HEADER_WORDS * t;
    var offset = textures[header];
    var w = textures[header + 1u];
    var h = textures[header + 2u];
    let wrap = textures[header + 3u];
    let m0 = bitcast<vec3f>(vec3u(textures[header + 4u], textures[header + 5u], textures[header + 6u]));
    let m1 = bitcast<vec3f>(vec3u(textures[header + 7u], textures[header + 8u], textures[header + 9u]));
    let levels = textures[header + 10u];
    let st = vec2f(dot(m0, vec3f(uv, 1.0)), dot(m1, vec3f(uv, 1.0)));
    let det = abs(m0.x * m1.y - m0.y * m1.x);
    let lod = footprint_log2 + 0.5 * log2(max(f32(w) * f32(h) * det, 1e-30));
    if (!(lod > 0.0) || levels <= 1u) {
        return bilinear(offset, w, h, wrap, st);
    }
    let l = min(lod, f32(levels - 1u));
    let l0 = u32(floor(l));
    for (var k = 0u; k < l0; k++) {
        offset += w * h;
        w = max(w / 2u, 1u);
        h = max(h / 2u, 1u);
    }
    let a = bilinear(offset, w, h, wrap, st);
    if (l0 + 1u >= levels) {
        return a;
    }
    let b = bilinear(offset + w * h, max(w / 2u, 1u), max(h / 2u, 1u), wrap, st);
    return mix(a, b, l - f32(l0));
}

// Bilinear lookup in one level: w x h texels from `offset`.
fn bilinear(offset: u32, w: u32, h: u32, wrap: u32, st: vec2f) -> vec4f {
    let x = st.x * f32(w) - 0.5;
    let y = st.y * f32(h) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let ix = i32(x0);
    let iy = i32(y0);
    let i0 = wrap_index(ix, w, wrap & 0xffffu);
    let i1 = wrap_index(ix + 1, w, wrap & 0xffffu);
    let j0 = wrap_index(iy, h, (wrap >> 16u) & 0x7fffu);
    let j1 = wrap_index(iy + 1, h, (wrap >> 16u) & 0x7fffu);
    // Bit LINEAR_TEXTURE_BIT of the wrap word: linear texels.
    let linear = (wrap >> LINEAR_TEXTURE_BIT) != 0u;
    let t00 = decode_texel(textures[offset + j0 * w + i0], linear);
    let t10 = decode_texel(textures[offset + j0 * w + i1], linear);
    let t01 = decode_texel(textures[offset + j1 * w + i0], linear);
    let t11 = decode_texel(textures[offset + j1 * w + i1], linear);
    return mix(mix(t00, t10, fx), mix(t01, t11, fx), fy);
}
