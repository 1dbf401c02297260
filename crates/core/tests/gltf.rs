//! glTF loading on files written by the test itself: embedded (data URI)
//! buffers, strips and fans, every index type, shared meshes, negative
//! determinants, skipped primitives and cameras under scaled parents.

use crate::common;

use std::path::PathBuf;

use glam::Vec3;
use mediancut_core::scene::{Scene, SceneError};
use serde_json::json;

fn base64(bytes: &[u8]) -> String {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(TABLE[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn write(name: &str, doc: &serde_json::Value) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mediancut-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
    path
}

/// A unit quad in the z = 0 plane, drawn four ways, instanced by two nodes
/// (one mirrored), with a point primitive and a camera under a scaled parent.
fn test_document() -> serde_json::Value {
    let positions: [[f32; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let mut bytes: Vec<u8> = positions
        .iter()
        .flatten()
        .flat_map(|f| f.to_le_bytes())
        .collect(); // 48 bytes
    let strip_u8: [u8; 4] = [0, 1, 2, 3];
    bytes.extend_from_slice(&strip_u8); // offset 48
    let fan_u16: [u16; 4] = [0, 1, 3, 2];
    bytes.extend(fan_u16.iter().flat_map(|i| i.to_le_bytes())); // offset 52
    let tris_u32: [u32; 6] = [0, 1, 3, 0, 3, 2];
    bytes.extend(tris_u32.iter().flat_map(|i| i.to_le_bytes())); // offset 60, 24 bytes
    json!({
        "asset": { "version": "2.0" },
        "buffers": [{ "byteLength": bytes.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bytes)) }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 4 },
            { "buffer": 0, "byteOffset": 52, "byteLength": 8 },
            { "buffer": 0, "byteOffset": 60, "byteLength": 24 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0] },
            { "bufferView": 1, "componentType": 5121, "count": 4, "type": "SCALAR" },
            { "bufferView": 2, "componentType": 5123, "count": 4, "type": "SCALAR" },
            { "bufferView": 3, "componentType": 5125, "count": 6, "type": "SCALAR" }
        ],
        "materials": [{ "pbrMetallicRoughness": { "baseColorFactor": [0.5, 0.25, 0.125, 1.0] } }],
        "meshes": [{ "primitives": [
            { "attributes": { "POSITION": 0 }, "indices": 1, "mode": 5, "material": 0 },
            { "attributes": { "POSITION": 0 }, "indices": 2, "mode": 6 },
            { "attributes": { "POSITION": 0 }, "indices": 3, "mode": 4 },
            { "attributes": { "POSITION": 0 }, "mode": 4 },
            { "attributes": { "POSITION": 0 }, "mode": 0 }
        ]}],
        "cameras": [{ "type": "perspective", "perspective": { "yfov": 0.5, "znear": 0.1 } }],
        "nodes": [
            { "mesh": 0, "translation": [0.0, 0.0, -5.0] },
            { "mesh": 0, "matrix": [-2.0, 0.0, 0.0, 0.0,  0.0, 1.0, 0.0, 0.0,  0.0, 0.0, 1.0, 0.0,  10.0, 0.0, 0.0, 1.0] },
            { "scale": [4.0, 4.0, 4.0], "children": [3] },
            { "camera": 0, "translation": [0.0, 0.5, 2.0] }
        ],
        "scenes": [{ "nodes": [0, 1, 2] }],
        "scene": 0
    })
}

#[test]
fn embedded_buffers_strips_fans_indices_instances_and_cameras() {
    let path = write("quads.gltf", &test_document());
    let scene = Scene::load_gltf(&path).unwrap_or_else(|e| panic!("{e}"));
    // Per node: strip 2 + fan 2 + indexed list 2 + non-indexed list 1 (4 vertices: one triangle).
    assert_eq!(scene.triangles.len(), 2 * 7);
    // Every triangle is a half of the unit quad, so each has area 1/2 (x2 for the mirrored node).
    for t in &scene.triangles {
        let area = 0.5 * t.geometric_normal().length();
        assert!(
            (area - 0.5).abs() < 1e-6 || (area - 1.0).abs() < 1e-6,
            "area {area}"
        );
        assert!(t.normals.is_none(), "no normals in the file: flat shading");
        // Counter-clockwise seen from +z in the file: the front face stays
        // +z in both instances, the mirrored one's winding reversed.
        assert!(t.geometric_normal().z > 0.0, "{:?}", t.positions);
    }
    // The mirrored instance (determinant -2) sits at x in [8, 10].
    let mirrored: Vec<_> = scene
        .triangles
        .iter()
        .filter(|t| t.positions[0].x > 5.0)
        .collect();
    assert_eq!(mirrored.len(), 7);
    for t in &mirrored {
        for p in t.positions {
            assert!((8.0..=10.0).contains(&p.x), "{p}");
        }
    }
    // Strip and fan cover the quad exactly: their four triangles' areas sum to 2 x 1.
    let first_node_area: f32 = scene
        .triangles
        .iter()
        .filter(|t| t.positions[0].z < -4.0)
        .take(4)
        .map(|t| 0.5 * t.geometric_normal().length())
        .sum();
    assert!((first_node_area - 2.0).abs() < 1e-5);
    // The point primitive was skipped, with a warning.
    assert!(
        scene.warnings.iter().any(|w| w.contains("Points")),
        "{:?}",
        scene.warnings
    );
    // Material 0 on the strip; the default material elsewhere.
    assert_eq!(
        scene.materials[scene.triangles[0].material as usize].base_color,
        [0.5, 0.25, 0.125, 1.0]
    );
    assert!(
        scene
            .triangles
            .iter()
            .any(|t| scene.materials[t.material as usize].base_color == [1.0; 4])
    );
    // The camera under a scale-4 parent: at (0, 2, 8), looking down -Z, 0.5 rad field of view.
    assert_eq!(scene.cameras.len(), 1);
    let c = scene.cameras[0];
    assert!(
        (Vec3::from(c.eye) - Vec3::new(0.0, 2.0, 8.0)).length() < 1e-5,
        "{:?}",
        c.eye
    );
    let (_, up, forward) = c.basis();
    assert!((forward - Vec3::NEG_Z).length() < 1e-6 && (up - Vec3::Y).length() < 1e-6);
    assert!((c.yfov_deg - 0.5f32.to_degrees()).abs() < 1e-4);
}

#[test]
fn unsupported_and_broken_files_are_clear_errors() {
    let mut doc = test_document();
    // Each with the command that converts it, where one exists.
    for (extension, hint) in [
        ("KHR_draco_mesh_compression", "gltf-transform/cli copy"),
        ("EXT_texture_avif", "gltf-transform/cli png"),
        ("MSFT_unknown_future", "re-export the model without it"),
    ] {
        doc["extensionsUsed"] = json!([extension]);
        doc["extensionsRequired"] = json!([extension]);
        let err = Scene::load_gltf(&write("required.gltf", &doc)).unwrap_err();
        assert!(
            matches!(err, SceneError::UnsupportedExtension { .. }),
            "{err}"
        );
        let message = err.to_string();
        assert!(
            message.contains(extension)
                && message.contains("required.gltf")
                && message.contains(hint),
            "{message}"
        );
    }

    // Only points: no triangles at all is an error, not an empty image.
    let mut doc = test_document();
    doc["meshes"][0]["primitives"] = json!([{ "attributes": { "POSITION": 0 }, "mode": 0 }]);
    let err = Scene::load_gltf(&write("points.gltf", &doc)).unwrap_err();
    assert!(
        matches!(err, SceneError::NoTriangles { .. }) && err.to_string().contains("Points"),
        "{err}"
    );

    // A buffer that is not there.
    let mut doc = test_document();
    doc["buffers"][0]["uri"] = json!("missing.bin");
    let err = Scene::load_gltf(&write("missing-buffer.gltf", &doc)).unwrap_err();
    assert!(err.to_string().contains("missing-buffer.gltf"), "{err}");

    // Indices past the end of the vertices are skipped with a warning.
    let mut doc = test_document();
    doc["accessors"][0]["count"] = json!(3);
    doc["accessors"][0]["max"] = json!([1.0, 0.0, 0.0]);
    let scene = Scene::load_gltf(&write("short.gltf", &doc)).unwrap();
    assert!(
        scene.warnings.iter().any(|w| w.contains("out-of-range")),
        "{:?}",
        scene.warnings
    );
}

#[test]
fn cameras_come_in_the_order_of_their_nodes() {
    let mut doc = test_document();
    doc["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "camera": 0, "translation": [0.0, 0.0, 10.0] }));
    doc["scenes"][0]["nodes"] = json!([4, 0, 1, 2]);
    let scene = Scene::load_gltf(&write("two-cameras.gltf", &doc)).unwrap();
    assert_eq!(scene.cameras.len(), 2);
    // Node 3 (under the scaled node 2) comes before node 4, whatever the hierarchy.
    assert!((Vec3::from(scene.cameras[0].eye) - Vec3::new(0.0, 2.0, 8.0)).length() < 1e-5);
    assert!((Vec3::from(scene.cameras[1].eye) - Vec3::new(0.0, 0.0, 10.0)).length() < 1e-5);
}

/// The share of corners whose tangent is a unit vector orthogonal to the
/// normal and points along increasing u (dP/du of its triangle).
fn tangents_follow_u(scene: &mediancut_core::scene::Scene) -> f64 {
    let (mut good, mut all) = (0usize, 0usize);
    for t in &scene.triangles {
        let tangents = t
            .tangents
            .expect("a normal-mapped triangle without tangents");
        let (e1, e2) = (
            t.positions[1] - t.positions[0],
            t.positions[2] - t.positions[0],
        );
        let (d1, d2) = (t.uvs[1] - t.uvs[0], t.uvs[2] - t.uvs[0]);
        let det = d1.x * d2.y - d2.x * d1.y;
        if det.abs() < 1e-12 {
            continue;
        }
        let dp_du = ((e1 * d2.y - e2 * d1.y) / det).normalize_or_zero();
        let normals = t.normals.unwrap_or([t.geometric_normal().normalize(); 3]);
        for (tangent, n) in tangents.iter().zip(normals) {
            all += 1;
            let xyz = tangent.truncate();
            good += ((xyz.length() - 1.0).abs() < 1e-3
                && xyz.dot(n).abs() < 0.05
                && xyz.dot(dp_du) > 0.5
                && tangent.w.abs() == 1.0) as usize;
        }
    }
    good as f64 / all.max(1) as f64
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn normal_mapped_models_get_tangents_from_the_file_or_mikktspace() {
    use mediancut_core::scene::generate_tangents;
    let models = common::assets().join("models");
    // NormalTangentTest has no TANGENT: generated (MikkTSpace).
    let generated =
        Scene::load_gltf(&models.join("NormalTangentTest/NormalTangentTest.gltf")).unwrap();
    assert!(generated.materials[0].normal_texture.is_some());
    let share = tangents_follow_u(&generated);
    assert!(
        share > 0.99,
        "NormalTangentTest: {share} of generated tangents follow u"
    );
    // WaterBottle has TANGENT: read, in world space; MikkTSpace on the
    // same triangles gives (nearly) the same frames, as glTF expects.
    let file = Scene::load_gltf(&models.join("WaterBottle/WaterBottle.gltf")).unwrap();
    let share = tangents_follow_u(&file);
    assert!(
        share > 0.95,
        "WaterBottle: {share} of the file's tangents follow u"
    );
    let mut ours = file.triangles.clone();
    for t in &mut ours {
        t.tangents = None;
    }
    generate_tangents(&mut ours).unwrap();
    let (mut agree, mut all) = (0usize, 0usize);
    for (a, b) in file.triangles.iter().zip(&ours) {
        for (ta, tb) in a.tangents.unwrap().iter().zip(b.tangents.unwrap()) {
            all += 1;
            agree += (ta.truncate().dot(tb.truncate()) > 0.9 && ta.w == tb.w) as usize;
        }
    }
    assert!(
        agree as f64 > 0.9 * all as f64,
        "WaterBottle: only {agree} of {all} file tangents match MikkTSpace's"
    );
    // Models without a normal texture carry no tangents.
    let plain = Scene::load_gltf(&models.join("BoxTextured/BoxTextured.gltf")).unwrap();
    assert!(plain.triangles.iter().all(|t| t.tangents.is_none()));
}

#[test]
fn khr_texture_transform_is_read_and_applied() {
    use mediancut_core::scene::texture_transform;
    // A 2x1 image: black, white.
    let mut png = Vec::new();
    image::RgbaImage::from_raw(2, 1, vec![0, 0, 0, 255, 255, 255, 255, 255])
        .unwrap()
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let mut doc = test_document();
    doc["extensionsUsed"] = json!(["KHR_texture_transform"]);
    doc["images"] = json!([{ "uri": format!("data:image/png;base64,{}", base64(&png)) }]);
    doc["textures"] = json!([{ "source": 0 }]);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({
        "index": 0,
        "extensions": { "KHR_texture_transform": { "offset": [0.5, 0.0], "rotation": 0.0, "scale": [0.5, 1.0] } }
    });
    let scene =
        Scene::load_gltf(&write("transformed.gltf", &doc)).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        scene
            .warnings
            .iter()
            .all(|w| !w.contains("KHR_texture_transform")),
        "{:?}",
        scene.warnings
    );
    let texture = &scene.textures[scene.materials[0].texture.unwrap()];
    assert_eq!(
        texture.transform,
        texture_transform([0.5, 0.0], 0.0, [0.5, 1.0])
    );
    // u = 0.25 lands on 0.5 x 0.25 + 0.5 = 0.625: inside the white texel's half.
    let at = |u: f32| texture.sample(glam::Vec2::new(u, 0.5)).x;
    assert!(at(0.25) > 0.7, "{}", at(0.25));
    let mut plain = texture.clone();
    plain.transform = mediancut_core::scene::IDENTITY_UV;
    assert!(plain.sample(glam::Vec2::new(0.25, 0.5)).x < 0.01);
    // The rotation: counter-clockwise in glTF's v-down UV space, so a
    // quarter turn takes (1, 0) to (0, -1) and (0, 1) to (1, 0) (glTF
    // issue 1563: the extension's GLSL listing has the transpose).
    let r = texture_transform([0.0, 0.0], std::f32::consts::FRAC_PI_2, [1.0, 1.0]);
    assert!(r[0].abs() < 1e-6 && (r[3] + 1.0).abs() < 1e-6, "{r:?}");
    assert!((r[1] - 1.0).abs() < 1e-6 && r[4].abs() < 1e-6, "{r:?}");
    // Translation after rotation after scale: (1, 0) scaled by 2, turned,
    // then offset.
    let m = texture_transform([0.25, 0.5], std::f32::consts::FRAC_PI_2, [2.0, 3.0]);
    let apply = |u: f32, v: f32| (m[0] * u + m[1] * v + m[2], m[3] * u + m[4] * v + m[5]);
    let (u, v) = apply(1.0, 0.0);
    assert!(
        (u - 0.25).abs() < 1e-6 && (v - (0.5 - 2.0)).abs() < 1e-6,
        "({u}, {v})"
    );
}

#[test]
fn khr_materials_ior_and_specular_set_the_dielectric_fresnel() {
    let mut doc = test_document();
    doc["extensionsUsed"] = json!(["KHR_materials_ior", "KHR_materials_specular"]);
    doc["materials"] = json!([
        { "extensions": {
            "KHR_materials_ior": { "ior": 2.0 },
            "KHR_materials_specular": { "specularFactor": 0.5, "specularColorFactor": [1.0, 0.5, 0.25] }
        } },
        // Out of range: warned about, glTF's defaults used.
        { "extensions": {
            "KHR_materials_ior": { "ior": 0.5 },
            "KHR_materials_specular": { "specularFactor": 3.0, "specularTexture": { "index": 0 } }
        } }
    ]);
    doc["textures"] = json!([{ "source": 0 }]);
    let png = mediancut_core::image::encode_rgbd_png(1, 1, &[[0.5; 3]]).unwrap();
    doc["images"] = json!([{ "uri": format!("data:image/png;base64,{}", base64(&png)) }]);
    doc["meshes"][0]["primitives"][1]["material"] = json!(1);
    let scene = Scene::load_gltf(&write("ior.gltf", &doc)).unwrap();
    let d = scene.materials[0].pbr.unwrap().dielectric;
    assert_eq!(
        (d.ior, d.specular, d.specular_color),
        (2.0, 0.5, [1.0, 0.5, 0.25])
    );
    // ((2 - 1) / (2 + 1))^2 = 1/9, times the colour.
    let f0 = d.f0();
    for (c, k) in f0.iter().zip([1.0, 0.5, 0.25]) {
        assert!((c - k / 9.0).abs() < 1e-7, "{f0:?}");
    }
    let defaults = scene.materials[1].pbr.unwrap().dielectric;
    assert_eq!(defaults, mediancut_core::scene::Dielectric::GLTF_DEFAULT);
    for expect in ["ior 0.5", "specularFactor 3", "textures are not read"] {
        assert!(
            scene.warnings.iter().any(|w| w.contains(expect)),
            "no warning with {expect:?}: {:?}",
            scene.warnings
        );
    }
    // Read, so not reported as ignored.
    assert!(
        !scene
            .warnings
            .iter()
            .any(|w| w.contains("ignored by mediancut"))
    );
}
