//! The glTF 2.0 metallic-roughness BRDF on the CPU, in the specification's
//! normative form (Appendix B): the twin the GPU shading is tested against.
//!
//! ```text
//! f        = mix(dielectric, metal, metallic)
//! metal    = specular * conductor_fresnel(f0 = baseColor, v.h)
//! dielectric = fresnel_mix(ior, specular, specularColor,
//!                          base = baseColor / pi, layer = specular)
//! specular = D_GGX(n.h) * V_GGX(n.l, n.v)      (height-correlated Smith)
//! alpha    = max(roughness^2, ALPHA_MIN)
//! ```
//!
//! with Schlick's Fresnel in both mixes. The dielectric's Fresnel is that
//! of KHR_materials_ior and KHR_materials_specular: `f0 = min(((ior - 1) /
//! (ior + 1))^2 specularColor, 1)`, `F = f0 + (1 - f0) (1 - v.h)^5` (RGB),
//! and `fresnel_mix = (1 - specular max(F)) base + specular F layer`; glTF's
//! defaults (ior 1.5, specular 1, white) give `f0 = 0.04` and the core
//! specification's form. `eval` is `f` alone (the caller
//! multiplies by `n.l`); `sample` draws the diffuse lobe by cosine and the
//! specular one by the GGX distribution of visible normals (Heitz 2018),
//! and `pdf` is the density of that mixture over solid angle. Directions
//! are in the shading frame (+Z the normal) and point away from the surface.

use std::f64::consts::PI;

use glam::DVec3;

/// The smallest GGX alpha used: `roughness^2` below it is clamped, so
/// that a perfectly smooth material keeps a (very narrow) lobe.
pub const ALPHA_MIN: f64 = 1e-3;

/// The index of refraction of glTF's dielectric (KHR_materials_ior's default).
pub const IOR: f64 = 1.5;

/// A metallic-roughness material at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetallicRoughness {
    pub base_color: DVec3,
    pub metallic: f64,
    pub roughness: f64,
    /// The dielectric's Fresnel at normal incidence (KHR_materials_ior and
    /// _specular's `f0`; 0.04 by default).
    pub dielectric_f0: DVec3,
    /// KHR_materials_specular's `specular` (1 by default).
    pub specular_weight: f64,
}

/// glTF's default dielectric: ior 1.5, specular 1, white: f0 = 0.04.
pub const DEFAULT_DIELECTRIC_F0: f64 = 0.04;

/// KHR_materials_ior and _specular's dielectric `f0`:
/// `min(((ior - 1) / (ior + 1))^2 specularColor, 1)`.
pub fn dielectric_f0(ior: f64, specular_color: DVec3) -> DVec3 {
    let r = ((ior - 1.0) / (ior + 1.0)).powi(2);
    (r * specular_color).min(DVec3::ONE)
}

impl MetallicRoughness {
    /// glTF's default dielectric (ior 1.5, specular 1, white).
    pub fn new(base_color: DVec3, metallic: f64, roughness: f64) -> Self {
        MetallicRoughness {
            base_color,
            metallic,
            roughness,
            dielectric_f0: DVec3::splat(DEFAULT_DIELECTRIC_F0),
            specular_weight: 1.0,
        }
    }

    pub fn alpha(&self) -> f64 {
        (self.roughness * self.roughness).max(ALPHA_MIN)
    }

    /// `f(v, l)`, RGB; zero unless both directions are above the surface.
    pub fn eval(&self, v: DVec3, l: DVec3) -> DVec3 {
        if v.z <= 0.0 || l.z <= 0.0 {
            return DVec3::ZERO;
        }
        let h = (v + l).normalize();
        let v_dot_h = v.dot(h).max(0.0);
        let specular = ggx_d(h.z, self.alpha()) * smith_v(l.z, v.z, self.alpha());
        let metal = specular * schlick(self.base_color, v_dot_h);
        let fr = schlick(self.dielectric_f0, v_dot_h);
        let s = self.specular_weight;
        let dielectric = (1.0 - s * fr.max_element()) * self.base_color / PI + s * fr * specular;
        dielectric.lerp(metal, self.metallic)
    }

    /// How often `sample` takes the specular lobe: its weight in the
    /// material at normal incidence, kept away from 0 and 1.
    pub fn specular_probability(&self) -> f64 {
        let dielectric = self.specular_weight * self.dielectric_f0.max_element();
        let p = dielectric + (1.0 - dielectric) * self.metallic;
        p.clamp(0.1, 0.9)
    }

    /// Draw `l` for `v` from two uniform numbers and a lobe choice `w`
    /// in [0, 1): `(l, pdf)`, `None` below the surface.
    pub fn sample(&self, v: DVec3, u: [f64; 2], w: f64) -> Option<(DVec3, f64)> {
        if v.z <= 0.0 {
            return None;
        }
        let l = if w < self.specular_probability() {
            let h = sample_vndf(v, self.alpha(), u);
            2.0 * v.dot(h) * h - v
        } else {
            let r = u[0].sqrt();
            let phi = 2.0 * PI * u[1];
            DVec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u[0]).max(0.0).sqrt())
        };
        (l.z > 0.0).then(|| (l, self.pdf(v, l)))
    }

    /// The solid-angle density with which `sample` draws `l` for `v`.
    pub fn pdf(&self, v: DVec3, l: DVec3) -> f64 {
        if v.z <= 0.0 || l.z <= 0.0 {
            return 0.0;
        }
        let p = self.specular_probability();
        let h = (v + l).normalize();
        let alpha = self.alpha();
        // Visible normals: D_v(h) = G1(v) max(0, v.h) D(h) / n.v, and the
        // reflection's Jacobian 1 / (4 v.h).
        let specular = smith_g1(v.z, alpha) * ggx_d(h.z, alpha) / (4.0 * v.z);
        p * specular + (1.0 - p) * l.z / PI
    }
}

/// Schlick's Fresnel: `f0 + (1 - f0) (1 - cos)^5`.
fn schlick(f0: DVec3, cos: f64) -> DVec3 {
    f0 + (DVec3::ONE - f0) * (1.0 - cos).clamp(0.0, 1.0).powi(5)
}

/// The GGX (Trowbridge-Reitz) distribution of normals.
pub fn ggx_d(n_dot_h: f64, alpha: f64) -> f64 {
    if n_dot_h <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    a2 / (PI * t * t)
}

/// The height-correlated Smith visibility `G2 / (4 n.l n.v)`.
pub fn smith_v(n_dot_l: f64, n_dot_v: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt();
    let gl = n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt();
    let d = gv + gl;
    if d > 0.0 { 0.5 / d } else { 0.0 }
}

/// Smith's masking of one direction.
fn smith_g1(n_dot_v: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    2.0 * n_dot_v / (n_dot_v + (a2 + (1.0 - a2) * n_dot_v * n_dot_v).sqrt())
}

/// A microfacet normal from the distribution of normals visible from `v`
/// (Heitz 2018, "Sampling the GGX Distribution of Visible Normals").
fn sample_vndf(v: DVec3, alpha: f64, u: [f64; 2]) -> DVec3 {
    // The view in the hemisphere configuration.
    let vh = DVec3::new(alpha * v.x, alpha * v.y, v.z).normalize();
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if len2 > 0.0 {
        DVec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
    } else {
        DVec3::X
    };
    let t2 = vh.cross(t1);
    let r = u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
    // Back to the ellipsoid configuration.
    DVec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize()
}

/// The split sum's scale and bias for the specular lobe (Karis 2013): for
/// GGX `alpha` and `n . v`, `(A, B)` such that the lobe's directional
/// albedo with Schlick's Fresnel is `F0 A + B`, by `samples` Hammersley
/// draws of `D(h) (n . h)` and this module's height-correlated Smith
/// visibility: `A = mean (1 - Fc) W`, `B = mean Fc W`, `Fc = (1 - v.h)^5`,
/// `W = 4 V (n . l) (v . h) / (n . h)` (the estimator's weight).
pub fn split_sum(n_dot_v: f64, alpha: f64, samples: u32) -> [f64; 2] {
    let n_dot_v = n_dot_v.clamp(1e-4, 1.0);
    let v = DVec3::new((1.0 - n_dot_v * n_dot_v).sqrt(), 0.0, n_dot_v);
    let a2 = alpha * alpha;
    let (mut a, mut b) = (0.0f64, 0.0f64);
    for k in 0..samples {
        let u0 = (k as f64 + 0.5) / samples as f64;
        let u1 = k.reverse_bits() as f64 / 4294967296.0;
        let cos2 = (1.0 - u0) / (1.0 + (a2 - 1.0) * u0);
        let (cos_h, sin_h) = (cos2.sqrt(), (1.0 - cos2).max(0.0).sqrt());
        let phi = 2.0 * PI * u1;
        let h = DVec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
        let v_dot_h = v.dot(h);
        let l = 2.0 * v_dot_h * h - v;
        if l.z <= 0.0 || v_dot_h <= 0.0 {
            continue;
        }
        let w = 4.0 * smith_v(l.z, n_dot_v, alpha) * l.z * v_dot_h / cos_h;
        let fc = (1.0 - v_dot_h).powi(5);
        a += (1.0 - fc) * w;
        b += fc * w;
    }
    [a / samples as f64, b / samples as f64]
}
