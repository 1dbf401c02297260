//! The light rigs for other tools (OpenUSD, Mitsuba 3, pbrt-v4, glTF):
//! written, read back, and every light's direction, irradiance and size
//! equal to the light set's. (scripts/check-rigs.py opens the same files in
//! OpenUSD and Mitsuba themselves, in CI.)

use mediancut_core::envmap::EnvTransform;
use mediancut_core::lights::{CutOptions, LightSet, cone_diameter_deg, cut_lights};
use mediancut_core::sky::default_sky;

fn rig() -> LightSet {
    cut_lights(
        &default_sky(256),
        &EnvTransform::default(),
        &CutOptions {
            lights: 8,
            ..Default::default()
        },
    )
    .unwrap()
}

/// The numbers inside the first `(...)` or `[...]` after `key` in `text`.
fn numbers_after(text: &str, key: &str) -> Vec<f64> {
    let start = text.find(key).unwrap_or_else(|| panic!("no {key}")) + key.len();
    let rest = &text[start..];
    let open = rest.find(['(', '[', '"']).unwrap();
    let close = rest[open + 1..].find([')', ']', '"']).unwrap() + open + 1;
    rest[open + 1..close]
        .split([',', ' '])
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect()
}

/// The number that ends the line where `key` is.
fn scalar_after(text: &str, key: &str) -> f64 {
    let start = text.find(key).unwrap_or_else(|| panic!("no {key}")) + key.len();
    let line = text[start..].lines().next().unwrap();
    line.trim().parse().unwrap()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1.0))
}

#[test]
fn usd_lights_carry_our_irradiance_direction_and_size() {
    let set = rig();
    let usda = set.to_usda();
    assert!(usda.starts_with("#usda 1.0"));
    let blocks: Vec<&str> = usda.split("def DistantLight").skip(1).collect();
    assert_eq!(blocks.len(), set.lights.len());
    for (block, light) in blocks.iter().zip(&set.lights) {
        assert!(block.contains("bool inputs:normalize = true"));
        let intensity = scalar_after(block, "inputs:intensity =");
        let color = numbers_after(block, "inputs:color =");
        let irradiance: Vec<f64> = color.iter().map(|c| c * intensity).collect();
        assert!(
            close(&irradiance, &light.irradiance, 1e-9),
            "{irradiance:?} vs {:?}",
            light.irradiance
        );
        // The orientation turns +Z onto the direction toward the light.
        let q = numbers_after(block, "xformOp:orient =");
        let (w, v) = (q[0], glam::DVec3::new(q[1], q[2], q[3]));
        let z = glam::DVec3::Z;
        let turned = z + 2.0 * w * v.cross(z) + 2.0 * v.cross(v.cross(z));
        assert!(
            close(&turned.to_array(), &light.direction, 1e-5),
            "{turned} vs {:?}",
            light.direction
        );
        let angle = scalar_after(block, "inputs:angle =");
        assert!((angle - light.angle_deg).abs() < 1e-9 && angle > 0.0);
    }
}

#[test]
fn mitsuba_and_pbrt_lights_travel_away_from_the_light_with_our_irradiance() {
    let set = rig();
    let xml = set.to_mitsuba();
    let emitters: Vec<&str> = xml
        .split("<emitter type=\"directional\">")
        .skip(1)
        .collect();
    assert_eq!(emitters.len(), set.lights.len());
    for (e, light) in emitters.iter().zip(&set.lights) {
        let direction: Vec<f64> = ["x=", "y=", "z="]
            .iter()
            .map(|k| numbers_after(e, k)[0])
            .collect();
        let travel: Vec<f64> = light.direction.iter().map(|c| -c).collect();
        assert!(close(&direction, &travel, 1e-12));
        assert!(close(
            &numbers_after(e, "name=\"irradiance\" value="),
            &light.irradiance,
            1e-12
        ));
    }
    let pbrt = set.to_pbrt();
    let sources: Vec<&str> = pbrt.split("LightSource \"distant\"").skip(1).collect();
    assert_eq!(sources.len(), set.lights.len());
    for (s, light) in sources.iter().zip(&set.lights) {
        assert!(close(
            &numbers_after(s, "\"point3 from\""),
            &light.direction,
            1e-12
        ));
        assert_eq!(numbers_after(s, "\"point3 to\""), vec![0.0; 3]);
        assert!(close(
            &numbers_after(s, "\"rgb L\""),
            &light.irradiance,
            1e-12
        ));
    }
}

#[test]
fn sizes_are_the_cones_of_the_regions_and_points_have_none() {
    // A hemisphere is a cone of 180 degrees; the whole sphere 360.
    assert!((cone_diameter_deg(2.0 * std::f64::consts::PI) - 180.0).abs() < 1e-9);
    assert!((cone_diameter_deg(4.0 * std::f64::consts::PI) - 360.0).abs() < 1e-9);
    assert_eq!(cone_diameter_deg(0.0), 0.0);
    let set = rig();
    let one = cut_lights(
        &default_sky(256),
        &EnvTransform::default(),
        &CutOptions {
            lights: 1,
            ..Default::default()
        },
    )
    .unwrap();
    assert!((one.lights[0].angle_deg - 360.0).abs() < 1e-6);
    let gltf = set.to_gltf();
    for (l, light) in gltf["extensions"]["KHR_lights_punctual"]["lights"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&set.lights)
    {
        assert_eq!(l["extras"]["angle_deg"].as_f64().unwrap(), light.angle_deg);
    }
    let points = set.as_points();
    assert!(points.lights.iter().all(|l| l.angle_deg == 0.0));
    assert!(points.to_usda().contains("float inputs:angle = 0\n"));
}

/// A plain cut with an engine rig's ambient attached, turned and scaled.
fn engine_rig() -> LightSet {
    use mediancut_core::lights::{Ambient, EngineRig};
    let mut set = rig();
    set.lights.truncate(1);
    set.engine = Some(EngineRig {
        sun: None,
        ambient: Ambient {
            residual: "the rest.exr".into(),
            sh9_radiance: [[0.0; 3]; 9],
            sh9_irradiance: [[0.0; 3]; 9],
            map_sh9_radiance: [[0.0; 3]; 9],
            map_sh9_irradiance: [[0.0; 3]; 9],
            sh9_basis: String::new(),
            rotate_deg: 30.0,
            scale: 2.5,
        },
    });
    set
}

#[test]
fn an_engine_rig_brings_its_residual_map_along() {
    // (scripts/check-rigs.py and check-blender-rig.py render these in
    // Mitsuba and Cycles against the original map, in CI.)
    let set = engine_rig();
    let usda = set.to_usda();
    let dome = usda.split("def DomeLight").nth(1).expect("a DomeLight");
    assert!(dome.contains("asset inputs:texture:file = @the rest.exr@"));
    assert!(dome.contains("token inputs:texture:format = \"latlong\""));
    assert_eq!(scalar_after(dome, "float inputs:intensity ="), 2.5);
    assert_eq!(scalar_after(dome, "float xformOp:rotateY ="), 30.0);
    let xml = set.to_mitsuba();
    assert!(xml.contains("<emitter type=\"envmap\">"));
    assert!(xml.contains("<string name=\"filename\" value=\"the rest.exr\"/>"));
    assert!(xml.contains("<float name=\"scale\" value=\"2.5\"/>"));
    assert!(xml.contains("<rotate y=\"1\" angle=\"30\"/>"));
    let py = set.to_blender();
    assert!(py.contains("RESIDUAL = \"the rest.exr\"\nROTATE_DEG = 30.0\nSCALE = 2.5\n"));
    // The sun's direction in Blender's frame: our (x, y, z) is its (x, -z, y).
    let d = set.lights[0].direction;
    assert_eq!(
        numbers_after(&py, "SUNS = [\n    (")[..3],
        [d[0], -d[2], d[1]]
    );
    // A plain cut's rigs have no ambient.
    assert!(!rig().to_usda().contains("DomeLight"));
    assert!(!rig().to_mitsuba().contains("envmap"));
    assert!(rig().to_blender().contains("RESIDUAL = None"));
}

#[test]
fn rgbd_pngs_decode_to_the_radiance() {
    // rgb / alpha gives the radiance back, within 8-bit steps of the
    // scaled value, up to 255; dim values keep alpha 1.
    let texels = [
        [0.0f32, 0.5, 1.0],
        [3.0, 2.0, 1.0],
        [200.0, 20.0, 2.0],
        [0.01, 0.02, 0.03],
    ];
    let bytes = mediancut_core::image::encode_rgbd_png(2, 2, &texels).unwrap();
    let decoded = image::load_from_memory(&bytes).unwrap().to_rgba8();
    for (t, p) in texels.iter().zip(decoded.pixels()) {
        let d = p[3] as f32 / 255.0;
        for c in 0..3 {
            let back = p[c] as f32 / 255.0 / d;
            assert!(
                (back - t[c]).abs() <= 0.5 / 255.0 / d + 1e-6,
                "{t:?} came back as {p:?}"
            );
        }
    }
    assert_eq!(decoded.get_pixel(1, 1)[3], 255);
}
