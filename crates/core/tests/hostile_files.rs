//! Hostile inputs, generated here: files that name devices, and small files
//! that declare huge work. Each must be refused with an error that names
//! the file and the problem, before anything is read from the device or
//! allocated from the declared size (a refusal, never an abort or a hang).

use crate::common;

use std::path::{Path, PathBuf};

use mediancut_core::EnvMap;
use mediancut_core::lights::LightSet;
use mediancut_core::scene::Scene;
use serde_json::{Value, json};

use common::{png_chunk, png_header, scratch};

/// One triangle, its positions in an external buffer `tri.bin`.
fn triangle_gltf(dir: &Path) -> Value {
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let bytes: Vec<u8> = positions.iter().flat_map(|p| p.to_le_bytes()).collect();
    std::fs::write(dir.join("tri.bin"), &bytes).unwrap();
    json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }],
        "accessors": [{
            "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
            "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]
        }],
        "bufferViews": [{ "buffer": 0, "byteLength": 36 }],
        "buffers": [{ "uri": "tri.bin", "byteLength": 36 }]
    })
}

fn write(dir: &Path, json: &Value) -> PathBuf {
    let path = dir.join("scene.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(json).unwrap()).unwrap();
    path
}

fn refused(path: &Path, what: &str, expect: &str) {
    match Scene::load_gltf(path) {
        Ok(s) => panic!("{what}: loaded {} triangles", s.triangles.len()),
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.contains(&path.display().to_string()) && message.contains(expect),
                "{what}: {message}"
            );
            assert!(!message.contains("importer failed"), "{what}: {message}");
        }
    }
}

#[test]
fn the_generated_triangle_loads() {
    let dir = scratch("valid");
    let path = write(&dir, &triangle_gltf(&dir));
    assert_eq!(Scene::load_gltf(&path).unwrap().triangles.len(), 1);
}

#[cfg(unix)]
#[test]
fn uris_that_name_devices_are_refused_unread() {
    let dir = scratch("devices");
    // A buffer behind a link to /dev/zero.
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.bin")).unwrap();
    let mut gltf = triangle_gltf(&dir);
    gltf["buffers"][0]["uri"] = json!("zero.bin");
    refused(
        &write(&dir, &gltf),
        "buffer /dev/zero",
        "not a regular file",
    );
    // An image behind a link to /dev/urandom (read until memory ran out).
    std::os::unix::fs::symlink("/dev/urandom", dir.join("noise.png")).unwrap();
    let mut gltf = triangle_gltf(&dir);
    gltf["images"] = json!([{ "uri": "noise.png" }]);
    gltf["textures"] = json!([{ "source": 0 }]);
    gltf["materials"] = json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
    gltf["meshes"][0]["primitives"][0]["material"] = json!(0);
    refused(
        &write(&dir, &gltf),
        "image /dev/urandom",
        "not a regular file",
    );
    // A folder where a buffer should be.
    std::fs::create_dir(dir.join("folder.bin")).unwrap();
    let mut gltf = triangle_gltf(&dir);
    gltf["buffers"][0]["uri"] = json!("folder.bin");
    refused(&write(&dir, &gltf), "buffer folder", "folder");
    // The scene, the map and the light rig themselves.
    for device in ["/dev/zero", "/dev/urandom"] {
        let e = Scene::load_gltf(Path::new(device)).unwrap_err().to_string();
        assert!(
            e.contains(device) && e.contains("not a regular file"),
            "{e}"
        );
        let e = EnvMap::load(device).unwrap_err().to_string();
        assert!(
            e.contains(device) && e.contains("not a regular file"),
            "{e}"
        );
        let e = LightSet::read_json(Path::new(device))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(device) && e.contains("not a regular file"),
            "{e}"
        );
    }
}

#[test]
fn an_accessor_of_zeros_above_the_budget_is_refused() {
    // A sparse accessor with no bufferView and a count near 2^31: 25.8 GB
    // of zeros asked for by a few hundred bytes.
    let dir = scratch("sparse");
    let mut gltf = triangle_gltf(&dir);
    gltf["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "componentType": 5126, "count": 2147483000u64, "type": "VEC3" }));
    gltf["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(1);
    refused(&write(&dir, &gltf), "2^31 zeros", "budget");
}

#[test]
fn a_scene_that_places_too_many_triangles_is_refused() {
    // 6 M triangles of indices (zeros: 72 MB, within the accessor budget)
    // placed by three nodes: 18 M triangles, above the scene's budget.
    let dir = scratch("triangles");
    let mut gltf = triangle_gltf(&dir);
    gltf["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "componentType": 5125, "count": 18u64 << 20, "type": "SCALAR" }));
    gltf["meshes"][0]["primitives"][0]["indices"] = json!(1);
    gltf["nodes"] = json!([{ "mesh": 0 }, { "mesh": 0 }, { "mesh": 0 }]);
    gltf["scenes"] = json!([{ "nodes": [0, 1, 2] }]);
    refused(&write(&dir, &gltf), "18 M triangles", "budget");
}

/// The triangle with its positions also read as TEXCOORD_0 through a
/// second accessor of `accessor`'s shape (on the same bytes).
fn with_texcoords(dir: &Path, accessor: Value) -> PathBuf {
    let mut gltf = triangle_gltf(dir);
    gltf["accessors"].as_array_mut().unwrap().push(accessor);
    gltf["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(1);
    write(dir, &gltf)
}

#[test]
fn accessors_of_the_wrong_type_for_their_use_are_refused() {
    let dir = scratch("types");
    // The case: a SCALAR accessor read as TEXCOORD_0.
    let scalar = json!({ "bufferView": 0, "componentType": 5126, "count": 9, "type": "SCALAR" });
    refused(
        &with_texcoords(&dir, scalar),
        "SCALAR TEXCOORD_0",
        "TEXCOORD_0",
    );
    // Unnormalized bytes as texture coordinates.
    let bytes = json!({ "bufferView": 0, "componentType": 5121, "count": 3, "type": "VEC2" });
    refused(
        &with_texcoords(&dir, bytes),
        "UNSIGNED_BYTE TEXCOORD_0",
        "normalized",
    );
    // A VEC2 read as POSITION.
    let mut gltf = triangle_gltf(&dir);
    gltf["accessors"][0]["type"] = json!("VEC2");
    refused(&write(&dir, &gltf), "VEC2 POSITION", "POSITION");
    // Float indices.
    let mut gltf = triangle_gltf(&dir);
    gltf["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "bufferView": 0, "componentType": 5126, "count": 3, "type": "SCALAR" }));
    gltf["meshes"][0]["primitives"][0]["indices"] = json!(1);
    refused(&write(&dir, &gltf), "FLOAT indices", "indices");
    // A stride shorter than the element (it reached the importer's assert).
    let mut gltf = triangle_gltf(&dir);
    gltf["bufferViews"][0]["byteStride"] = json!(8);
    gltf["bufferViews"][0]["byteLength"] = json!(36);
    gltf["accessors"][0]["count"] = json!(2);
    refused(&write(&dir, &gltf), "stride 8 for VEC3", "whole elements");
    // An offset that splits a float.
    let mut gltf = triangle_gltf(&dir);
    gltf["accessors"][0]["byteOffset"] = json!(2);
    gltf["accessors"][0]["count"] = json!(2);
    refused(
        &write(&dir, &gltf),
        "offset 2",
        "multiple of its component size",
    );
    // And the allowed forms load: normalized u16 texture coordinates.
    let ok = json!({ "bufferView": 0, "componentType": 5123, "normalized": true, "count": 3, "type": "VEC2" });
    assert!(Scene::load_gltf(&with_texcoords(&dir, ok)).is_ok());
}

#[test]
fn buffers_of_no_bytes_are_refused() {
    let dir = scratch("empty");
    let mut gltf = triangle_gltf(&dir);
    gltf["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "uri": "tri.bin", "byteLength": 0 }));
    refused(&write(&dir, &gltf), "byteLength 0", "at least one byte");
}

#[cfg(unix)]
#[test]
fn uris_are_checked_as_the_importer_resolves_them() {
    // Percent-encoded, the URI names the file `file:zero.bin` beside the
    // scene (the importer decodes relative URIs); that file is a link to a
    // device, and must be found and refused as such.
    let dir = scratch("scheme");
    std::os::unix::fs::symlink("/dev/zero", dir.join("file:zero.bin")).unwrap();
    let mut gltf = triangle_gltf(&dir);
    gltf["buffers"][0]["uri"] = json!("file%3Azero.bin");
    refused(&write(&dir, &gltf), "file%3A", "not a regular file");
}

/// A PNG of a header claiming `side` x `side` RGBA pixels, and no pixels:
/// an empty IDAT and IEND complete the header.
fn header_only_png(side: u32) -> Vec<u8> {
    let mut png = png_header(side, side);
    png.extend(png_chunk(b"IDAT", &[]));
    png.extend(png_chunk(b"IEND", &[]));
    png
}

#[test]
fn one_image_used_by_many_materials_is_budgeted_before_decoding() {
    // A 16384x16384 image (within the side limit) named by 40 materials:
    // 1.3 GiB a packed copy each, all from a 57-byte file.
    let dir = scratch("textures");
    std::fs::write(dir.join("huge.png"), header_only_png(16384)).unwrap();
    let mut gltf = triangle_gltf(&dir);
    gltf["images"] = json!([{ "uri": "huge.png" }]);
    gltf["textures"] = json!([{ "source": 0 }]);
    gltf["materials"] = json!(
        (0..40)
            .map(|_| json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }))
            .collect::<Vec<_>>()
    );
    gltf["meshes"][0]["primitives"][0]["material"] = json!(0);
    refused(&write(&dir, &gltf), "40 uses of a 16K image", "budget");
}

/// The triangle with a sparse substitution of the vertices at `indices`
/// (u32), each moved to (2, 0, 0); the positions' bytes come first in the
/// buffer, then the indices and the values.
fn with_sparse(dir: &Path, indices: &[u32]) -> PathBuf {
    let mut gltf = triangle_gltf(dir);
    let mut bytes = std::fs::read(dir.join("tri.bin")).unwrap();
    for i in indices {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    for _ in indices {
        for v in [2.0f32, 0.0, 0.0] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(dir.join("tri.bin"), &bytes).unwrap();
    let n = indices.len();
    gltf["buffers"][0]["byteLength"] = json!(bytes.len());
    gltf["bufferViews"] = json!([
        { "buffer": 0, "byteLength": 36 },
        { "buffer": 0, "byteOffset": 36, "byteLength": 4 * n },
        { "buffer": 0, "byteOffset": 36 + 4 * n, "byteLength": 12 * n }
    ]);
    gltf["accessors"][0]["max"] = json!([2.0, 1.0, 0.0]);
    gltf["accessors"][0]["sparse"] = json!({
        "count": n,
        "indices": { "bufferView": 1, "componentType": 5125 },
        "values": { "bufferView": 2 }
    });
    write(dir, &gltf)
}

#[test]
fn sparse_indices_must_increase_and_stay_in_range() {
    // In order and in range: the substitution is applied.
    let dir = scratch("sparse-ok");
    let scene = Scene::load_gltf(&with_sparse(&dir, &[0, 2])).unwrap();
    let t = &scene.triangles[0];
    assert_eq!((t.positions[0].x, t.positions[2].x), (2.0, 2.0), "{t:?}");
    // Out of order, repeated, or past the count: refused, not a different
    // triangle.
    for (name, indices, expect) in [
        ("sparse-order", &[2u32, 1][..], "strictly increase"),
        ("sparse-repeat", &[1, 1][..], "strictly increase"),
        ("sparse-range", &[0, 3][..], "below the accessor's count"),
    ] {
        let dir = scratch(name);
        refused(&with_sparse(&dir, indices), name, expect);
    }
}

#[test]
fn a_document_of_too_many_nodes_is_refused() {
    let dir = scratch("nodes");
    let mut gltf = triangle_gltf(&dir);
    let nodes: Vec<Value> = (0..(mediancut_core::scene::validate::MAX_NODES + 1))
        .map(|_| json!({}))
        .collect();
    gltf["nodes"] = Value::Array(nodes);
    gltf["nodes"][0] = json!({ "mesh": 0 });
    refused(&write(&dir, &gltf), "a million and one nodes", "budget");
}

#[test]
fn every_budget_follows_the_memory_ceiling() {
    use mediancut_core::scene::Budgets;
    // The default ceiling gives the budgets docs/scenes.md states.
    let default = Budgets::default();
    assert_eq!(default, Budgets::for_memory(8 << 30));
    assert_eq!(default.triangles, 16 << 20);
    assert_eq!(default.texture_bytes, 4 << 30);
    assert_eq!(default.external_buffer_bytes, 4 << 30);
    assert_eq!(default.decoded_bytes, 2 << 30);
    assert_eq!(default.unbacked_accessor_bytes, 256 << 20);

    // 300 K triangles (3.6 MB of zero indices in a file): fine by
    // default, above the 131072 triangles of a 64 MiB ceiling, refused
    // there by name.
    let dir = scratch("ceiling");
    let mut gltf = triangle_gltf(&dir);
    std::fs::write(dir.join("indices.bin"), vec![0u8; 3_600_000]).unwrap();
    gltf["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "uri": "indices.bin", "byteLength": 3_600_000 }));
    gltf["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({ "buffer": 1, "byteLength": 3_600_000 }));
    gltf["accessors"].as_array_mut().unwrap().push(
        json!({ "bufferView": 1, "componentType": 5125, "count": 900_000, "type": "SCALAR" }),
    );
    gltf["meshes"][0]["primitives"][0]["indices"] = json!(1);
    let path = write(&dir, &gltf);
    Scene::load_gltf(&path).unwrap_or_else(|e| panic!("{e}"));
    let small = Budgets::for_memory(64 << 20);
    let message = Scene::load_gltf_within(&path, &small)
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("300000 triangles")
            && message.contains("above the budget of 131072 (for 64 MiB of memory: --max-memory)"),
        "{message}"
    );
}
