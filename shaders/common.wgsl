// Shared by every kernel: constants, the scene's GPU structs, random
// numbers, and the environment mapping of DESIGN.md.
//
// Every struct here is mirrored byte for byte by crates/gpu/src/layout.rs;
// a test checks each size and field offset against naga's reflection.

const PI: f32 = 3.14159265358979;
const INV_PI: f32 = 0.318309886183791;
// A distance no ray reaches; WGSL has no infinity literal.
const T_INF: f32 = 3.0e38;
const NO_HIT: u32 = 0xffffffffu;

// A BVH node (mediancut_gpu::layout::pack_nodes). An inner node (count 0
// in bits 24-31 of scale) has children `first` and `first + 1`, whose boxes
// it holds: 8 bits per bound and axis, in steps of 2^(e - 127) from origin
// (its own box's minimum corner), e in bits 0-7, 8-15, 16-23 of scale for
// x, y, z; the bytes of boxes are the first child's min x, y, z and max x,
// y, z, then the second's. A leaf holds triangles first .. first + count.
// An empty scene is a root with count 0 and first == NO_HIT.
struct Node {
    origin: vec3f,
    scale: u32,
    boxes: vec3u,
    first: u32,
}

// A triangle for intersection: a vertex and the two edges from it.
struct Triangle {
    v0: vec3f,
    material: u32,
    e1: vec3f,
    _pad1: u32,
    e2: vec3f,
    _pad2: u32,
}

// The triangles, three RGBA32Uint texels each (v0 and material, e1, e2),
// TRIANGLE_ROW a row (mediancut_gpu::layout::triangle_texels), and the
// BVH's nodes likewise (bvh.wgsl), are read-only storage textures rather
// than storage buffers: lavapipe loads a texel of one with one 16-byte
// load a lane, where it loads a storage buffer word by word, each word
// with its own bounds and mask test, and a sampled texture's textureLoad
// looks up each lane's mip level first (README's Performance section has
// the gains).
@group(0) @binding(2) var triangles: texture_storage_2d<rgba32uint, read>;
const TRIANGLE_ROW: u32 = 1024u;

// Triangle i: texels 3i .. 3i + 2 of its row.
fn triangle_at(i: u32) -> Triangle {
    let x = 3u * (i % TRIANGLE_ROW);
    let y = i / TRIANGLE_ROW;
    let a = textureLoad(triangles, vec2u(x, y));
    let b = textureLoad(triangles, vec2u(x + 1u, y));
    let c = textureLoad(triangles, vec2u(x + 2u, y));
    return Triangle(bitcast<vec3f>(a.xyz), a.w, bitcast<vec3f>(b.xyz), b.w, bitcast<vec3f>(c.xyz), c.w);
}

// -- Random numbers: a PCG hash per (pixel, sample), then PCG steps. --

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn rng_seed(pixel: u32, sample: u32, seed: u32) -> u32 {
    return pcg_hash(pixel ^ pcg_hash(sample ^ pcg_hash(seed)));
}

// Uniform in [0, 1).
fn rng_next(state: ptr<function, u32>) -> f32 {
    *state = pcg_hash(*state);
    return f32(*state >> 8u) * (1.0 / 16777216.0);
}

// -- The equirectangular mapping (DESIGN.md, Mitsuba 3's envmap). --

// Map-space direction to (u, v): u = atan2(x, -z) / 2pi in [0, 1), v = acos(y) / pi.
fn direction_to_uv(d: vec3f) -> vec2f {
    var u = atan2(d.x, -d.z) * (0.5 * INV_PI);
    if (u < 0.0) {
        u += 1.0;
    }
    if (u >= 1.0) {
        u -= 1.0;
    }
    let v = acos(clamp(d.y, -1.0, 1.0)) * INV_PI;
    return vec2f(u, v);
}

// (u, v) to a map-space unit direction (sin t sin p, cos t, -sin t cos p).
fn uv_to_direction(uv: vec2f) -> vec3f {
    let phi = 2.0 * PI * uv.x;
    let theta = PI * uv.y;
    let s = sin(theta);
    return vec3f(s * sin(phi), cos(theta), -s * cos(phi));
}
