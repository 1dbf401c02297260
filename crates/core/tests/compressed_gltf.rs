//! glTF as compressors write it, on files this test makes: integer
//! attributes (KHR_mesh_quantization), meshopt-compressed views
//! (EXT_meshopt_compression, encoded here by meshoptimizer's own
//! encoders), WebP textures (EXT_texture_webp, encoded by the image crate),
//! KTX2 headers (KHR_texture_basisu; real KTX2 files, made by Basis
//! Universal's own encoder, are peer_variants' in the GPU tests) and DDS
//! textures we do not decode; and each damaged: refused with the file and
//! the JSON path, never a panic or a silently different scene.

use std::path::PathBuf;

use base64::Engine;
use mediancut_core::scene::{Scene, SceneError};
use serde_json::{Value, json};

fn data_uri(bytes: &[u8]) -> String {
    format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

fn write(name: &str, doc: &Value) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mediancut-compressed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
    path
}

fn le<T: Copy, const N: usize>(values: &[T], to: impl Fn(T) -> [u8; N]) -> Vec<u8> {
    values.iter().flat_map(|&v| to(v)).collect()
}

/// Pad to a multiple of 4 (vertex attributes start 4-byte aligned).
fn pad(bytes: &mut Vec<u8>) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(0);
    }
}

/// One triangle with SHORT positions (scaled by its node), BYTE normalized
/// normals and TEXCOORD_0 of `uv_type` (component type, normalized, values).
fn quantized_triangle(uv: (u32, bool, &[i64; 6])) -> Value {
    let (uv_component, uv_normalized, uv_values) = uv;
    let mut bytes = Vec::new();
    // Positions: SHORT VEC3, stride 8.
    for p in [[0i16, 0, 0], [1000, 0, 0], [0, 1000, 0]] {
        bytes.extend(le(&p, i16::to_le_bytes));
        bytes.extend([0, 0]);
    }
    // Normals: BYTE normalized VEC3, stride 4.
    for _ in 0..3 {
        bytes.extend([0u8, 0, 127, 0]);
    }
    // Texture coordinates, stride 4 or 8.
    let uv_start = bytes.len();
    let size = match uv_component {
        5120 | 5121 => 1,
        _ => 2,
    };
    for pair in uv_values.chunks(2) {
        for &v in pair {
            bytes.extend(&(v as i32).to_le_bytes()[..size]);
        }
        pad(&mut bytes);
    }
    let uv_stride = (bytes.len() - uv_start) / 3;
    json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_mesh_quantization"],
        "extensionsRequired": ["KHR_mesh_quantization"],
        "buffers": [{"byteLength": bytes.len(), "uri": data_uri(&bytes)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 24, "byteStride": 8},
            {"buffer": 0, "byteOffset": 24, "byteLength": 12, "byteStride": 4},
            {"buffer": 0, "byteOffset": uv_start, "byteLength": bytes.len() - uv_start, "byteStride": uv_stride},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5122, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1000, 1000, 0]},
            {"bufferView": 1, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": uv_component, "normalized": uv_normalized, "count": 3, "type": "VEC2"},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}]}],
        "nodes": [{"mesh": 0, "scale": [0.001, 0.001, 0.001]}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    })
}

#[test]
fn quantized_attributes_are_dequantized_as_the_specification_says() {
    // (component type, normalized, the three corners' (u, v), what they mean)
    let cases: [(u32, bool, [i64; 6], [f32; 6]); 5] = [
        (
            5121,
            true,
            [0, 0, 255, 0, 0, 255],
            [0.0, 0.0, 1.0, 0.0, 0.0, 1.0],
        ),
        (
            5120,
            true,
            [0, 0, 127, -128, -127, 64],
            [0.0, 0.0, 1.0, -1.0, -1.0, 64.0 / 127.0],
        ),
        (
            5123,
            true,
            [0, 0, 65535, 0, 0, 32768],
            [0.0, 0.0, 1.0, 0.0, 0.0, 32768.0 / 65535.0],
        ),
        (
            5122,
            true,
            [0, 0, -32768, 32767, 0, 0],
            [0.0, 0.0, -1.0, 1.0, 0.0, 0.0],
        ),
        // Not normalized: the integers themselves (a texture transform scales them).
        (
            5123,
            false,
            [0, 0, 3, 0, 0, 7],
            [0.0, 0.0, 3.0, 0.0, 0.0, 7.0],
        ),
    ];
    for (component, normalized, values, expected) in cases {
        let doc = quantized_triangle((component, normalized, &values));
        let scene =
            Scene::load_gltf(&write("quantized.gltf", &doc)).unwrap_or_else(|e| panic!("{e}"));
        let t = &scene.triangles[0];
        let p: Vec<[f32; 3]> = t.positions.iter().map(|p| p.to_array()).collect();
        assert_eq!(p, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(t.normals.map(|n| n[0].to_array()), Some([0.0, 0.0, 1.0]));
        let uv: Vec<f32> = t.uvs.iter().flat_map(|u| u.to_array()).collect();
        assert_eq!(
            uv, expected,
            "component type {component}, normalized {normalized}"
        );
    }
}

#[test]
fn integer_attributes_without_the_extension_are_refused() {
    let mut doc = quantized_triangle((5121, true, &[0, 0, 255, 0, 0, 255]));
    doc["extensionsUsed"] = json!([]);
    doc["extensionsRequired"] = json!([]);
    let err = Scene::load_gltf(&write("unquantized.gltf", &doc)).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("accessors[0]")
            && message.contains("POSITION")
            && message.contains("SHORT"),
        "{message}"
    );
}

/// A quad (two triangles) as float positions and u16 indices, compressed
/// with meshoptimizer into buffer 0, decoded into the fallback buffer 1;
/// its normals octahedral-filtered BYTEs.
fn meshopt_quad() -> (Value, Value) {
    let positions: [[f32; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let indices: [u32; 6] = [0, 1, 3, 0, 3, 2];
    let normals = meshopt::encoding::encode_filter_oct::<i8>(&[[0.0, 0.0, 1.0, 0.0]; 4], 8);
    let vertices = meshopt::encoding::encode_vertex_buffer(&positions).unwrap();
    let normals_encoded = meshopt::encoding::encode_vertex_buffer(&normals).unwrap();
    let triangles = meshopt::encoding::encode_index_buffer(&indices, 4).unwrap();
    let mut compressed = vertices.clone();
    pad(&mut compressed);
    let normals_at = compressed.len();
    compressed.extend(&normals_encoded);
    pad(&mut compressed);
    let indices_at = compressed.len();
    compressed.extend(&triangles);
    let doc = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["EXT_meshopt_compression", "KHR_mesh_quantization"],
        "extensionsRequired": ["EXT_meshopt_compression", "KHR_mesh_quantization"],
        "buffers": [
            {"byteLength": compressed.len(), "uri": data_uri(&compressed)},
            {"byteLength": 76, "extensions": {"EXT_meshopt_compression": {"fallback": true}}},
        ],
        "bufferViews": [
            {"buffer": 1, "byteOffset": 0, "byteLength": 48, "byteStride": 12,
             "extensions": {"EXT_meshopt_compression": {
                "buffer": 0, "byteOffset": 0, "byteLength": vertices.len(),
                "byteStride": 12, "count": 4, "mode": "ATTRIBUTES"}}},
            {"buffer": 1, "byteOffset": 48, "byteLength": 16, "byteStride": 4,
             "extensions": {"EXT_meshopt_compression": {
                "buffer": 0, "byteOffset": normals_at, "byteLength": normals_encoded.len(),
                "byteStride": 4, "count": 4, "mode": "ATTRIBUTES", "filter": "OCTAHEDRAL"}}},
            {"buffer": 1, "byteOffset": 64, "byteLength": 12,
             "extensions": {"EXT_meshopt_compression": {
                "buffer": 0, "byteOffset": indices_at, "byteLength": triangles.len(),
                "byteStride": 2, "count": 6, "mode": "TRIANGLES"}}},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    });
    // The same quad uncompressed, for comparison.
    let mut plain = le(&positions.concat(), f32::to_le_bytes);
    plain.extend(le(&indices.map(|i| i as u16), u16::to_le_bytes));
    let reference = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": plain.len(), "uri": data_uri(&plain)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 12},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    });
    (doc, reference)
}

#[test]
fn meshopt_views_decode_to_the_uncompressed_quad() {
    let (doc, reference) = meshopt_quad();
    let scene = Scene::load_gltf(&write("meshopt.gltf", &doc)).unwrap_or_else(|e| panic!("{e}"));
    let plain = Scene::load_gltf(&write("plain.gltf", &reference)).unwrap();
    assert_eq!(scene.triangles.len(), 2);
    for (t, u) in scene.triangles.iter().zip(&plain.triangles) {
        assert_eq!(t.positions, u.positions);
        for n in t.normals.expect("decoded normals") {
            assert!((n - glam::Vec3::Z).length() < 1e-6, "{n}");
        }
    }
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
}

/// A damaged file's refusal: an invalid-file error naming the file and the path.
fn refused(name: &str, doc: &Value, path: &str, words: &str) {
    let err = Scene::load_gltf(&write(name, doc)).unwrap_err();
    let message = err.to_string();
    assert!(matches!(err, SceneError::Invalid { .. }), "{message}");
    assert!(
        message.contains(name) && message.contains(path) && message.contains(words),
        "expected {path} and {words:?} in: {message}"
    );
}

#[test]
fn damaged_meshopt_views_are_refused_with_their_path() {
    let view = "bufferViews[0].extensions.EXT_meshopt_compression";
    let ext = "/bufferViews/0/extensions/EXT_meshopt_compression";
    let (doc, _) = meshopt_quad();
    // The compressed bytes cut short, or their header broken.
    let mut short = doc.clone();
    short.pointer_mut(ext).unwrap()["byteLength"] = json!(6);
    refused("damaged-meshopt.gltf", &short, view, "do not decode");
    let mut broken = doc.clone();
    let mut bytes = base64::engine::general_purpose::STANDARD
        .decode(
            doc["buffers"][0]["uri"]
                .as_str()
                .unwrap()
                .split_once(',')
                .unwrap()
                .1,
        )
        .unwrap();
    bytes[0] = 0x00;
    broken["buffers"][0]["uri"] = json!(data_uri(&bytes));
    refused("damaged-meshopt.gltf", &broken, view, "do not decode");
    // Parameters the extension does not allow.
    for (field, value, words) in [
        ("mode", json!("LINES"), "unknown variant"),
        ("byteStride", json!(6), "multiple of 4"),
        ("count", json!(1000), "decode to more"),
        ("byteOffset", json!(1 << 20), "run past"),
        ("filter", json!("QUATERNION"), "does not go with"),
    ] {
        let mut bad = doc.clone();
        bad.pointer_mut(ext).unwrap()[field] = value;
        refused("damaged-meshopt.gltf", &bad, view, words);
    }
    let mut bad = doc.clone();
    *bad.pointer_mut("/bufferViews/2/extensions/EXT_meshopt_compression/count")
        .unwrap() = json!(4);
    refused(
        "damaged-meshopt.gltf",
        &bad,
        "bufferViews[2]",
        "multiple of 3",
    );
    // A fallback buffer far beyond what can be allocated.
    let mut bomb = doc.clone();
    bomb["buffers"][1]["byteLength"] = json!(1u64 << 40);
    refused("damaged-meshopt.gltf", &bomb, "buffers", "budget");
}

/// A textured quad whose one texture is `images` (as data URIs with MIME
/// types) through `texture`.
fn textured_quad(images: &[(&str, Vec<u8>)], texture: Value, extensions: &[&str]) -> Value {
    let positions: [f32; 12] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0];
    let uvs: [f32; 8] = [0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let mut bytes = le(&positions, f32::to_le_bytes);
    bytes.extend(le(&uvs, f32::to_le_bytes));
    bytes.extend(le(&[0u16, 1, 3, 0, 3, 2], u16::to_le_bytes));
    json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": extensions,
        "buffers": [{"byteLength": bytes.len(), "uri": data_uri(&bytes)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 32},
            {"buffer": 0, "byteOffset": 80, "byteLength": 12},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
        "images": images.iter().map(|(mime, b)| json!({
            "uri": format!("data:{mime};base64,{}", base64::engine::general_purpose::STANDARD.encode(b))
        })).collect::<Vec<_>>(),
        "textures": [texture],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    })
}

/// A 4x4 image of distinct texels, encoded as `format`.
fn encoded(format: image::ImageFormat) -> (image::RgbaImage, Vec<u8>) {
    let texels = image::RgbaImage::from_fn(4, 4, |x, y| {
        image::Rgba([(x * 60) as u8, (y * 60) as u8, 200, 255])
    });
    let mut bytes = Vec::new();
    texels
        .write_to(&mut std::io::Cursor::new(&mut bytes), format)
        .unwrap();
    (texels, bytes)
}

const KTX2_HEADER: &[u8] = b"\xABKTX 20\xBB\r\n\x1A\n";
const DDS: &[u8] = b"DDS |(the rest of a DDS file)";

/// A KTX2 file's header with the given size and nothing a transcoder can read.
fn ktx2_of(width: u32, height: u32) -> Vec<u8> {
    let mut bytes = KTX2_HEADER.to_vec();
    bytes.extend([0u8; 8]); // vkFormat 0 (Basis), typeSize
    bytes.extend(width.to_le_bytes());
    bytes.extend(height.to_le_bytes());
    bytes.extend([0u8; 40]);
    bytes
}

#[test]
fn webp_textures_decode_and_dds_ones_fall_back_or_are_left_out() {
    let (texels, webp) = encoded(image::ImageFormat::WebP);
    let (_, png) = encoded(image::ImageFormat::Png);
    let packed: Vec<u32> = texels.pixels().map(|p| u32::from_le_bytes(p.0)).collect();
    // EXT_texture_webp alone, as glTF-Transform writes it (no `source`).
    let doc = textured_quad(
        &[("image/webp", webp.clone())],
        json!({"extensions": {"EXT_texture_webp": {"source": 0}}}),
        &["EXT_texture_webp"],
    );
    let scene = Scene::load_gltf(&write("webp.gltf", &doc)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.textures.len(), 1);
    assert_eq!(
        scene.textures[0].texels, packed,
        "lossless WebP decodes to its texels"
    );
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);

    // DDS with a PNG fallback: the fallback, and a word that DDS is not decoded.
    let doc = textured_quad(
        &[("image/vnd-ms.dds", DDS.to_vec()), ("image/png", png)],
        json!({"source": 1, "extensions": {"MSFT_texture_dds": {"source": 0}}}),
        &["MSFT_texture_dds"],
    );
    let scene = Scene::load_gltf(&write("dds.gltf", &doc)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.textures[0].texels, packed);
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("MSFT_texture_dds")),
        "{:?}",
        scene.warnings
    );
    // DDS alone: the texture left out, said so.
    let doc = textured_quad(
        &[("image/vnd-ms.dds", DDS.to_vec())],
        json!({"extensions": {"MSFT_texture_dds": {"source": 0}}}),
        &["MSFT_texture_dds"],
    );
    let scene = Scene::load_gltf(&write("dds-only.gltf", &doc)).unwrap_or_else(|e| panic!("{e}"));
    assert!(scene.textures.is_empty());
    assert!(
        scene.warnings.iter().any(|w| w.contains("left out")),
        "{:?}",
        scene.warnings
    );
}

#[test]
fn damaged_ktx2_images_are_refused_with_their_path() {
    let texture = json!({"extensions": {"KHR_texture_basisu": {"source": 0}}});
    // A header with nothing behind it, one cut short, one far too large.
    for (bytes, words) in [
        (ktx2_of(64, 64), "KTX2"),
        (KTX2_HEADER[..].to_vec(), "cut short"),
        (ktx2_of(1 << 20, 4), "above the limit"),
    ] {
        let doc = textured_quad(
            &[("image/ktx2", bytes)],
            texture.clone(),
            &["KHR_texture_basisu"],
        );
        refused("damaged-ktx2.gltf", &doc, "images[0]", words);
    }
    let doc = textured_quad(
        &[("image/ktx2", ktx2_of(4, 4))],
        json!({"extensions": {"KHR_texture_basisu": {"source": 7}}}),
        &["KHR_texture_basisu"],
    );
    refused(
        "damaged-ktx2.gltf",
        &doc,
        "textures[0].extensions.KHR_texture_basisu.source",
        "out of range",
    );
}

#[test]
fn damaged_webp_images_are_refused_with_their_path() {
    let (_, webp) = encoded(image::ImageFormat::WebP);
    let texture = json!({"extensions": {"EXT_texture_webp": {"source": 0}}});
    // Cut short, and its bytes past the header scrambled.
    let short = textured_quad(
        &[("image/webp", webp[..webp.len() / 2].to_vec())],
        texture.clone(),
        &["EXT_texture_webp"],
    );
    refused("damaged-webp.gltf", &short, "images[0]", "");
    let mut scrambled = webp.clone();
    for b in scrambled.iter_mut().skip(30) {
        *b ^= 0x5A;
    }
    let doc = textured_quad(
        &[("image/webp", scrambled)],
        texture.clone(),
        &["EXT_texture_webp"],
    );
    refused("damaged-webp.gltf", &doc, "images[0]", "");
    // A source out of range, and none at all.
    let doc = textured_quad(
        &[("image/webp", webp.clone())],
        json!({"extensions": {"EXT_texture_webp": {"source": 3}}}),
        &["EXT_texture_webp"],
    );
    refused(
        "damaged-webp.gltf",
        &doc,
        "textures[0].extensions.EXT_texture_webp.source",
        "out of range",
    );
    let doc = textured_quad(&[("image/webp", webp)], json!({}), &[]);
    refused("damaged-webp.gltf", &doc, "textures[0].source", "missing");
}
