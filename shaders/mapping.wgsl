// The equirectangular mapping (docs/design.md, Mitsuba 3's envmap) and the
// cube map faces (OpenGL's, as glTF-IBL-Sampler and KTX write them): pure
// functions of a direction, for every kernel that reads a map.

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

// The direction through (s, t) in [0, 1]^2 of cube face `face` (+X, -X,
// +Y, -Y, +Z, -Z; t down the face), unit length.
fn cube_direction(face: u32, s: f32, t: f32) -> vec3f {
    let a = 2.0 * s - 1.0;
    let b = 2.0 * t - 1.0;
    var d: vec3f;
    switch face {
        case 0u: { d = vec3f(1.0, -b, -a); }
        case 1u: { d = vec3f(-1.0, -b, a); }
        case 2u: { d = vec3f(a, 1.0, b); }
        case 3u: { d = vec3f(a, -1.0, -b); }
        case 4u: { d = vec3f(a, -b, 1.0); }
        default: { d = vec3f(-a, -b, -1.0); }
    }
    return normalize(d);
}

// The cube face a direction falls on and its (s, t) in [0, 1]^2: the
// inverse of cube_direction.
struct CubePoint {
    face: u32,
    st: vec2f,
}

fn cube_point(d: vec3f) -> CubePoint {
    let m = abs(d);
    var face: u32;
    var a: f32;
    var b: f32;
    var major: f32;
    if (m.x >= m.y && m.x >= m.z) {
        major = m.x;
        if (d.x > 0.0) {
            face = 0u;
            a = -d.z;
        } else {
            face = 1u;
            a = d.z;
        }
        b = -d.y;
    } else if (m.y >= m.z) {
        major = m.y;
        a = d.x;
        if (d.y > 0.0) {
            face = 2u;
            b = d.z;
        } else {
            face = 3u;
            b = -d.z;
        }
    } else {
        major = m.z;
        b = -d.y;
        if (d.z > 0.0) {
            face = 4u;
            a = d.x;
        } else {
            face = 5u;
            a = -d.x;
        }
    }
    return CubePoint(face, 0.5 * (vec2f(a, b) / major + 1.0));
}
