//! The environment importance-sampling table: normalisation, an unbiased
//! Monte Carlo estimate of the map integral, and a chi-square test.

use crate::common;

use common::{Pcg, gradient_map};
use glam::Vec2;
use mediancut_core::EnvMap;
use mediancut_core::color::luminance;
use mediancut_core::envmap::EnvSampler;

fn spiky_map() -> EnvMap {
    let mut map = gradient_map(64, 32);
    *map.texel_mut(40, 9) = [500.0, 400.0, 300.0];
    *map.texel_mut(3, 30) = [50.0, 50.0, 50.0];
    map
}

/// The sampler's solid-angle pdf integrated over the map, texel by texel.
fn pdf_integral(map: &EnvMap, sampler: &EnvSampler) -> f64 {
    let (w, h) = (map.width(), map.height());
    let mut total = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            total += sampler.pdf(uv) as f64 * map.row_solid_angle(y);
        }
    }
    total
}

#[test]
fn solid_angle_pdf_integrates_to_one() {
    for map in [
        spiky_map(),
        EnvMap::uniform(64, 32, [0.0; 3]),
        EnvMap::uniform(32, 16, [1.0; 3]),
    ] {
        let total = pdf_integral(&map, &EnvSampler::new(&map));
        assert!((total - 1.0).abs() < 2e-3, "{}: {total}", map.name);
    }
}

/// Estimate `integral of Y(L) dw` with `n` importance samples.
fn estimate(map: &EnvMap, sampler: &EnvSampler, n: usize, rng: &mut Pcg) -> f64 {
    let mut sum = 0.0f64;
    for _ in 0..n {
        let (uv, pdf) = sampler.sample(Vec2::new(rng.next_f32(), rng.next_f32()));
        if pdf > 0.0 {
            let (x, y) = map.texel_of(uv);
            sum += luminance(map.texel(x, y)) as f64 / pdf as f64;
        }
    }
    sum / n as f64
}

#[test]
fn monte_carlo_estimate_converges_to_the_map_integral() {
    let map = spiky_map();
    let exact = mediancut_core::color::luminance_f64(map.integral());
    let sampler = EnvSampler::new(&map);
    let mut rng = Pcg::new(3);
    let mut errors = Vec::new();
    for n in [100usize, 10_000, 1_000_000] {
        let est = estimate(&map, &sampler, n, &mut rng);
        errors.push((est / exact - 1.0).abs());
    }
    assert!(errors[2] < 2e-3, "1M samples: relative error {}", errors[2]);
    assert!(errors[2] < errors[0], "{errors:?}");
}

#[test]
fn samples_follow_the_pdf_chi_square() {
    let map = spiky_map();
    let sampler = EnvSampler::new(&map);
    let (w, h) = (map.width(), map.height());
    let n = 400_000usize;
    let mut counts = vec![0u64; (w * h) as usize];
    let mut rng = Pcg::new(11);
    for _ in 0..n {
        let (uv, _) = sampler.sample(Vec2::new(rng.next_f32(), rng.next_f32()));
        let (x, y) = map.texel_of(uv);
        counts[(y * w + x) as usize] += 1;
    }
    // Expected counts from the pdf: constant over each pixel in (u, v).
    let dist = sampler.distribution();
    let mut expected = Vec::with_capacity(counts.len());
    for y in 0..h {
        for x in 0..w {
            let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            expected.push(dist.pdf(uv) as f64 / (w * h) as f64 * n as f64);
        }
    }
    let total_expected: f64 = expected.iter().sum();
    assert!((total_expected / n as f64 - 1.0).abs() < 1e-4);
    // Pool cells expected to receive fewer than 5 samples.
    let (mut chi2, mut dof, mut pooled_obs, mut pooled_exp) = (0.0f64, 0i64, 0.0f64, 0.0f64);
    for (&o, &e) in counts.iter().zip(&expected) {
        if e < 5.0 {
            pooled_obs += o as f64;
            pooled_exp += e;
        } else {
            chi2 += (o as f64 - e).powi(2) / e;
            dof += 1;
        }
    }
    if pooled_exp > 0.0 {
        chi2 += (pooled_obs - pooled_exp).powi(2) / pooled_exp.max(1e-12);
        dof += 1;
    }
    dof -= 1;
    // Wilson-Hilferty: the chi-square quantile at p = 1e-4.
    let k = dof as f64;
    let z = 3.719;
    let critical = k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
    assert!(
        chi2 < critical,
        "chi2 {chi2} with {dof} dof exceeds {critical}"
    );
    // And the test has power: a wrong pdf (uniform) is rejected.
    let uniform_chi2: f64 = counts
        .iter()
        .map(|&o| {
            let e = n as f64 / (w * h) as f64;
            (o as f64 - e).powi(2) / e
        })
        .sum();
    assert!(uniform_chi2 > 10.0 * critical);
}

#[test]
fn a_black_map_samples_without_dividing_by_zero() {
    let map = EnvMap::uniform(16, 8, [0.0; 3]);
    let sampler = EnvSampler::new(&map);
    let mut rng = Pcg::new(5);
    for _ in 0..1000 {
        let (uv, pdf) = sampler.sample(Vec2::new(rng.next_f32(), rng.next_f32()));
        assert!(uv.is_finite() && pdf.is_finite() && pdf >= 0.0);
    }
}

#[test]
fn large_maps_are_sampled_on_cells_that_fit() {
    use mediancut_core::envmap::sampler::sampling_cell;
    assert_eq!(sampling_cell(1024, 512), 1);
    assert_eq!(sampling_cell(4096, 2048), 1);
    assert_eq!(sampling_cell(8192, 4096), 2);
    assert_eq!(sampling_cell(16384, 8192), 4);
    // Sides that do not divide keep the finest cells they allow.
    assert_eq!(sampling_cell(8191, 4096), 1);
    assert_eq!(sampling_cell(8200, 4100), 4);
    assert_eq!(sampling_cell(8196, 4098), 2);
}

#[test]
fn sampling_on_coarse_cells_stays_unbiased() {
    // The spiky map on 4x4-texel cells: the density is constant within a
    // cell while the radiance is not, and the estimate still converges to
    // the map's integral; the density still integrates to one.
    let map = spiky_map();
    let sampler = EnvSampler::with_cell(&map, 4);
    assert_eq!(sampler.cell(), 4);
    assert_eq!(sampler.distribution().marginal().len(), 8);
    let total = pdf_integral(&map, &sampler);
    assert!((total - 1.0).abs() < 5e-3, "{total}");
    let exact = mediancut_core::color::luminance_f64(map.integral());
    let mut rng = Pcg::new(11);
    let est = estimate(&map, &sampler, 2_000_000, &mut rng);
    assert!(
        (est / exact - 1.0).abs() < 0.01,
        "estimate {est} against {exact}"
    );
}

#[test]
fn the_compensated_distribution_keeps_to_what_stands_above_the_mean() {
    // The spiky map: the compensated density is zero on texels at or below
    // the luminance's mean over the sphere, proportional to the excess
    // (times sin theta) elsewhere, and integrates to one.
    let map = spiky_map();
    let sampler = EnvSampler::new(&map);
    let compensated = sampler.compensated().expect("a spiky map has a peak");
    let (w, h) = (map.width(), map.height());
    let mean = luminance_f64_mean(&map);
    let mut total = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let pdf_uv = compensated.pdf(uv) as f64;
            let excess = luminance(map.texel(x, y)) as f64 - mean;
            if excess <= 0.0 {
                assert_eq!(pdf_uv, 0.0, "texel ({x}, {y}) is below the mean");
            } else {
                let sin_theta = (std::f64::consts::PI * (y as f64 + 0.5) / h as f64).sin();
                let expected = excess * sin_theta / compensated.integral() as f64;
                assert!(
                    (pdf_uv / expected - 1.0).abs() < 1e-3,
                    "({x}, {y}): {pdf_uv} against {expected}"
                );
            }
            total += pdf_uv / (w * h) as f64;
        }
    }
    assert!((total - 1.0).abs() < 1e-4, "{total}");
    // The peak gets most of the samples: more than its share under the
    // plain distribution.
    let peak = Vec2::new(40.5 / w as f32, 9.5 / h as f32);
    assert!(compensated.pdf(peak) > sampler.distribution().pdf(peak));
    // A constant map has nothing above its mean, so no compensated
    // distribution: the plain one serves.
    assert!(
        EnvSampler::new(&EnvMap::uniform(32, 16, [2.0; 3]))
            .compensated()
            .is_none()
    );
}

/// The luminance's mean over the sphere by the midpoint rule in theta, as
/// the sampler takes it.
fn luminance_f64_mean(map: &EnvMap) -> f64 {
    let (w, h) = (map.width(), map.height());
    let (mut sum, mut weight) = (0.0f64, 0.0f64);
    for y in 0..h {
        let s = (std::f32::consts::PI * (y as f32 + 0.5) / h as f32).sin() as f64;
        for x in 0..w {
            sum += luminance(map.texel(x, y)) as f64 * s;
            weight += s;
        }
    }
    sum / weight
}
