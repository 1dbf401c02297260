// The glTF metallic-roughness BRDF and its sampling: the WGSL twin of
// mediancut_core::brdf (the specification's normative form, with the
// dielectric Fresnel of KHR_materials_ior and _specular; tests compare the
// two). The diffuse lobe is sampled by cosine, the specular lobe by the
// GGX distribution of visible normals (Heitz 2018), chosen with
// specular_probability.

const ALPHA_MIN: f32 = 1e-3;

fn schlick(f0: vec3f, cos_theta: f32) -> vec3f {
    return f0 + (vec3f(1.0) - f0) * pow(clamp(1.0 - cos_theta, 0.0, 1.0), 5.0);
}

fn ggx_d(n_dot_h: f32, alpha: f32) -> f32 {
    if (n_dot_h <= 0.0) {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * t * t);
}

// The height-correlated Smith visibility G2 / (4 n.l n.v).
fn smith_v(n_dot_l: f32, n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    let gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    let d = gv + gl;
    return select(0.0, 0.5 / d, d > 0.0);
}

// f(v, l) at a surface, for a unit l toward the light (the caller
// multiplies by n . l): Lambertian albedo / pi, or
// mix(fresnel_mix(dielectric), conductor, metallic).
fn brdf(surface: Surface, l: vec3f) -> vec3f {
    if (surface.model == MODEL_LAMBERTIAN) {
        return surface.albedo * INV_PI;
    }
    let n = surface.normal;
    let v = surface.view;
    let n_dot_l = dot(n, l);
    let n_dot_v = dot(n, v);
    if (n_dot_l <= 0.0 || n_dot_v <= 0.0) {
        return vec3f(0.0);
    }
    let h = normalize(v + l);
    let v_dot_h = max(dot(v, h), 0.0);
    let alpha = max(surface.roughness * surface.roughness, ALPHA_MIN);
    let specular = ggx_d(dot(n, h), alpha) * smith_v(n_dot_l, n_dot_v, alpha);
    let metal = specular * schlick(surface.albedo, v_dot_h);
    let fr = schlick(surface.dielectric.rgb, v_dot_h);
    let s = surface.dielectric.w;
    let dielectric = (1.0 - s * max(fr.x, max(fr.y, fr.z))) * surface.albedo * INV_PI + s * fr * specular;
    return mix(dielectric, metal, surface.metallic);
}

// The diffuse lobe of brdf() alone: (1 - metallic) (1 - F) baseColor / pi.
fn brdf_diffuse(surface: Surface, l: vec3f) -> vec3f {
    if (surface.model == MODEL_LAMBERTIAN) {
        return surface.albedo * INV_PI;
    }
    if (dot(surface.normal, l) <= 0.0 || dot(surface.normal, surface.view) <= 0.0) {
        return vec3f(0.0);
    }
    let h = normalize(surface.view + l);
    let fr = schlick(surface.dielectric.rgb, max(dot(surface.view, h), 0.0));
    let s = surface.dielectric.w;
    return (1.0 - surface.metallic) * (1.0 - s * max(fr.x, max(fr.y, fr.z))) * surface.albedo * INV_PI;
}

// The diffuse lobe's constant part: brdf_diffuse at normal incidence,
// (1 - metallic) (1 - F0) baseColor / pi, or albedo / pi for a Lambertian;
// 0 seen from below. Stratified mode's control variate (stratified.wgsl).
fn brdf_diffuse_constant(surface: Surface) -> vec3f {
    if (surface.model == MODEL_LAMBERTIAN) {
        return surface.albedo * INV_PI;
    }
    if (dot(surface.normal, surface.view) <= 0.0) {
        return vec3f(0.0);
    }
    let f0 = surface.dielectric;
    return (1.0 - surface.metallic) * (1.0 - f0.w * max(f0.x, max(f0.y, f0.z))) * surface.albedo * INV_PI;
}

// How often sample_brdf takes the specular lobe (0 for a Lambertian).
fn specular_probability(surface: Surface) -> f32 {
    if (surface.model == MODEL_LAMBERTIAN) {
        return 0.0;
    }
    let f0 = surface.dielectric.w * max(surface.dielectric.x, max(surface.dielectric.y, surface.dielectric.z));
    let p = f0 + (1.0 - f0) * surface.metallic;
    return clamp(p, 0.1, 0.9);
}

fn smith_g1(n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    return 2.0 * n_dot_v / (n_dot_v + sqrt(a2 + (1.0 - a2) * n_dot_v * n_dot_v));
}

// A microfacet normal (local frame) visible from v_local.
fn sample_vndf(v: vec3f, alpha: f32, u: vec2f) -> vec3f {
    let vh = normalize(vec3f(alpha * v.x, alpha * v.y, v.z));
    let len2 = vh.x * vh.x + vh.y * vh.y;
    var t1 = vec3f(1.0, 0.0, 0.0);
    if (len2 > 0.0) {
        t1 = vec3f(-vh.y, vh.x, 0.0) / sqrt(len2);
    }
    let t2 = cross(vh, t1);
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let p1 = r * cos(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * r * sin(phi);
    let nh = p1 * t1 + p2 * t2 + sqrt(max(1.0 - p1 * p1 - p2 * p2, 0.0)) * vh;
    return normalize(vec3f(alpha * nh.x, alpha * nh.y, max(nh.z, 0.0)));
}

// The specular lobe's own density of l (visible normals, reflected).
fn specular_pdf(surface: Surface, l: vec3f) -> f32 {
    let n_dot_v = dot(surface.normal, surface.view);
    let n_dot_l = dot(surface.normal, l);
    if (n_dot_v <= 0.0 || n_dot_l <= 0.0) {
        return 0.0;
    }
    let h = normalize(surface.view + l);
    let alpha = max(surface.roughness * surface.roughness, ALPHA_MIN);
    return smith_g1(n_dot_v, alpha) * ggx_d(dot(surface.normal, h), alpha) / (4.0 * n_dot_v);
}

// The solid-angle density with which sample_brdf draws the world direction l.
fn brdf_pdf(surface: Surface, l: vec3f) -> f32 {
    let n_dot_l = dot(surface.normal, l);
    if (n_dot_l <= 0.0 || dot(surface.normal, surface.view) <= 0.0) {
        return 0.0;
    }
    let p = specular_probability(surface);
    var pdf = (1.0 - p) * n_dot_l * INV_PI;
    if (p > 0.0) {
        pdf += p * specular_pdf(surface, l);
    }
    return pdf;
}

// A world direction drawn from the BRDF (lobe chosen by w), or the zero
// vector when it falls below the surface.
fn sample_brdf(surface: Surface, u: vec2f, w: f32) -> vec3f {
    if (w < specular_probability(surface)) {
        return sample_specular(surface, u);
    }
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let l = vec3f(r * cos(phi), r * sin(phi), sqrt(max(1.0 - u.x, 0.0)));
    if (l.z <= 0.0) {
        return vec3f(0.0);
    }
    return normalize(from_local(basis_about(surface.normal), l));
}

// A world direction drawn from the specular lobe (GGX visible normals,
// reflected about the view), density specular_pdf; the zero vector when the
// view or the reflection falls below the surface.
fn sample_specular(surface: Surface, u: vec2f) -> vec3f {
    let f = basis_about(surface.normal);
    let v = to_local(f, surface.view);
    if (v.z <= 0.0) {
        return vec3f(0.0);
    }
    let alpha = max(surface.roughness * surface.roughness, ALPHA_MIN);
    let h = sample_vndf(v, alpha, u);
    let l = 2.0 * dot(v, h) * h - v;
    if (l.z <= 0.0) {
        return vec3f(0.0);
    }
    return normalize(from_local(f, l));
}
