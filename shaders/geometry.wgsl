// What both tracers (bvh.wgsl, ray_query.wgsl) share with the shading
// code: the triangles and the hit they report.
//
// The triangles, three RGBA32Uint texels each (v0 and material, e1, e2),
// TRIANGLE_ROW a row (mediancut_gpu::abi::triangle_texels), and every other
// record the kernels read (nodes, shading attributes, materials, the map's
// texels) are read-only storage textures rather than storage buffers:
// lavapipe loads a texel of one with one 16-byte load a lane, where it
// loads a storage buffer word by word, each word with its own bounds and
// mask test, and a sampled texture's textureLoad looks up each lane's mip
// level first (docs/performance.md).

// A triangle for intersection: a vertex and the two edges from it.
struct Triangle {
    v0: vec3f,
    material: u32,
    e1: vec3f,
    _pad1: u32,
    e2: vec3f,
    _pad2: u32,
}

// Triangle i: texels 3i .. 3i + 2 of its row.
fn triangle_at(i: u32) -> Triangle {
    let x = 3u * (i % TRIANGLE_ROW);
    let y = i / TRIANGLE_ROW;
    let a = textureLoad(triangles, vec2u(x, y));
    let b = textureLoad(triangles, vec2u(x + 1u, y));
    let c = textureLoad(triangles, vec2u(x + 2u, y));
    return Triangle(bitcast<vec3f>(a.xyz), a.w, bitcast<vec3f>(b.xyz), b.w, bitcast<vec3f>(c.xyz), c.w);
}

struct Hit {
    t: f32,
    // Index into `triangles`, NO_HIT on a miss.
    triangle: u32,
    b1: f32,
    b2: f32,
}

// Moller-Trumbore: vec4(t, b1, b2, 1) on a hit in (t_min, t_max), w = 0 otherwise.
fn intersect_triangle(tri: Triangle, origin: vec3f, direction: vec3f, t_min: f32, t_max: f32) -> vec4f {
    let p = cross(direction, tri.e2);
    let det = dot(tri.e1, p);
    if (det == 0.0) {
        return vec4f(0.0);
    }
    let inv_det = 1.0 / det;
    let s = origin - tri.v0;
    let b1 = dot(s, p) * inv_det;
    if (b1 < 0.0 || b1 > 1.0) {
        return vec4f(0.0);
    }
    let q = cross(s, tri.e1);
    let b2 = dot(direction, q) * inv_det;
    if (b2 < 0.0 || b1 + b2 > 1.0) {
        return vec4f(0.0);
    }
    let t = dot(tri.e2, q) * inv_det;
    if (t > t_min && t < t_max) {
        return vec4f(t, b1, b2, 1.0);
    }
    return vec4f(0.0);
}
