//! Order-2 spherical harmonics of a map (`sh`): the basis and its order
//! against the design's own six-digit constants, analytic maps (constant,
//! one clamped cosine lobe, one bright texel), and on the shared maps the
//! SH irradiance of the sun's residual against the exact irradiance.

use crate::common;

use std::f64::consts::PI;

use glam::DVec3;
use mediancut_core::EnvMap;
use mediancut_core::envmap::{EnvTransform, row_solid_angle, uv_to_direction_f64};
use mediancut_core::lights::{SunOptions, find_sun};
use mediancut_core::sh::{Sh9, basis, exact_irradiance};

/// docs/design.md's basis as written there, six digits, typed apart from
/// the closed forms `sh::basis` computes.
fn design_basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282095,
        0.488603 * y,
        0.488603 * z,
        0.488603 * x,
        1.092548 * x * y,
        1.092548 * y * z,
        0.315392 * (3.0 * z * z - 1.0),
        1.092548 * x * z,
        0.546274 * (x * x - y * y),
    ]
}

const BAND_FACTOR: [f64; 9] = [
    PI,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
];

fn directions(n: usize) -> Vec<DVec3> {
    // A Fibonacci spiral: n directions spread evenly over the sphere.
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - y * y).sqrt();
            let phi = golden * i as f64;
            DVec3::new(r * phi.cos(), y, r * phi.sin())
        })
        .collect()
}

#[test]
fn the_basis_is_the_designs() {
    for d in directions(50) {
        for (a, b) in basis(d).iter().zip(design_basis(d)) {
            assert!((a - b).abs() < 2e-6, "{d}: {a} against {b}");
        }
    }
}

#[test]
fn a_constant_map_has_only_the_constant_term() {
    // (The texel-centre rule of the design leaves band 2 a trace of the
    // rows' curvature, 6e-6 a unit of radiance at 1024 wide, a quarter of
    // that at 2048.)
    let map = EnvMap::uniform(2048, 1024, [1.0, 0.5, 2.0]);
    let sh = Sh9::of_map(&map, &EnvTransform::default());
    let y0 = basis(DVec3::Y)[0];
    for (i, c) in sh.0.iter().enumerate() {
        for (k, &l) in [1.0, 0.5, 2.0].iter().enumerate() {
            let expected = if i == 0 { l * y0 * 4.0 * PI } else { 0.0 };
            assert!(
                (c[k] - expected).abs() < 1e-5,
                "L_{i}[{k}] = {} against {expected}",
                c[k]
            );
        }
    }
    // Its irradiance is pi L at every normal, and SH order 2 has it exactly.
    let e = sh.irradiance();
    for n in directions(20) {
        let got = e.eval(n);
        assert!((got[2] - 2.0 * PI).abs() < 1e-4, "{n}: {got:?}");
    }
}

#[test]
fn one_clamped_cosine_lobe_projects_as_funk_hecke_says() {
    // L(d) = max(0, d . a): by the Funk-Hecke theorem L_i = A_l Y_i(a),
    // so the irradiance coefficients are A_l^2 Y_i(a).
    let a = DVec3::new(0.3, 0.8, -0.5).normalize();
    let (w, h) = (2048u32, 1024u32);
    let mut texels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let d = DVec3::from(uv_to_direction_f64(
                (x as f64 + 0.5) / w as f64,
                (y as f64 + 0.5) / h as f64,
            ));
            texels.push([d.dot(a).max(0.0) as f32; 3]);
        }
    }
    let map = EnvMap::from_texels("cosine lobe", w, h, texels);
    let sh = Sh9::of_map(&map, &EnvTransform::default());
    let e = sh.irradiance();
    let ya = basis(a);
    let mut worst = 0.0f64;
    for i in 0..9 {
        let expected = BAND_FACTOR[i] * ya[i];
        worst = worst.max((sh.0[i][0] - expected).abs());
        worst = worst.max((e.0[i][0] - BAND_FACTOR[i] * expected).abs());
    }
    println!("cosine lobe: largest coefficient error {worst:.2e}");
    assert!(worst < 1e-5, "largest coefficient error {worst}");
}

#[test]
fn one_bright_texel_projects_to_its_direction() {
    let (w, h) = (64u32, 32u32);
    let mut map = EnvMap::uniform(w, h, [0.0; 3]);
    let (x, y) = (41u32, 9u32);
    *map.texel_mut(x, y) = [3.0, 2.0, 1.0];
    let omega = row_solid_angle(w, h, y);
    let d = DVec3::from(uv_to_direction_f64(
        (x as f64 + 0.5) / w as f64,
        (y as f64 + 0.5) / h as f64,
    ));
    // In the map's frame, and turned by a rotation of the map about +Y
    // (and scaled): the coefficients follow the world direction.
    let transform = EnvTransform {
        rotate_deg: 90.0,
        scale: 2.0,
    };
    for (t, world, scale) in [
        (EnvTransform::default(), d, 1.0),
        (transform, transform.world_from_map().as_dmat3() * d, 2.0),
    ] {
        let sh = Sh9::of_map(&map, &t);
        for (i, b) in design_basis(world).iter().enumerate() {
            for (k, l) in [3.0, 2.0, 1.0].iter().enumerate() {
                let expected = l * b * omega * scale;
                assert!(
                    (sh.0[i][k] - expected).abs() < 1e-5 * expected.abs().max(1e-3),
                    "L_{i}[{k}] = {} against {expected}",
                    sh.0[i][k]
                );
            }
        }
    }
}

/// The relative RMS error of the SH irradiance against the exact one over
/// many normals, relative to the exact irradiance's RMS.
fn sh_irradiance_error(map: &EnvMap) -> f64 {
    let t = EnvTransform::default();
    let e = Sh9::of_map(map, &t).irradiance();
    let (mut se, mut sq) = (0.0f64, 0.0f64);
    for n in directions(200) {
        let exact = exact_irradiance(map, &t, n);
        let approx = e.eval(n);
        for c in 0..3 {
            se += (approx[c] - exact[c]).powi(2);
            sq += exact[c].powi(2);
        }
    }
    (se / sq).sqrt()
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn sh_irradiance_of_the_shared_maps_against_the_exact_one() {
    // The approximation engines accept: order-2 SH irradiance of the map
    // without its sun (the engine's ambient), and of the whole map, against
    // the exact irradiance at 200 normals. Printed, since this is what a
    // user is told; bounded, so that a broken projection fails.
    for (name, has_sun) in [
        ("KernerEnvLatLong.exr", true),
        ("potsdamer_platz_1k.hdr", false),
        ("studio_small_03_1k.hdr", false),
    ] {
        let map = common::load_asset_map(&common::assets().join("env").join(name));
        let found = find_sun(&map, &EnvTransform::default(), &SunOptions::default()).unwrap();
        assert_eq!(found.sun.is_some(), has_sun, "{name}: {:?}", found.no_sun);
        let (residual, whole) = (
            sh_irradiance_error(&found.residual),
            sh_irradiance_error(&map),
        );
        match &found.sun {
            Some(sun) => println!(
                "{name}: sun toward {:?}, {:.2} degrees, {:.1} % of the light; SH9 irradiance error: residual {:.2} %, whole map {:.2} %",
                sun.direction,
                sun.angle_deg,
                100.0 * sun.share,
                100.0 * residual,
                100.0 * whole
            ),
            None => println!(
                "{name}: no sun ({}); SH9 irradiance error {:.2} %",
                found.no_sun.as_deref().unwrap_or(""),
                100.0 * whole
            ),
        }
        assert!(
            residual < 0.1,
            "{name}: residual's SH irradiance is {residual} off"
        );
    }
}
