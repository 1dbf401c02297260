//! The CPU twin of the glTF metallic-roughness BRDF against closed forms
//! and numerical quadrature: the white GGX metal's albedo at roughness 1,
//! a white furnace below 1 for each lobe, reciprocity, the sampling's
//! density integrating to 1, matching its samples (chi-square) and giving
//! the quadrature's albedo.

use crate::common;

use std::f64::consts::PI;

use common::Pcg;
use glam::DVec3;
use mediancut_core::brdf::MetallicRoughness;

fn direction(z: f64, phi: f64) -> DVec3 {
    let r = (1.0 - z * z).max(0.0).sqrt();
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// The integral of `g(l)` over the hemisphere by the midpoint rule in
/// (cos theta, phi): equal solid angles, `2 pi / (nz nphi)` each.
fn hemisphere(nz: usize, nphi: usize, mut g: impl FnMut(DVec3) -> f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..nz {
        let z = (i as f64 + 0.5) / nz as f64;
        for j in 0..nphi {
            let phi = 2.0 * PI * (j as f64 + 0.5) / nphi as f64;
            sum += g(direction(z, phi));
        }
    }
    sum * 2.0 * PI / (nz * nphi) as f64
}

/// Directional albedo (the red channel) of `m` seen from `v`, by quadrature.
fn albedo(m: &MetallicRoughness, v: DVec3) -> f64 {
    hemisphere(800, 400, |l| m.eval(v, l).x * l.z)
}

/// The same by importance sampling (for lobes too narrow for the grid).
fn albedo_sampled(m: &MetallicRoughness, v: DVec3, rng: &mut Pcg, n: usize) -> f64 {
    let mut sum = 0.0;
    for _ in 0..n {
        if let Some((l, pdf)) = m.sample(v, [rng.next_f64(), rng.next_f64()], rng.next_f64()) {
            sum += m.eval(v, l).x * l.z / pdf;
        }
    }
    sum / n as f64
}

fn white_metal(roughness: f64) -> MetallicRoughness {
    MetallicRoughness::new(DVec3::ONE, 1.0, roughness)
}

#[test]
fn white_metal_at_roughness_one_reflects_one_minus_ln_2_at_normal_incidence() {
    let a = albedo(&white_metal(1.0), DVec3::Z);
    assert!((a - (1.0 - 2f64.ln())).abs() < 2e-4, "albedo {a}");
}

#[test]
fn each_lobe_reflects_at_most_what_arrives() {
    let mut rng = Pcg::new(21);
    for roughness in [0.05, 0.3, 0.6, 1.0] {
        for z in [0.05, 0.3, 0.7, 1.0] {
            let v = direction(z, 0.4);
            let dielectric_material = MetallicRoughness {
                metallic: 0.0,
                ..white_metal(roughness)
            };
            // Quadrature resolves the broad lobes; sampling the narrow one.
            let (metal, dielectric) = if roughness < 0.2 {
                (
                    albedo_sampled(&white_metal(roughness), v, &mut rng, 200_000),
                    albedo_sampled(&dielectric_material, v, &mut rng, 200_000),
                )
            } else {
                (
                    albedo(&white_metal(roughness), v),
                    albedo(&dielectric_material, v),
                )
            };
            // The specular lobe (a white metal is nothing else) loses energy
            // at high roughness, single scattering; it never creates any.
            assert!(
                metal <= 1.0 + 5e-3,
                "metal, roughness {roughness}, n.v {z}: {metal}"
            );
            assert!(metal > 0.2, "{metal}");
            // The dielectric's Fresnel mix of its two lobes, as the
            // specification writes it, is not energy conserving away from
            // normal incidence (each direction's own Fresnel weights the
            // diffuse lobe: a white smooth dielectric seen at n.v = 0.3
            // reflects about 1.15); seen head on it stays below 1.
            if z == 1.0 {
                assert!(
                    dielectric <= 1.0 + 5e-3,
                    "dielectric, roughness {roughness}, head on: {dielectric}"
                );
            }
            assert!(dielectric > 0.5, "{dielectric}");
        }
    }
    // A black dielectric keeps only its specular layer: about 4 % at normal incidence.
    let black = MetallicRoughness::new(DVec3::ZERO, 0.0, 0.5);
    let a = albedo(&black, DVec3::Z);
    assert!(a > 0.02 && a < 0.06, "{a}");
}

#[test]
fn the_brdf_is_reciprocal() {
    let mut rng = Pcg::new(5);
    for _ in 0..1000 {
        let m = MetallicRoughness::new(
            DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()),
            rng.next_f64(),
            rng.next_f64(),
        );
        let v = direction(rng.next_f64(), 2.0 * PI * rng.next_f64());
        let l = direction(rng.next_f64(), 2.0 * PI * rng.next_f64());
        let (a, b) = (m.eval(v, l), m.eval(l, v));
        assert!((a - b).length() <= 1e-9 * a.length().max(1.0), "{a} vs {b}");
    }
}

#[test]
fn the_sampling_density_integrates_to_one_and_gives_the_albedo() {
    let mut rng = Pcg::new(9);
    for (roughness, metallic) in [(0.2, 1.0), (0.5, 0.0), (0.8, 0.5), (1.0, 1.0)] {
        let m = MetallicRoughness::new(DVec3::new(0.9, 0.6, 0.3), metallic, roughness);
        let v = direction(0.6, 1.0);
        // A sub-probability: reflections below the surface are lost (sample
        // returns None: a third of them for a rough metal seen at n.v =
        // 0.6), so the density over the hemisphere is at most 1.
        let total = hemisphere(1200, 600, |l| m.pdf(v, l));
        assert!(
            total < 1.0 + 5e-3 && total > 0.5,
            "roughness {roughness}: pdf integrates to {total}"
        );
        // Importance-sampled albedo against quadrature.
        let estimate = albedo_sampled(&m, v, &mut rng, 200_000);
        let exact = albedo(&m, v);
        assert!(
            (estimate / exact - 1.0).abs() < 0.01,
            "roughness {roughness}: {estimate} vs {exact}"
        );
    }
}

#[test]
fn samples_follow_the_density_chi_square() {
    let mut rng = Pcg::new(13);
    let (nz, nphi) = (16usize, 16usize);
    for roughness in [0.3, 0.7] {
        let m = MetallicRoughness::new(DVec3::splat(0.8), 0.5, roughness);
        let v = direction(0.5, 0.0);
        let n = 200_000usize;
        let mut observed = vec![0usize; nz * nphi];
        for _ in 0..n {
            if let Some((l, _)) = m.sample(v, [rng.next_f64(), rng.next_f64()], rng.next_f64()) {
                let i = ((l.z * nz as f64) as usize).min(nz - 1);
                let phi = l.y.atan2(l.x).rem_euclid(2.0 * PI);
                let j = ((phi / (2.0 * PI) * nphi as f64) as usize).min(nphi - 1);
                observed[i * nphi + j] += 1;
            }
        }
        // Expected counts: the density integrated over each bin (8 x 8 points).
        let mut chi2 = 0.0;
        let mut dof = 0;
        for i in 0..nz {
            for j in 0..nphi {
                let mut p = 0.0;
                for a in 0..8 {
                    for b in 0..8 {
                        let z = (i as f64 + (a as f64 + 0.5) / 8.0) / nz as f64;
                        let phi = 2.0 * PI * (j as f64 + (b as f64 + 0.5) / 8.0) / nphi as f64;
                        p += m.pdf(v, direction(z, phi));
                    }
                }
                let expected = p / 64.0 * (2.0 * PI / (nz * nphi) as f64) * n as f64;
                if expected > 5.0 {
                    let o = observed[i * nphi + j] as f64;
                    chi2 += (o - expected).powi(2) / expected;
                    dof += 1;
                }
            }
        }
        let limit = dof as f64 + 5.0 * (2.0 * dof as f64).sqrt();
        assert!(
            chi2 < limit,
            "roughness {roughness}: chi-square {chi2} over {dof} bins"
        );
    }
}

#[test]
fn an_ior_of_one_leaves_the_dielectric_lambertian() {
    // KHR_materials_ior 1: f0 = 0, so at normal incidence the dielectric
    // has no specular layer and its diffuse is the whole base colour; a
    // specular weight of 0 removes the layer at every angle.
    let base = DVec3::new(0.6, 0.4, 0.2);
    let v = DVec3::Z;
    let l = DVec3::new(0.3, 0.0, 1.0).normalize();
    let mut m = MetallicRoughness::new(base, 0.0, 0.5);
    m.dielectric_f0 = mediancut_core::brdf::dielectric_f0(1.0, DVec3::ONE);
    assert_eq!(m.dielectric_f0, DVec3::ZERO);
    m.specular_weight = 0.0;
    let f = m.eval(v, l);
    assert!((f - base / PI).abs().max_element() < 1e-12, "{f}");
    // The default is the core specification's f0 = 0.04.
    let d = mediancut_core::brdf::dielectric_f0(mediancut_core::brdf::IOR, DVec3::ONE);
    assert!((d - DVec3::splat(0.04)).abs().max_element() < 1e-12);
}
