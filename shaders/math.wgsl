// Constants and the orthonormal basis every module may use.

const PI: f32 = 3.14159265358979;

const INV_PI: f32 = 0.318309886183791;

// A distance no ray reaches; WGSL has no infinity literal.
const T_INF: f32 = 3.0e38;

// An orthonormal basis (t, b, n) about the unit vector n (Duff et al. 2017).
struct Basis {
    t: vec3f,
    b: vec3f,
    n: vec3f,
}

fn basis_about(n: vec3f) -> Basis {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return Basis(vec3f(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), vec3f(b, sign + n.y * n.y * a, -n.y), n);
}

fn to_local(f: Basis, d: vec3f) -> vec3f {
    return vec3f(dot(d, f.t), dot(d, f.b), dot(d, f.n));
}

fn from_local(f: Basis, d: vec3f) -> vec3f {
    return d.x * f.t + d.y * f.b + d.z * f.n;
}
