//! The stratified estimator's regions (`Method::Strata`, `Method::Visibility`): where they go on
//! a map with a sun, and the estimator's variance they give against median
//! cut's regions, computed exactly from the map.

use crate::common;

use common::{Pcg, asset_maps, gradient_map, load_asset_map};
use glam::DVec3;
use mediancut_core::EnvMap;
use mediancut_core::color::luminance;
use mediancut_core::envmap::uv_to_direction_f64;
use mediancut_core::partition::{Method, Region, partition_map};

/// A dim sky over a dark ground, with a sun: a disc a few texels wide that
/// holds most of the map's energy.
fn sunny_map() -> (EnvMap, Vec<(u32, u32)>) {
    let (w, h) = (256u32, 128u32);
    let mut map = EnvMap::uniform(w, h, [0.3, 0.4, 0.6]);
    let mut sun = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = (x as f32 - 101.3, y as f32 - 40.6);
            if y >= h / 2 {
                *map.texel_mut(x, y) = [0.05; 3];
            } else if dx * dx + dy * dy <= 25.0 {
                *map.texel_mut(x, y) = [500.0; 3];
                sun.push((x, y));
            }
        }
    }
    (map, sun)
}

/// The variance of one stratified sample of each region of the diffuse
/// irradiance at normal `n` (no shadows), summed over the regions: each
/// region draws its texels by luminance x solid angle, as the renderer
/// does, so its term is `E^2 Var(max(0, n . w))` under those odds. (The
/// renderer also draws a bright region several times; this is the
/// partition's own measure, one draw a region.)
fn stratified_variance(map: &EnvMap, regions: &[Region], normals: &[DVec3]) -> f64 {
    let mut total = 0.0;
    for r in regions {
        let texels = texels_of(map, r);
        for n in normals {
            let (mut e, mut g, mut g2) = (0.0, 0.0, 0.0);
            for &(et, d) in &texels {
                let c = n.dot(d).max(0.0);
                e += et;
                g += et * c;
                g2 += et * c * c;
            }
            if e > 0.0 {
                // E^2 (E[g^2] - E[g]^2) with E[.] over the odds et / E.
                total += e * g2 - g * g;
            }
        }
    }
    total / normals.len() as f64
}

/// Each texel of `r`: its energy (luminance x solid angle, the odds the
/// renderer draws it with) and the direction of its centre.
fn texels_of(map: &EnvMap, r: &Region) -> Vec<(f64, DVec3)> {
    let (w, h) = (map.width(), map.height());
    let mut texels = Vec::new();
    for y in r.y0..r.y1 {
        let omega = map.row_solid_angle(y);
        for x in r.x0..r.x1 {
            let d = uv_to_direction_f64((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
            texels.push((luminance(map.texel(x, y)) as f64 * omega, DVec3::from(d)));
        }
    }
    texels
}

fn normals(count: usize) -> Vec<DVec3> {
    let mut rng = Pcg::new(5);
    (0..count).map(|_| rng.unit_vector()).collect()
}

/// Whether `regions` tile a `w` x `h` map: every pixel in exactly one.
fn tiles(regions: &[Region], w: u32, h: u32) -> bool {
    let mut owner = vec![0u8; (w * h) as usize];
    for r in regions {
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                owner[(y * w + x) as usize] += 1;
            }
        }
    }
    owner.iter().all(|&o| o == 1)
}

#[test]
fn every_method_cuts_a_black_map_and_a_map_of_eight_pixels_exactly() {
    for method in Method::ALL {
        // No energy anywhere: every priority is 0, the regions still tile.
        let black = EnvMap::uniform(32, 16, [0.0; 3]);
        for n in [1usize, 5, 64] {
            let regions = partition_map(&black, method, n).unwrap();
            assert_eq!(regions.len(), n, "{method}");
            assert!(tiles(&regions, 32, 16), "{method} n={n}");
        }
        // As many regions as pixels: each a pixel; one more is an error.
        let tiny = gradient_map(4, 2);
        let regions = partition_map(&tiny, method, 8).unwrap();
        assert!(regions.iter().all(|r| r.pixels() == 1), "{method}");
        assert!(tiles(&regions, 4, 2), "{method}");
        assert!(partition_map(&tiny, method, 9).is_err(), "{method}");
    }
}

#[test]
fn a_sun_gets_fewer_regions_and_the_sky_more() {
    let (map, sun) = sunny_map();
    let holding_sun = |method| {
        partition_map(&map, method, 64)
            .unwrap()
            .iter()
            .filter(|r| {
                sun.iter()
                    .any(|&(x, y)| x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1)
            })
            .count()
    };
    let strata = holding_sun(Method::Strata);
    let median_cut = holding_sun(Method::MedianCut);
    println!("regions holding the sun: strata {strata}, median cut {median_cut}");
    assert!(
        median_cut >= 32,
        "median cut gave the sun only {median_cut} of 64 regions: the test shows nothing"
    );
    assert!(
        strata <= median_cut / 2,
        "the strata cut the sun into {strata} regions"
    );
}

#[test]
fn the_strata_lower_the_stratified_variance_under_a_sun() {
    let (map, _) = sunny_map();
    let normals = normals(24);
    for n in [16usize, 64, 100] {
        let variance =
            |method| stratified_variance(&map, &partition_map(&map, method, n).unwrap(), &normals);
        let (strata, median_cut) = (variance(Method::Strata), variance(Method::MedianCut));
        println!(
            "{n} regions: strata {:.3} of median cut's variance",
            strata / median_cut
        );
        assert!(
            strata < 0.7 * median_cut,
            "{n} regions: strata {strata:.4e}, median cut {median_cut:.4e}"
        );
    }
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn the_strata_against_median_cut_on_real_maps() {
    let normals = normals(12);
    for path in asset_maps() {
        let map = load_asset_map(&path);
        for n in [64usize, 256] {
            let variance = |method| {
                stratified_variance(&map, &partition_map(&map, method, n).unwrap(), &normals)
            };
            let (strata, median_cut) = (variance(Method::Strata), variance(Method::MedianCut));
            println!(
                "{}: {n} regions: stratified variance with strata {strata:.4e}, median cut {median_cut:.4e} ({:.2}x)",
                path.file_name().unwrap().to_string_lossy(),
                strata / median_cut
            );
            // The bound the strata minimise is not the variance itself,
            // but they should win clearly on every map.
            assert!(strata < 0.8 * median_cut);
        }
    }
}

/// The variance of one stratified sample of each region of the visible
/// energy `integral of L V`, with `V` the side of a random edge (a cap of
/// the sphere seen or not, `m . w > c`), averaged over `edges` of them:
/// each region's term is `E^2 q (1 - q)`, `q` its share of energy on the
/// visible side under the renderer's odds. What the control variate
/// leaves of stratified mode's noise (`Method::Visibility`'s model).
fn edge_variance(map: &EnvMap, regions: &[Region], edges: &[(DVec3, f64)]) -> f64 {
    let mut total = 0.0;
    for r in regions {
        let texels = texels_of(map, r);
        for &(m, c) in edges {
            let (mut e, mut seen) = (0.0, 0.0);
            for &(et, d) in &texels {
                e += et;
                if m.dot(d) > c {
                    seen += et;
                }
            }
            if e > 0.0 {
                let q = seen / e;
                total += e * e * q * (1.0 - q);
            }
        }
    }
    total / edges.len() as f64
}

#[test]
fn visibility_strata_lower_the_variance_of_shadow_edges() {
    let (map, sun) = sunny_map();
    let mut rng = Pcg::new(11);
    let edges: Vec<(DVec3, f64)> = (0..48)
        .map(|_| (rng.unit_vector(), rng.next_f64() - 0.5))
        .collect();
    // (At 256 regions every partition cuts this sun of 80 texels into
    // single texels, and the three are close.)
    for n in [16usize, 32, 64, 128] {
        let regions = |method| partition_map(&map, method, n).unwrap();
        let variance = |method| edge_variance(&map, &regions(method), &edges);
        let (visibility, median_cut, strata) = (
            variance(Method::Visibility),
            variance(Method::MedianCut),
            variance(Method::Strata),
        );
        let on_sun = |method| {
            regions(method)
                .iter()
                .filter(|r| {
                    sun.iter()
                        .any(|&(x, y)| x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1)
                })
                .count()
        };
        println!(
            "{n} regions: edge variance of visibility {:.3} of median cut's, strata {:.3}; \
             regions on the sun: visibility {}, median cut {}, strata {}",
            visibility / median_cut,
            strata / median_cut,
            on_sun(Method::Visibility),
            on_sun(Method::MedianCut),
            on_sun(Method::Strata)
        );
        assert!(
            visibility < 0.8 * median_cut && visibility < strata,
            "{n} regions: visibility {visibility:.4e}, median cut {median_cut:.4e}, strata {strata:.4e}"
        );
        // Fewer regions on the sun than median cut gives it, more than
        // the smooth bound does.
        if n <= 64 {
            let sun = on_sun(Method::Visibility);
            assert!(on_sun(Method::Strata) < sun && sun < on_sun(Method::MedianCut));
        }
    }
}
