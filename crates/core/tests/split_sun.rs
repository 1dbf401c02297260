//! The sun split from its map: the residual map plus the lights integrate
//! to the original map, and the residual has no sun left.

use crate::common;

use common::{asset_maps, load_asset_map};
use mediancut_core::EnvMap;
use mediancut_core::color::luminance;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::lights::{CutOptions, split_sun};
use mediancut_core::sky::default_sky;

fn peak(map: &EnvMap) -> f32 {
    map.texels()
        .iter()
        .map(|t| luminance(*t))
        .fold(0.0, f32::max)
}

/// Energy conserved per channel; returns the residual's peak over the original's.
fn check(map: &EnvMap, lights: usize, k: Option<usize>) -> f32 {
    let split = split_sun(
        map,
        &EnvTransform::default(),
        &CutOptions {
            lights,
            ..Default::default()
        },
        k,
    )
    .unwrap();
    if let Some(k) = k {
        assert_eq!(split.lights.lights.len(), k.min(lights));
    }
    let (original, residual) = (map.integral(), split.residual.integral());
    let taken = split.lights.total_irradiance();
    for c in 0..3 {
        let sum = residual[c] + taken[c];
        assert!(
            (sum - original[c]).abs() <= 1e-6 * original[c].abs(),
            "{}: channel {c}: residual {} + lights {} != map {}",
            map.name,
            residual[c],
            taken[c],
            original[c]
        );
        assert!(taken[c] >= 0.0);
    }
    assert!(split.lights.lights.iter().all(|l| l.angle_deg > 0.0));
    peak(&split.residual) / peak(map)
}

#[test]
fn the_built_in_sun_leaves_its_sky() {
    let sky = default_sky(512);
    // Eight of 64 regions make the built-in sun; the automatic count finds them.
    for k in [Some(8), None] {
        let ratio = check(&sky, 64, k);
        assert!(
            ratio < 0.01,
            "{k:?}: the residual keeps {ratio} of the sun's peak"
        );
    }
    // Fewer regions taken leave some of the sun, energy still conserved.
    assert!(check(&sky, 64, Some(2)) > 0.1);
    check(&sky, 16, Some(3));
    // Nothing to take from a uniform map: the lights carry nothing.
    let uniform = EnvMap::uniform(64, 32, [2.0; 3]);
    check(&uniform, 8, Some(2));
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn real_maps_conserve_energy_when_split() {
    for path in asset_maps() {
        let map = load_asset_map(&path);
        let ratio = check(&map, 256, None);
        println!(
            "{}: residual peak {ratio:.4} of the original's",
            path.display()
        );
    }
}
