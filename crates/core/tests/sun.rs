//! The engine rig's sun (`lights::sun`): found on generated maps with a
//! disk sun of known size, colour and place (across the seam, near and
//! over a pole, 1K and 4K wide), and not found where there is none; and
//! its refusals.

use std::f64::consts::PI;

use glam::DVec3;
use mediancut_core::EnvMap;
use mediancut_core::envmap::{
    EnvTransform, direction_to_uv_f64, row_solid_angle, uv_to_direction_f64,
};
use mediancut_core::lights::{SunError, SunOptions, find_sun};

const SKY: [f32; 3] = [0.5, 0.6, 0.8];
const SUN_COLOUR: [f64; 3] = [1.0, 0.9, 0.7];

/// A map of constant sky with a uniform disk sun of angular `diameter_deg`
/// centred on `centre`, whose irradiance is about 10 (luminance). Texels
/// the disk's edge crosses hold the sky and the sun in proportion to the
/// solid angle each covers (32 x 32 samples, equal in solid angle).
/// Returns the map and the sun's energy as generated: `sum (L - sky) dOmega`.
fn disk_sun_map(width: u32, centre: DVec3, diameter_deg: f64) -> (EnvMap, [f64; 3]) {
    let height = width / 2;
    let r = (0.5 * diameter_deg).to_radians();
    let disk_omega = 2.0 * PI * (1.0 - r.cos());
    let radiance = SUN_COLOUR.map(|c| c * 10.0 / disk_omega);
    let cos_r = r.cos();
    // Texels whose centre is farther than this are wholly outside.
    let margin = r + 2.0 * PI / height as f64;
    let mut texels = vec![SKY; (width * height) as usize];
    let mut energy = [0.0f64; 3];
    const N: usize = 32;
    for y in 0..height {
        let (z0, z1) = (
            (PI * y as f64 / height as f64).cos(),
            (PI * (y + 1) as f64 / height as f64).cos(),
        );
        for x in 0..width {
            let d = DVec3::from(uv_to_direction_f64(
                (x as f64 + 0.5) / width as f64,
                (y as f64 + 0.5) / height as f64,
            ));
            if d.dot(centre) < margin.cos() {
                continue;
            }
            let mut inside = 0usize;
            for i in 0..N {
                for j in 0..N {
                    // Uniform in longitude and in cos(theta): equal solid angle.
                    let u = (x as f64 + (i as f64 + 0.5) / N as f64) / width as f64;
                    let cos_theta = z0 + (z1 - z0) * (j as f64 + 0.5) / N as f64;
                    let v = cos_theta.clamp(-1.0, 1.0).acos() / PI;
                    if DVec3::from(uv_to_direction_f64(u, v)).dot(centre) >= cos_r {
                        inside += 1;
                    }
                }
            }
            if inside == 0 {
                continue;
            }
            let coverage = inside as f64 / (N * N) as f64;
            let t = &mut texels[(y * width + x) as usize];
            let omega = row_solid_angle(width, height, y);
            for c in 0..3 {
                let value = SKY[c] as f64 + coverage * (radiance[c] - SKY[c] as f64);
                t[c] = value as f32;
                energy[c] += (t[c] as f64 - SKY[c] as f64) * omega;
            }
        }
    }
    (
        EnvMap::from_texels("disk sun", width, height, texels),
        energy,
    )
}

fn direction(elevation_deg: f64, azimuth_deg: f64) -> DVec3 {
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    DVec3::new(e.cos() * a.sin(), e.sin(), -e.cos() * a.cos())
}

/// Find the sun of a generated map and check it against what was drawn.
fn check(width: u32, elevation_deg: f64, azimuth_deg: f64, diameter_deg: f64) {
    let centre = direction(elevation_deg, azimuth_deg);
    let (map, drawn) = disk_sun_map(width, centre, diameter_deg);
    let found = find_sun(&map, &EnvTransform::default(), &SunOptions::default()).unwrap();
    let what =
        format!("{diameter_deg} degree sun at {elevation_deg}, {azimuth_deg} on a {width} map");
    let sun = found
        .sun
        .unwrap_or_else(|| panic!("{what}: no sun found ({:?})", found.no_sun));
    // Direction within a tenth of a texel.
    let texel = PI / map.height() as f64;
    let off = DVec3::from(sun.direction).angle_between(centre);
    // Energy: residual plus sun is the map, and the sun's is what was
    // drawn, both to rounding.
    let (map_total, residual_total) = (map.integral(), found.residual.integral());
    for c in 0..3 {
        let sum = residual_total[c] + sun.irradiance[c];
        assert!(
            (sum / map_total[c] - 1.0).abs() < 1e-9,
            "{what}: residual {} + sun {} against the map's {}",
            residual_total[c],
            sun.irradiance[c],
            map_total[c]
        );
        assert!(
            (sun.irradiance[c] / drawn[c] - 1.0).abs() < 1e-6,
            "{what}: channel {c}: {} taken, {} drawn",
            sun.irradiance[c],
            drawn[c]
        );
    }
    println!(
        "{what}: off by {:.3} texels, angle {:.3} ({:+.1} %), {} texels, energy {:+.2e}",
        off / texel,
        sun.angle_deg,
        100.0 * (sun.angle_deg / diameter_deg - 1.0),
        sun.texels,
        sun.irradiance[1] / drawn[1] - 1.0
    );
    assert!(off < 0.1 * texel, "{what}: off by {} texels", off / texel);
    assert!(
        (sun.angle_deg / diameter_deg - 1.0).abs() < 0.1,
        "{what}: angle {} degrees",
        sun.angle_deg
    );
    assert!(sun.resolved, "{what}: not resolved");
}

#[test]
fn disk_suns_of_every_size_on_a_1k_map() {
    for (diameter, elevation, azimuth) in
        [(0.53, 31.0, 47.3), (2.0, 12.5, -120.0), (5.0, 55.0, 170.0)]
    {
        check(1024, elevation, azimuth, diameter);
    }
    // A sun on a texel's corner and one on its centre, the two extremes of
    // how a disk little wider than a texel falls on the grid.
    let texel = 180.0 / 512.0;
    check(1024, 90.0 - 200.0 * texel, 10.0 * 2.0 * texel, 0.53);
    check(1024, 90.0 - 200.5 * texel, 10.5 * 2.0 * texel, 0.53);
}

#[test]
fn disk_suns_of_every_size_on_a_4k_map() {
    for (diameter, elevation, azimuth) in
        [(0.53, 40.0, 100.0), (2.0, 8.0, -30.0), (5.0, 63.0, 75.0)]
    {
        check(4096, elevation, azimuth, diameter);
    }
}

#[test]
fn a_sun_across_the_seam() {
    // Azimuth 180 is -Z, the seam (u = 0): half the disk at each edge.
    check(1024, 20.0, 180.0, 2.0);
    check(1024, 35.0, 180.2, 5.0);
}

#[test]
fn a_sun_near_the_pole_and_one_over_it() {
    check(1024, 86.0, 30.0, 2.0);
    // Its disk covers the zenith: the patch continues across the top row.
    check(1024, 89.0, -60.0, 5.0);
}

#[test]
fn a_rotated_map_turns_the_sun_with_it() {
    let centre = direction(30.0, 40.0);
    let (map, _) = disk_sun_map(1024, centre, 2.0);
    let transform = EnvTransform {
        rotate_deg: 90.0,
        scale: 2.0,
    };
    let plain = find_sun(&map, &EnvTransform::default(), &SunOptions::default())
        .unwrap()
        .sun
        .unwrap();
    let turned = find_sun(&map, &transform, &SunOptions::default())
        .unwrap()
        .sun
        .unwrap();
    let expected = transform.world_from_map().as_dmat3() * DVec3::from(plain.direction);
    assert!(DVec3::from(turned.direction).angle_between(expected) < 1e-9);
    assert_eq!(turned.uv, plain.uv);
    for c in 0..3 {
        assert!((turned.irradiance[c] / plain.irradiance[c] - 2.0).abs() < 1e-12);
    }
    // Without a rotation, uv is the world direction's.
    let uv = direction_to_uv_f64(plain.direction);
    assert!((uv[0] - plain.uv[0]).abs() < 1e-12 && (uv[1] - plain.uv[1]).abs() < 1e-12);
}

#[test]
fn maps_without_a_sun_say_so() {
    let options = SunOptions::default();
    // An even sky.
    let found = find_sun(
        &EnvMap::uniform(256, 128, SKY),
        &Default::default(),
        &options,
    )
    .unwrap();
    assert!(found.sun.is_none());
    assert!(found.no_sun.unwrap().contains("no texel"), "even sky");
    // A bright patch too wide for a sun (a 20 degree softbox).
    let (map, _) = disk_sun_map(512, direction(30.0, 0.0), 20.0);
    let found = find_sun(&map, &Default::default(), &options).unwrap();
    let why = found.no_sun.expect("a 20 degree patch is no sun");
    assert!(
        found.sun.is_none() && why.contains("wider than a sun"),
        "{why}"
    );
    // A small sun too dim to matter: under a tenth of the light.
    let (mut map, _) = disk_sun_map(512, direction(30.0, 0.0), 0.53);
    for y in 0..256 {
        for x in 0..512 {
            let v = map.texel(x, y);
            *map.texel_mut(x, y) = [0, 1, 2].map(|c| SKY[c] + (v[c] - SKY[c]) * 0.05);
        }
    }
    let found = find_sun(&map, &Default::default(), &options).unwrap();
    let why = found.no_sun.expect("a faint sun is no sun");
    assert!(why.contains("less than a sun's"), "{why}");
    // The residual of a map without a sun is the map.
    assert_eq!(found.residual.texels(), map.texels());
}

#[test]
fn maps_a_sun_cannot_be_measured_in_are_refused() {
    let options = SunOptions::default();
    // Too small.
    let error = find_sun(&EnvMap::uniform(32, 16, SKY), &Default::default(), &options)
        .err()
        .unwrap();
    assert!(
        matches!(error, SunError::TooSmall { width: 32, .. }),
        "{error}"
    );
    assert!(error.to_string().contains("too small"));
    // Clipped: the sun's top flat and grey at the map's largest value.
    let (map, _) = disk_sun_map(512, direction(30.0, 0.0), 3.0);
    let texels = map
        .texels()
        .iter()
        .map(|t| t.map(|c| c.min(500.0)))
        .map(|t| if t[0] >= 500.0 { [500.0; 3] } else { t })
        .collect();
    let clipped = EnvMap::from_texels("clipped", 512, 256, texels);
    let error = find_sun(&clipped, &Default::default(), &options)
        .err()
        .unwrap();
    assert!(
        matches!(error, SunError::Clipped { value: 500.0, .. }),
        "{error}"
    );
    // Non-finite texels.
    let mut texels = map.texels().to_vec();
    texels[1000] = [f32::NAN, 1.0, 1.0];
    let damaged = EnvMap::from_texels("damaged", 512, 256, texels);
    let error = find_sun(&damaged, &Default::default(), &options)
        .err()
        .unwrap();
    assert!(
        matches!(error, SunError::DamagedTexels { count: 1 }),
        "{error}"
    );
}

#[test]
fn a_sky_only_map_with_a_black_ground_has_its_sun() {
    // Sky-only probes leave the lower hemisphere black: the median is
    // taken over the texels with light, so the sun still stands out.
    let centre = direction(35.0, 60.0);
    let (mut map, drawn) = disk_sun_map(1024, centre, 2.0);
    for y in 256..512 {
        for x in 0..1024 {
            *map.texel_mut(x, y) = [0.0; 3];
        }
    }
    let found = find_sun(&map, &EnvTransform::default(), &SunOptions::default()).unwrap();
    let sun = found
        .sun
        .unwrap_or_else(|| panic!("no sun: {:?}", found.no_sun));
    assert!(DVec3::from(sun.direction).angle_between(centre) < 0.1 * PI / 512.0);
    assert!((sun.irradiance[1] / drawn[1] - 1.0).abs() < 1e-6);
}
