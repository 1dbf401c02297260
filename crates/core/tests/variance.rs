//! Variance minimization: energy, partitions (every method's), and where
//! it beats (or not) median cut.

use crate::common;

use common::{Pcg, asset_maps, gradient_map, load_asset_map};
use glam::DVec3;
use mediancut_core::EnvMap;
use mediancut_core::envmap::{EnvTransform, uv_to_direction_f64};
use mediancut_core::lights::{CutOptions, Placement, cut_lights};
use mediancut_core::partition::{Method, MomentTables, partition};

fn cut(map: &EnvMap, method: Method, n: usize) -> mediancut_core::LightSet {
    cut_lights(
        map,
        &EnvTransform::default(),
        &CutOptions {
            lights: n,
            placement: Placement::Centroid,
            method,
        },
    )
    .unwrap()
}

#[test]
fn energy_is_conserved_and_partitions_are_exact() {
    for map in [
        gradient_map(128, 64),
        mediancut_core::sky::default_sky(256),
        EnvMap::uniform(32, 16, [1.0; 3]),
    ] {
        for (method, n) in Method::ALL
            .into_iter()
            .flat_map(|m| [1usize, 2, 5, 16, 64, 200].map(|n| (m, n)))
        {
            let set = cut(&map, method, n);
            assert_eq!(set.lights.len(), n);
            assert_eq!(set.method, method);
            let (sum, exact) = (set.total_irradiance(), map.integral());
            for c in 0..3 {
                assert!(
                    (sum[c] - exact[c]).abs() <= 1e-9 * exact[c],
                    "{} {method} n={n}",
                    map.name
                );
            }
            let mut owner = vec![0u8; (map.width() * map.height()) as usize];
            for l in &set.lights {
                let r = l.region;
                assert!(r.x0 < r.x1 && r.y0 < r.y1);
                // The energy centroid of a thin region wide in longitude
                // lies poleward of it, off the map's rectangle (median cut
                // cuts such slivers on the built-in sky, and the strata
                // may leave a dark band whole); variance minimization's
                // compact regions keep it inside.
                if method == Method::Variance {
                    assert!(
                        r.contains_uv(l.uv[0], l.uv[1], map.width(), map.height()),
                        "{} n={n}: {r:?} {:?}",
                        map.name,
                        l.uv
                    );
                }
                for y in r.y0..r.y1 {
                    for x in r.x0..r.x1 {
                        owner[(y * map.width() + x) as usize] += 1;
                    }
                }
            }
            assert!(owner.iter().all(|&o| o == 1));
        }
    }
    let tables = MomentTables::new(&gradient_map(4, 2));
    assert_eq!(partition(&tables, 8).unwrap().len(), 8);
    assert!(partition(&tables, 9).is_err());
}

/// A dim sky with a bright disc a few texels wide.
fn disc_map() -> (EnvMap, Vec<(u32, u32)>) {
    let (w, h) = (256u32, 128u32);
    let mut map = EnvMap::uniform(w, h, [0.05; 3]);
    let mut disc = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = (x as f32 - 101.3, y as f32 - 40.6);
            if dx * dx + dy * dy <= 9.0 {
                *map.texel_mut(x, y) = [2000.0; 3];
                disc.push((x, y));
            }
        }
    }
    (map, disc)
}

#[test]
fn a_small_bright_source_stays_in_one_region_where_median_cut_cuts_it() {
    let (map, disc) = disc_map();
    // At 8 lights median cut has cut the disc into all 8 regions; variance
    // minimization keeps it whole (at 16 and more it also splits it, once
    // the disc alone dominates its region's variance).
    let regions_holding_disc = |method| {
        let set = cut(&map, method, 8);
        set.lights
            .iter()
            .filter(|l| {
                disc.iter().any(|&(x, y)| {
                    x >= l.region.x0 && x < l.region.x1 && y >= l.region.y0 && y < l.region.y1
                })
            })
            .count()
    };
    assert_eq!(
        regions_holding_disc(Method::Variance),
        1,
        "variance minimization split the disc"
    );
    assert!(
        regions_holding_disc(Method::MedianCut) > 1,
        "median cut kept the disc whole: the test shows nothing"
    );
}

/// Mean relative error of diffuse irradiance over random normals against a
/// fine quadrature of the map.
fn irradiance_error(set: &mediancut_core::LightSet, normals: &[DVec3], exact: &[f64]) -> f64 {
    let scale = exact.iter().sum::<f64>() / exact.len() as f64;
    normals
        .iter()
        .zip(exact)
        .map(|(n, e)| (mediancut_core::color::luminance_f64(set.irradiance_at(*n)) - e).abs())
        .sum::<f64>()
        / normals.len() as f64
        / scale
}

fn exact_irradiance(map: &EnvMap, normals: &[DVec3]) -> Vec<f64> {
    let (w, h) = (map.width(), map.height());
    let mut out = vec![0.0; normals.len()];
    for y in 0..h {
        let omega = map.row_solid_angle(y);
        for x in 0..w {
            let lum = mediancut_core::color::luminance(map.texel(x, y)) as f64;
            if lum == 0.0 {
                continue;
            }
            let d = DVec3::from(uv_to_direction_f64(
                (x as f64 + 0.5) / w as f64,
                (y as f64 + 0.5) / h as f64,
            ));
            for (e, n) in out.iter_mut().zip(normals) {
                *e += lum * omega * n.dot(d).max(0.0);
            }
        }
    }
    out
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn diffuse_irradiance_error_against_median_cut_on_real_maps() {
    let mut rng = Pcg::new(17);
    let normals: Vec<DVec3> = (0..200).map(|_| rng.unit_vector()).collect();
    for path in asset_maps() {
        let map = load_asset_map(&path);
        let exact = exact_irradiance(&map, &normals);
        for n in [16usize, 64, 256] {
            let mc = irradiance_error(&cut(&map, Method::MedianCut, n), &normals, &exact);
            let var = irradiance_error(&cut(&map, Method::Variance, n), &normals, &exact);
            println!(
                "{}: {n} lights: median cut {mc:.5}, variance {var:.5}",
                path.file_name().unwrap().to_string_lossy()
            );
            // Both converge; which is better is measured, not assumed.
            assert!(mc.is_finite() && var.is_finite() && var < 0.5 && mc < 0.5);
        }
    }
}
