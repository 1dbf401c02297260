// The scene's shading records and materials, and the look a traversal
// takes at each hit (accept_hit: alpha modes, single-sided faces).
//
// Each triangle's Shading (SHADING_TEXELS RGBA32Uint texels, SHADING_ROW a
// row) and each Material (MATERIAL_TEXELS texels, MATERIAL_ROW a row) are read-only storage
// textures, as the triangles are (geometry.wgsl; the layout is
// mediancut_gpu::abi::shading_texels and material_texels).

// Per-triangle shading attributes, in BVH order.
struct Shading {
    n0: vec3f,
    // 1 when the triangle has no vertex normals (flat shading).
    flat_shaded: u32,
    n1: vec3f,
    // 1 when the triangle has vertex colours (c0 .. c2).
    colored: u32,
    n2: vec3f,
    _pad1: u32,
    uv0: vec2f,
    uv1: vec2f,
    uv2: vec2f,
    _pad2: vec2f,
    // Tangents, w the bitangent's sign (B = cross(N, T) w); zero for none.
    t0: vec4f,
    t1: vec4f,
    t2: vec4f,
    // Vertex colours (glTF's COLOR_0, linear RGBA), multiplying the base
    // colour and alpha; read only where colored (else white).
    c0: vec4f,
    c1: vec4f,
    c2: vec4f,
}

struct Material {
    base_color: vec4f,
    // Index of the texture, NO_HIT for none.
    texture: u32,
    // MODEL_LAMBERTIAN or MODEL_METALLIC_ROUGHNESS.
    model: u32,
    metallic: f32,
    roughness: f32,
    // The metallic-roughness texture (B metallic, G roughness), NO_HIT for none.
    metallic_roughness_texture: u32,
    // The emissive texture (sRGB), NO_HIT for none.
    emissive_texture: u32,
    // The normal texture (linear, tangent space), NO_HIT for none, and its scale.
    normal_texture: u32,
    normal_scale: f32,
    // Emitted radiance, linear RGB.
    emissive: vec4f,
    // ALPHA_OPAQUE, ALPHA_MASK (at alpha_cutoff) or ALPHA_BLEND.
    alpha_mode: u32,
    alpha_cutoff: f32,
    // 0: camera rays pass through back faces (glTF's back-face culling).
    double_sided: u32,
    _pad2: u32,
    // The dielectric's Fresnel at normal incidence (KHR_materials_ior and
    // _specular's f0, RGB) and the specular layer's weight.
    dielectric: vec4f,
}

// Texel k of record i in a texture of records of `stride` texels,
// `per_row` records a row.
fn record_texel(t: texture_storage_2d<rgba32uint, read>, i: u32, per_row: u32, stride: u32, k: u32) -> vec4u {
    return textureLoad(t, vec2u(stride * (i % per_row) + k, i / per_row));
}

fn shading_at(i: u32) -> Shading {
    // The vertex colours (texels 8-10) are loaded only where there are any.
    var t: array<vec4u, 8>;
    for (var k = 0u; k < 8u; k++) {
        t[k] = record_texel(shading, i, SHADING_ROW, SHADING_TEXELS, k);
    }
    var c = array<vec4f, 3>(vec4f(1.0), vec4f(1.0), vec4f(1.0));
    if (t[1].w != 0u) {
        for (var k = 0u; k < 3u; k++) {
            c[k] = bitcast<vec4f>(record_texel(shading, i, SHADING_ROW, SHADING_TEXELS, 8u + k));
        }
    }
    return Shading(
        bitcast<vec3f>(t[0].xyz), t[0].w, bitcast<vec3f>(t[1].xyz), t[1].w,
        bitcast<vec3f>(t[2].xyz), t[2].w, bitcast<vec2f>(t[3].xy), bitcast<vec2f>(t[3].zw),
        bitcast<vec2f>(t[4].xy), bitcast<vec2f>(t[4].zw),
        bitcast<vec4f>(t[5]), bitcast<vec4f>(t[6]), bitcast<vec4f>(t[7]),
        c[0], c[1], c[2],
    );
}

// The interpolated vertex colour at barycentrics b (white without any).
fn vertex_color(sh: Shading, b: vec3f) -> vec4f {
    if (sh.colored == 0u) {
        return vec4f(1.0);
    }
    return b.x * sh.c0 + b.y * sh.c1 + b.z * sh.c2;
}

fn material_at(i: u32) -> Material {
    var t: array<vec4u, 6>;
    for (var k = 0u; k < MATERIAL_TEXELS; k++) {
        t[k] = record_texel(materials, i, MATERIAL_ROW, MATERIAL_TEXELS, k);
    }
    return Material(
        bitcast<vec4f>(t[0]), t[1].x, t[1].y, bitcast<f32>(t[1].z), bitcast<f32>(t[1].w),
        t[2].x, t[2].y, t[2].z, bitcast<f32>(t[2].w), bitcast<vec4f>(t[3]),
        t[4].x, bitcast<f32>(t[4].y), t[4].z, t[4].w, bitcast<vec4f>(t[5]),
    );
}

// The tests (params.surface_tests bits) that concern a camera ray, or a shadow ray.
fn surface_tests_for(camera: bool) -> u32 {
    return select(SURFACE_TESTS_ALPHA, SURFACE_TESTS_ALPHA | SURFACE_TESTS_SIDES, camera);
}

// Whether a ray of this kind may skip accept_hit altogether (the
// traversal can then treat every triangle as opaque).
fn all_opaque(camera: bool) -> bool {
    return (params.surface_tests & surface_tests_for(camera)) == 0u;
}

// The random stream of BLEND's stochastic opacity: set for each camera
// sample, so that its camera ray and shadow rays draw afresh each sample.
var<private> opacity_salt: u32;

// Whether a ray stops at a hit on `triangle` (barycentrics b1, b2) going
// along `direction`, called by the traversal (bvh.wgsl, ray_query.wgsl) for
// each hit it finds: a MASK material's cut-outs (alpha = factor x texture
// below the cutoff) let every ray through; a BLEND material stops a ray
// with probability alpha (so that samples average to its coverage and
// shadows pass 1 - alpha of the light); a single-sided material's back
// face lets camera rays through (it still casts shadows).
fn accept_hit(triangle: u32, b1: f32, b2: f32, direction: vec3f, camera: bool) -> bool {
    if ((params.surface_tests & surface_tests_for(camera)) == 0u) {
        return true;
    }
    let tri = triangle_at(triangle);
    let m = material_at(tri.material);
    if (camera && m.double_sided == 0u && dot(cross(tri.e1, tri.e2), direction) > 0.0) {
        return false;
    }
    if (m.alpha_mode == ALPHA_OPAQUE) {
        return true;
    }
    let sh = shading_at(triangle);
    var alpha = m.base_color.a;
    if (m.texture != NO_HIT) {
        alpha *= sample_texture(m.texture, (1.0 - b1 - b2) * sh.uv0 + b1 * sh.uv1 + b2 * sh.uv2).a;
    }
    alpha *= vertex_color(sh, vec3f(1.0 - b1 - b2, b1, b2)).a;
    if (m.alpha_mode == ALPHA_MASK) {
        return alpha >= m.alpha_cutoff;
    }
    let u = f32(pcg_hash(opacity_salt ^ pcg_hash(triangle ^ pcg_hash(bitcast<u32>(b1)))) >> 8u) * (1.0 / 16777216.0);
    return u < alpha;
}
