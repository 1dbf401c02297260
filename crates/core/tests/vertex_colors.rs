//! COLOR_0 as glTF stores it (float VEC4, normalized unsigned byte VEC3,
//! normalized unsigned short VEC4) becomes each triangle's vertex colours,
//! linear RGBA, which multiply the base colour (the CPU twin's albedo).

use base64::Engine;
use glam::Vec4;
use mediancut_core::scene::Scene;
use serde_json::json;

/// A glTF with one triangle a primitive, COLOR_0 stored as `(component
/// type, type, normalized)` for each, the colours red, green, blue at the
/// three corners (alpha 0.5 where the type has alpha).
fn colored_triangles() -> serde_json::Value {
    let mut bin: Vec<u8> = Vec::new();
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0];
    bin.extend(positions.iter().flat_map(|p| p.to_le_bytes()));
    let colors_f32: Vec<u8> = [
        1.0f32, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 1.0, 0.5,
    ]
    .iter()
    .flat_map(|c| c.to_le_bytes())
    .collect();
    // u8 VEC3: 3 bytes a vertex, padded to 4 (byteStride) as glTF requires.
    let colors_u8: Vec<u8> = vec![255, 0, 0, 0, 0, 255, 0, 0, 0, 0, 255, 0];
    let colors_u16: Vec<u8> = [
        65535u16, 0, 0, 32768, 0, 65535, 0, 32768, 0, 0, 65535, 32768,
    ]
    .iter()
    .flat_map(|c| c.to_le_bytes())
    .collect();
    let mut views = vec![json!({ "buffer": 0, "byteOffset": 0, "byteLength": 36 })];
    let mut offset = 36;
    for (bytes, stride) in [
        (&colors_f32, None),
        (&colors_u8, Some(4)),
        (&colors_u16, None),
    ] {
        let mut view = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(s) = stride {
            view["byteStride"] = json!(s);
        }
        views.push(view);
        bin.extend(bytes.iter());
        offset += bytes.len();
    }
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    );
    let gltf = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [
            { "attributes": { "POSITION": 0, "COLOR_0": 1 } },
            { "attributes": { "POSITION": 0, "COLOR_0": 2 } },
            { "attributes": { "POSITION": 0, "COLOR_0": 3 } }
        ] }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
              "min": [0.0, 0.0, -1.0], "max": [1.0, 0.0, 0.0] },
            { "bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC4" },
            { "bufferView": 2, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC3" },
            { "bufferView": 3, "componentType": 5123, "normalized": true, "count": 3, "type": "VEC4" }
        ],
        "bufferViews": views,
        "buffers": [{ "uri": uri, "byteLength": bin.len() }]
    });
    gltf
}

fn write(gltf: &serde_json::Value, name: &str) -> std::path::PathBuf {
    let path = std::env::temp_dir().join(format!("mediancut-{name}-{}.gltf", std::process::id()));
    std::fs::write(&path, serde_json::to_vec(gltf).unwrap()).unwrap();
    path
}

#[test]
fn color_0_in_every_stored_form_becomes_vertex_colours() {
    let path = write(&colored_triangles(), "colors");
    let scene = Scene::load_gltf(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(scene.triangles.len(), 3);
    let alphas = [0.5, 1.0, 32768.0 / 65535.0];
    for (i, (t, alpha)) in scene.triangles.iter().zip(alphas).enumerate() {
        let c = t.colors.expect("COLOR_0 read");
        let expect = [
            Vec4::new(1.0, 0.0, 0.0, alpha),
            Vec4::new(0.0, 1.0, 0.0, alpha),
            Vec4::new(0.0, 0.0, 1.0, alpha),
        ];
        for (got, want) in c.iter().zip(expect) {
            assert!((*got - want).abs().max_element() < 1e-6, "{c:?}");
        }
        // The CPU twin: the default material's white base colour times the
        // interpolated colour.
        let albedo = scene.albedo(i, 0.25, 0.5);
        assert!(
            (albedo - glam::Vec3::new(0.25, 0.25, 0.5))
                .abs()
                .max_element()
                < 1e-6,
            "{albedo}"
        );
    }
    // Clay is geometry alone: the colours go with the materials.
    let mut clay = scene.clone();
    clay.make_clay(0.8);
    assert!(clay.triangles.iter().all(|t| t.colors.is_none()));
}

#[test]
fn every_ignored_extension_and_feature_gets_a_warning() {
    let mut gltf = colored_triangles();
    gltf["extensionsUsed"] = json!([
        "KHR_materials_clearcoat",
        "KHR_lights_punctual",
        "EXT_something_new"
    ]);
    // An animation of the node's translation: the scene stays at rest.
    gltf["animations"] = json!([{
        "channels": [{ "sampler": 0, "target": { "node": 0, "path": "translation" } }],
        "samplers": [{ "input": 4, "output": 5 }]
    }]);
    let accessors = gltf["accessors"].as_array_mut().unwrap();
    accessors.push(json!({ "bufferView": 1, "componentType": 5126, "count": 1, "type": "SCALAR", "min": [1.0], "max": [1.0] }));
    accessors.push(json!({ "bufferView": 1, "componentType": 5126, "count": 1, "type": "VEC3" }));
    let path = write(&gltf, "ignored");
    let scene = Scene::load_gltf(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    for needle in [
        "KHR_materials_clearcoat",
        "KHR_lights_punctual",
        "EXT_something_new",
        "1 animations ignored",
    ] {
        assert_eq!(
            scene.warnings.iter().filter(|w| w.contains(needle)).count(),
            1,
            "{needle}: {:?}",
            scene.warnings
        );
    }
}
