//! Median cut: energy, placement, the latitude correction and convergence of
//! diffuse irradiance, on synthetic maps and (ignored by default) real ones.

use crate::common;

use common::{Pcg, asset_maps, gradient_map, load_asset_map};
use glam::{DVec3, Vec2};
use mediancut_core::EnvMap;
use mediancut_core::envmap::{EnvTransform, uv_to_direction, uv_to_direction_f64};
use mediancut_core::lights::{CutOptions, Placement, cut_lights};
use mediancut_core::partition::{EnergyTable, Region, Splitter, partition};
use proptest::prelude::*;

fn cut(map: &EnvMap, n: usize, placement: Placement) -> mediancut_core::LightSet {
    cut_lights(
        map,
        &EnvTransform::default(),
        &CutOptions {
            lights: n,
            placement,
            ..Default::default()
        },
    )
    .unwrap()
}

fn assert_energy_conserved(map: &EnvMap, n: usize, placement: Placement) {
    let set = cut(map, n, placement);
    let exact = map.integral();
    let sum = set.total_irradiance();
    for c in 0..3 {
        let rel = (sum[c] - exact[c]).abs() / exact[c].abs().max(1e-300);
        assert!(
            rel < 1e-9 || (exact[c] == 0.0 && sum[c] == 0.0),
            "{} n={n} channel {c}: lights {} map {} (rel {rel:e})",
            map.name,
            sum[c],
            exact[c]
        );
    }
    for c in 0..3 {
        assert!((set.map.integral[c] - exact[c]).abs() <= 1e-9 * exact[c].abs());
    }
}

#[test]
fn energy_is_conserved_on_synthetic_maps() {
    let maps = [
        gradient_map(256, 128),
        EnvMap::uniform(64, 32, [1.0, 2.0, 3.0]),
        mediancut_core::sky::default_sky(512),
    ];
    for map in &maps {
        for n in [1, 3, 16, 64, 100, 256] {
            for placement in [Placement::Centroid, Placement::Center, Placement::Lum2] {
                assert_energy_conserved(map, n, placement);
            }
        }
    }
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn energy_is_conserved_on_real_maps() {
    for path in asset_maps() {
        let map = load_asset_map(&path);
        for n in [1, 16, 64, 256, 1000, 4096] {
            assert_energy_conserved(&map, n, Placement::Centroid);
        }
    }
}

#[test]
fn a_single_bright_texel_draws_every_light_carrying_energy() {
    let (w, h) = (128u32, 64u32);
    let (tx, ty) = (77u32, 20u32);
    let mut map = EnvMap::uniform(w, h, [0.0; 3]);
    *map.texel_mut(tx, ty) = [10.0, 20.0, 30.0];
    let texel_dir = DVec3::from(uv_to_direction_f64(
        (tx as f64 + 0.5) / w as f64,
        (ty as f64 + 0.5) / h as f64,
    ));
    for n in [1, 2, 8, 64, 100] {
        for placement in [Placement::Centroid, Placement::Lum2] {
            let set = cut(&map, n, placement);
            let lit: Vec<_> = set
                .lights
                .iter()
                .filter(|l| l.irradiance.iter().any(|&c| c > 0.0))
                .collect();
            // The texel lies in exactly one region, which holds all the energy.
            assert_eq!(lit.len(), 1, "n={n}");
            let d = DVec3::from(lit[0].direction);
            assert!(
                d.dot(texel_dir) > 1.0 - 1e-12,
                "n={n}: light {d} vs texel {texel_dir}"
            );
            let expected = 30.0 * map.row_solid_angle(ty);
            assert!((lit[0].irradiance[2] - expected).abs() < 1e-12 * expected);
        }
    }
}

#[test]
fn a_uniform_map_gives_equal_regions_and_no_mean_direction() {
    let map = EnvMap::uniform(1024, 512, [1.0; 3]);
    for n in [4usize, 16, 64, 256] {
        let set = cut(&map, n, Placement::Centroid);
        let energies: Vec<f64> = set.lights.iter().map(|l| l.irradiance[0]).collect();
        let mean = energies.iter().sum::<f64>() / n as f64;
        // Equal energy up to the quantisation of cuts to pixel boundaries.
        let worst = energies
            .iter()
            .map(|e| (e / mean - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.03, "n={n}: worst energy deviation {worst}");
        // Energy is solid angle on a uniform map of radiance 1.
        assert!((mean - 4.0 * std::f64::consts::PI / n as f64).abs() < 1e-9);
        let mut weighted = DVec3::ZERO;
        for l in &set.lights {
            weighted += DVec3::from(l.direction) * l.irradiance[0];
        }
        let mean_dir = weighted / (4.0 * std::f64::consts::PI);
        assert!(mean_dir.length() < 0.01, "n={n}: mean direction {mean_dir}");
    }
}

#[test]
fn the_latitude_correction_splits_polar_regions_across_their_height() {
    // A region at the north pole, 12 pixels wide and 10 tall: wider than tall
    // in pixels, and in angle too if latitude is ignored (12 x 2pi/256 > 10 x
    // pi/128), but at theta ~ 0.12 rad its true angular width is a seventh of
    // its height.
    let (w, h) = (256u32, 128u32);
    let map = EnvMap::uniform(w, h, [1.0; 3]);
    let table = EnergyTable::new(&map);
    let polar = Region {
        x0: 0,
        y0: 0,
        x1: 12,
        y1: 10,
    };
    let angular_width = 12.0
        * (2.0 * std::f64::consts::PI / w as f64)
        * (std::f64::consts::PI * 5.0 / h as f64).sin();
    let angular_height = 10.0 * std::f64::consts::PI / h as f64;
    assert!(angular_width < angular_height, "test premise");
    let (a, b) = table.split(&polar).unwrap();
    assert_eq!(
        (a.x0, a.x1, b.x0, b.x1),
        (0, 12, 0, 12),
        "split across the height"
    );
    assert!(a.y1 == b.y0 && a.y0 == 0 && b.y1 == 10);
    // The same rectangle on the equator is wider than tall in angle: split across x.
    let equatorial = Region {
        x0: 0,
        y0: 59,
        x1: 12,
        y1: 69,
    };
    let (a, b) = table.split(&equatorial).unwrap();
    assert_eq!((a.y0, a.y1, b.y0, b.y1), (59, 69, 59, 69));
}

/// `integral of L max(0, n.w) dw` over the piecewise-constant map, by 2x2
/// sub-pixel quadrature (orders of magnitude finer than any light set).
fn exact_irradiance(map: &EnvMap, normals: &[DVec3]) -> Vec<f64> {
    let (w, h) = (map.width(), map.height());
    let mut out = vec![0.0; normals.len()];
    for y in 0..h {
        let omega = map.row_solid_angle(y) / 4.0;
        for x in 0..w {
            let lum = mediancut_core::color::luminance(map.texel(x, y)) as f64;
            if lum == 0.0 {
                continue;
            }
            for (sx, sy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                let d = DVec3::from(uv_to_direction_f64(
                    (x as f64 + sx) / w as f64,
                    (y as f64 + sy) / h as f64,
                ));
                for (e, n) in out.iter_mut().zip(normals) {
                    *e += lum * omega * n.dot(d).max(0.0);
                }
            }
        }
    }
    out
}

fn irradiance_error(map: &EnvMap, n_lights: usize, normals: &[DVec3], exact: &[f64]) -> f64 {
    let set = cut(map, n_lights, Placement::Centroid);
    let scale = exact.iter().sum::<f64>() / exact.len() as f64;
    let mut err = 0.0;
    for (n, e) in normals.iter().zip(exact) {
        let approx = mediancut_core::color::luminance_f64(set.irradiance_at(*n));
        err += (approx - e).abs();
    }
    err / normals.len() as f64 / scale
}

fn check_irradiance_converges(map: &EnvMap) -> (f64, f64) {
    let mut rng = Pcg::new(7);
    let normals: Vec<DVec3> = (0..200).map(|_| rng.unit_vector()).collect();
    let exact = exact_irradiance(map, &normals);
    let e16 = irradiance_error(map, 16, &normals, &exact);
    let e256 = irradiance_error(map, 256, &normals, &exact);
    assert!(
        e256 < e16,
        "{}: error at 256 lights {e256} not below error at 16 {e16}",
        map.name
    );
    (e16, e256)
}

#[test]
fn diffuse_irradiance_converges_on_synthetic_maps() {
    let (e16, e256) = check_irradiance_converges(&gradient_map(256, 128));
    assert!(
        e256 < 0.01,
        "gradient: 256 lights still {e256} off ({e16} at 16)"
    );
    check_irradiance_converges(&mediancut_core::sky::default_sky(512));
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn diffuse_irradiance_converges_on_real_maps() {
    for path in asset_maps() {
        let map = load_asset_map(&path);
        let (e16, e256) = check_irradiance_converges(&map);
        println!(
            "{}: mean relative error 16 lights {e16:.5}, 256 lights {e256:.5}",
            path.display()
        );
    }
}

#[test]
fn rotation_turns_light_directions_and_scale_multiplies_irradiance() {
    let map = gradient_map(128, 64);
    let base = cut(&map, 16, Placement::Centroid);
    let turned = cut_lights(
        &map,
        &EnvTransform {
            rotate_deg: 90.0,
            scale: 2.0,
        },
        &CutOptions {
            lights: 16,
            placement: Placement::Centroid,
            ..Default::default()
        },
    )
    .unwrap();
    let rot = glam::DMat3::from_rotation_y(90f64.to_radians());
    for (a, b) in base.lights.iter().zip(&turned.lights) {
        assert_eq!(a.region, b.region);
        let expect = rot * DVec3::from(a.direction);
        assert!((expect - DVec3::from(b.direction)).length() < 1e-6);
        assert!((b.irradiance[0] - 2.0 * a.irradiance[0]).abs() < 1e-12);
    }
    let _ = uv_to_direction(Vec2::ZERO);
}

fn arbitrary_map() -> impl Strategy<Value = EnvMap> {
    (1u32..24, 1u32..16).prop_flat_map(|(w, h)| {
        let texel = prop_oneof![
            3 => (0.0f32..2.0).prop_map(|v| [v, v * 0.5, v * 0.25]),
            1 => Just([0.0f32; 3]),
            1 => (100.0f32..1e5).prop_map(|v| [v; 3]),
        ];
        proptest::collection::vec(texel, (w * h) as usize)
            .prop_map(move |t| EnvMap::from_texels("random", w, h, t))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn partition_is_exact_and_conserves_energy(map in arbitrary_map(), n in 1usize..80) {
        let (w, h) = (map.width(), map.height());
        let n = n.min((w * h) as usize);
        let table = EnergyTable::new(&map);
        let regions = partition(&table, n).unwrap();
        prop_assert_eq!(regions.len(), n);
        // Every pixel in exactly one region, no region empty.
        let mut owner = vec![0u32; (w * h) as usize];
        for r in &regions {
            prop_assert!(r.x0 < r.x1 && r.y0 < r.y1 && r.x1 <= w && r.y1 <= h);
            for y in r.y0..r.y1 {
                for x in r.x0..r.x1 {
                    owner[(y * w + x) as usize] += 1;
                }
            }
        }
        prop_assert!(owner.iter().all(|&c| c == 1));
        for placement in [Placement::Centroid, Placement::Center, Placement::Lum2] {
            let set = cut(&map, n, placement);
            let (sum, exact) = (set.total_irradiance(), map.integral());
            for c in 0..3 {
                prop_assert!((sum[c] - exact[c]).abs() <= 1e-9 * exact[c].abs() + 1e-300);
            }
            for l in &set.lights {
                // A centroid over the sphere may leave a region that wraps
                // around a pole; the rectangle's centre never does.
                if placement == Placement::Center {
                    prop_assert!(l.region.contains_uv(l.uv[0], l.uv[1], w, h), "{:?} outside {:?}", l.uv, l.region);
                }
                prop_assert!((DVec3::from(l.direction).length() - 1.0).abs() < 1e-9);
            }
        }
    }
}

/// The plain reading of the paper, written independently of the library:
/// each region's light along the normalised mean of its texels' unit
/// vectors weighted by luminance x solid angle, texel by texel.
fn reference_directions(map: &EnvMap, regions: &[Region]) -> Vec<DVec3> {
    let (w, h) = (map.width(), map.height());
    regions
        .iter()
        .map(|r| {
            let mut sum = DVec3::ZERO;
            for y in r.y0..r.y1 {
                let omega = map.row_solid_angle(y);
                for x in r.x0..r.x1 {
                    let d = DVec3::from(uv_to_direction_f64(
                        (x as f64 + 0.5) / w as f64,
                        (y as f64 + 0.5) / h as f64,
                    ));
                    sum += mediancut_core::color::luminance(map.texel(x, y)) as f64 * omega * d;
                }
            }
            sum.normalize_or_zero()
        })
        .collect()
}

/// Mean relative error of diffuse irradiance (luminance) over `normals`
/// when each light of `set` points along `directions`.
fn irradiance_error_with(
    set: &mediancut_core::LightSet,
    directions: &[DVec3],
    normals: &[DVec3],
    exact: &[f64],
) -> f64 {
    let scale = exact.iter().sum::<f64>() / exact.len() as f64;
    let mut err = 0.0;
    for (n, e) in normals.iter().zip(exact) {
        let approx: f64 = set
            .lights
            .iter()
            .zip(directions)
            .map(|(l, d)| mediancut_core::color::luminance_f64(l.irradiance) * n.dot(*d).max(0.0))
            .sum();
        err += (approx - e).abs();
    }
    err / normals.len() as f64 / scale
}

/// Our centroid placement against the plain reference: the same directions
/// (so no worse), and the error falls as lights are added.
fn check_against_reference(map: &EnvMap) -> Vec<(usize, f64, f64)> {
    let mut rng = Pcg::new(11);
    let normals: Vec<DVec3> = (0..200).map(|_| rng.unit_vector()).collect();
    let exact = exact_irradiance(map, &normals);
    let mut rows = Vec::new();
    for n in [16, 64, 256] {
        let set = cut(map, n, Placement::Centroid);
        let regions: Vec<Region> = set.lights.iter().map(|l| l.region).collect();
        let reference = reference_directions(map, &regions);
        for (l, d) in set.lights.iter().zip(&reference) {
            if *d != DVec3::ZERO {
                let ours = DVec3::from(l.direction);
                assert!(
                    ours.dot(*d) > 1.0 - 1e-9,
                    "{}: n={n}: {ours} vs {d}",
                    map.name
                );
            }
        }
        let ours: Vec<DVec3> = set
            .lights
            .iter()
            .map(|l| DVec3::from(l.direction))
            .collect();
        let (e_ours, e_ref) = (
            irradiance_error_with(&set, &ours, &normals, &exact),
            irradiance_error_with(&set, &reference, &normals, &exact),
        );
        assert!(
            e_ours <= e_ref * (1.0 + 1e-6) + 1e-12,
            "{}: n={n}: ours {e_ours} vs reference {e_ref}",
            map.name
        );
        rows.push((n, e_ours, e_ref));
    }
    for pair in rows.windows(2) {
        assert!(
            pair[1].1 < pair[0].1,
            "{}: error does not fall: {rows:?}",
            map.name
        );
    }
    rows
}

#[test]
fn centroid_matches_a_plain_reference_on_synthetic_maps() {
    check_against_reference(&gradient_map(256, 128));
    check_against_reference(&mediancut_core::sky::default_sky(512));
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn centroid_matches_a_plain_reference_on_real_maps() {
    for path in asset_maps() {
        let map = load_asset_map(&path);
        for (n, ours, reference) in check_against_reference(&map) {
            println!(
                "{}: {n} lights: irradiance error {ours:.5} (plain reference {reference:.5})",
                path.display()
            );
        }
    }
}
