//! Damaged copies of real models, as a new user might give them: truncated
//! downloads, flipped bits, hand-edited indices, offsets, counts and
//! strides, node cycles, missing and short external buffers and images,
//! absurd image headers. For every one: no panic, an answer within a bound
//! (a hang guard, not a timing test), and either an error that names the
//! file or a scene — unchanged, or with a warning — for the structural
//! damage we can detect. (Flipped bits inside vertex data change the scene
//! in ways no reader can tell; for those only the first two are required.)

use crate::common;

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use common::{Pcg, assets, png_header, scratch};
use mediancut_core::scene::Scene;
use serde_json::{Value, json};

/// How long one load may take before it counts as a hang.
const HANG_GUARD: Duration = Duration::from_secs(30);

enum Outcome {
    Loaded { triangles: usize, warnings: usize },
    Failed(String),
}

fn load(path: &Path) -> Outcome {
    let (tx, rx) = mpsc::channel();
    let owned = path.to_owned();
    std::thread::spawn(move || {
        // What the command line asks first (to protect the inputs), then the load.
        let _ = mediancut_core::scene::referenced_files(&owned);
        let result = Scene::load_gltf(&owned);
        let _ = tx.send(match result {
            Ok(s) => Outcome::Loaded {
                triangles: s.triangles.len(),
                warnings: s.warnings.len(),
            },
            Err(e) => Outcome::Failed(e.to_string()),
        });
    });
    match rx.recv_timeout(HANG_GUARD) {
        Ok(outcome) => outcome,
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("{}: no answer in {HANG_GUARD:?}", path.display())
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            panic!("{}: the loader panicked", path.display())
        }
    }
}

/// Structural damage: an error naming the file (found by our checks, not
/// by the importer's last-resort guard), or the original scene, or a warning.
fn check_structural(path: &Path, what: &str, original_triangles: usize) {
    match load(path) {
        Outcome::Failed(message) => {
            assert!(
                message.contains(&path.display().to_string()),
                "{what}: the error does not name the file: {message}"
            );
            assert!(
                !message.contains("the glTF importer failed"),
                "{what}: not caught by validation: {message}"
            );
        }
        Outcome::Loaded {
            triangles,
            warnings,
        } => assert!(
            triangles == original_triangles || warnings > 0,
            "{what}: {triangles} triangles instead of {original_triangles}, and no warning"
        ),
    }
}

/// Any damage: no panic, no hang, and an error (if any) naming the file.
fn check_any(path: &Path, what: &str) {
    if let Outcome::Failed(message) = load(path) {
        assert!(
            message.contains(&path.display().to_string()),
            "{what}: the error does not name the file: {message}"
        );
    }
}

fn copy_dir(from: &Path, to: &Path) {
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}

/// The JSON and BIN chunks of a .glb.
fn split_glb(bytes: &[u8]) -> (Value, Vec<u8>) {
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let rest = &bytes[20 + json_len..];
    let bin = if rest.len() >= 8 {
        let n = u32::from_le_bytes(rest[0..4].try_into().unwrap()) as usize;
        rest[8..8 + n].to_vec()
    } else {
        Vec::new()
    };
    (json, bin)
}

fn join_glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut text = serde_json::to_vec(json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + text.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((text.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(&text);
    if !bin.is_empty() {
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(&bin);
    }
    out
}

/// Hand edits of a glTF document: (what, the edit). Each edit returns
/// false when the document has nothing it applies to.
type Edit = Box<dyn Fn(&mut Value) -> bool>;

fn set(path: &'static [&'static str], value: Value) -> Edit {
    Box::new(move |doc: &mut Value| {
        let mut at = &mut *doc;
        for key in path {
            at = match key.parse::<usize>() {
                Ok(i) => match at.get_mut(i) {
                    Some(v) => v,
                    None => return false,
                },
                Err(_) => match at.get_mut(*key) {
                    Some(v) => v,
                    None => return false,
                },
            };
        }
        *at = value.clone();
        true
    })
}

fn edits() -> Vec<(&'static str, Edit)> {
    vec![
        (
            "accessors[0].count huge",
            set(&["accessors", "0", "count"], json!(2147483647u64)),
        ),
        (
            "accessors[1].count + 1",
            Box::new(|d: &mut Value| {
                let Some(c) = d.pointer_mut("/accessors/1/count") else {
                    return false;
                };
                *c = json!(c.as_u64().unwrap() + 1);
                true
            }),
        ),
        (
            "accessors[0].byteOffset huge",
            set(&["accessors", "0", "byteOffset"], json!(1_000_000_000u64)),
        ),
        (
            "accessors[0].bufferView out of range",
            set(&["accessors", "0", "bufferView"], json!(999)),
        ),
        (
            "bufferViews[0].byteLength + 1 MB",
            Box::new(|d: &mut Value| {
                let Some(c) = d.pointer_mut("/bufferViews/0/byteLength") else {
                    return false;
                };
                *c = json!(c.as_u64().unwrap() + 1_000_000);
                true
            }),
        ),
        (
            "bufferViews[0].byteOffset huge",
            set(&["bufferViews", "0", "byteOffset"], json!(1_000_000_000u64)),
        ),
        (
            "bufferViews[0].byteStride 3",
            set(&["bufferViews", "0", "byteStride"], json!(3)),
        ),
        (
            "bufferViews[0].byteStride 1000",
            set(&["bufferViews", "0", "byteStride"], json!(1000)),
        ),
        (
            "bufferViews[0].buffer out of range",
            set(&["bufferViews", "0", "buffer"], json!(99)),
        ),
        (
            "buffers[0].byteLength x 10",
            Box::new(|d: &mut Value| {
                let Some(c) = d.pointer_mut("/buffers/0/byteLength") else {
                    return false;
                };
                *c = json!(c.as_u64().unwrap() * 10);
                true
            }),
        ),
        (
            "no buffers array",
            Box::new(|d: &mut Value| d.as_object_mut().unwrap().remove("buffers").is_some()),
        ),
        (
            "images[0].bufferView out of range",
            set(&["images", "0", "bufferView"], json!(99)),
        ),
        (
            "images[0] without mimeType",
            Box::new(|d: &mut Value| {
                d.pointer_mut("/images/0")
                    .and_then(|i| i.as_object_mut())
                    .is_some_and(|i| i.contains_key("bufferView") && i.remove("mimeType").is_some())
            }),
        ),
        (
            "textures[0].source out of range",
            set(&["textures", "0", "source"], json!(99)),
        ),
        (
            "textures[0].sampler out of range",
            set(&["textures", "0", "sampler"], json!(99)),
        ),
        (
            "material texture out of range",
            set(
                &[
                    "materials",
                    "0",
                    "pbrMetallicRoughness",
                    "baseColorTexture",
                    "index",
                ],
                json!(99),
            ),
        ),
        (
            "primitive indices out of range",
            set(&["meshes", "0", "primitives", "0", "indices"], json!(999)),
        ),
        (
            "primitive POSITION out of range",
            set(
                &["meshes", "0", "primitives", "0", "attributes", "POSITION"],
                json!(999),
            ),
        ),
        (
            "primitive material out of range",
            set(&["meshes", "0", "primitives", "0", "material"], json!(99)),
        ),
        (
            "node its own child",
            Box::new(|d: &mut Value| {
                let Some(n) = d.pointer_mut("/nodes/0") else {
                    return false;
                };
                n["children"] = json!([0]);
                true
            }),
        ),
        (
            "two nodes each other's child",
            Box::new(|d: &mut Value| {
                if d["nodes"].as_array().is_none_or(|n| n.len() < 2) {
                    return false;
                }
                d["nodes"][0]["children"] = json!([1]);
                d["nodes"][1]["children"] = json!([0]);
                true
            }),
        ),
        (
            "node with two parents",
            Box::new(|d: &mut Value| {
                let n = d["nodes"].as_array().map_or(0, |n| n.len());
                if n < 3 {
                    return false;
                }
                d["nodes"][n - 1]["children"] = json!([1]);
                d["nodes"][n - 2]["children"] = json!([1]);
                true
            }),
        ),
        (
            "node mesh out of range",
            set(&["nodes", "0", "mesh"], json!(99)),
        ),
        (
            "node camera out of range",
            set(&["nodes", "0", "camera"], json!(99)),
        ),
        (
            "scene out of range",
            Box::new(|d: &mut Value| {
                d["scene"] = json!(5);
                true
            }),
        ),
        (
            "scene root out of range",
            set(&["scenes", "0", "nodes"], json!([99])),
        ),
        (
            "camera with yfov 0",
            Box::new(|d: &mut Value| {
                if d["nodes"].as_array().is_none() {
                    return false;
                }
                d["cameras"] = json!([{ "type": "perspective", "perspective": { "yfov": 0.0, "znear": 0.1 } }]);
                d["nodes"][0]["camera"] = json!(0);
                true
            }),
        ),
    ]
}

/// A PNG header that claims an absurd size (with a valid CRC, so that only
/// the size is wrong).
fn absurd_png() -> Vec<u8> {
    png_header(1_000_000, 1_000_000)
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn a_damaged_glb_is_an_error_or_a_warning_never_a_panic_or_a_hang() {
    let original = assets().join("models/CesiumMilkTruck/CesiumMilkTruck.glb");
    let bytes = std::fs::read(&original).unwrap();
    let Outcome::Loaded { triangles, .. } = load(&original) else {
        panic!("the original does not load")
    };
    let dir = scratch("glb");
    let file = dir.join("truck.glb");
    // Truncated downloads.
    for k in 0..48 {
        let len = bytes.len() * k / 48 + k;
        std::fs::write(&file, &bytes[..len.min(bytes.len() - 1)]).unwrap();
        check_any(&file, &format!("truncated to {len} bytes"));
    }
    // Flipped bits anywhere.
    let mut rng = Pcg::new(3);
    for k in 0..120 {
        let mut damaged = bytes.clone();
        for _ in 0..1 + k % 4 {
            let i = rng.next_u32() as usize % damaged.len();
            damaged[i] ^= 1 << (rng.next_u32() % 8);
        }
        std::fs::write(&file, &damaged).unwrap();
        check_any(&file, &format!("bit flips, variant {k}"));
    }
    // Hand edits of the JSON chunk.
    let (json, bin) = split_glb(&bytes);
    let mut applied = 0;
    for (what, edit) in edits() {
        let mut doc = json.clone();
        if !edit(&mut doc) {
            continue;
        }
        applied += 1;
        std::fs::write(&file, join_glb(&doc, &bin)).unwrap();
        check_structural(&file, what, triangles);
    }
    assert!(applied >= 20, "only {applied} edits applied");
    // The BIN chunk shorter than the buffer says.
    std::fs::write(&file, join_glb(&json, &bin[..bin.len() / 2])).unwrap();
    check_structural(&file, "short BIN chunk", triangles);
    assert!(
        matches!(load(&file), Outcome::Failed(_)),
        "a short BIN chunk was accepted"
    );
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn a_damaged_gltf_with_external_files_is_an_error_or_a_warning() {
    let source = assets().join("models/BoxTextured");
    let Outcome::Loaded { triangles, .. } = load(&source.join("BoxTextured.gltf")) else {
        panic!("the original does not load")
    };
    let dir = scratch("gltf");
    copy_dir(&source, &dir);
    let file = dir.join("BoxTextured.gltf");
    let text = std::fs::read_to_string(&file).unwrap();
    let json: Value = serde_json::from_str(&text).unwrap();
    let restore = || {
        copy_dir(&source, &dir);
    };
    // Truncated JSON.
    for k in 0..32 {
        std::fs::write(&file, &text.as_bytes()[..text.len() * k / 32]).unwrap();
        check_any(&file, &format!("JSON truncated at {k}/32"));
    }
    // Hand edits.
    for (what, edit) in edits() {
        let mut doc = json.clone();
        if edit(&mut doc) {
            std::fs::write(&file, serde_json::to_string(&doc).unwrap()).unwrap();
            check_structural(&file, what, triangles);
        }
    }
    // External buffer and image: short, missing, absurd.
    let bin = dir.join("BoxTextured0.bin");
    let image = dir.join("CesiumLogoFlat.png");
    assert!(bin.exists() && image.exists(), "the model's files moved");
    type Damage<'a> = Box<dyn Fn() + 'a>;
    let cases: Vec<(&str, Damage)> = vec![
        (
            "short buffer",
            Box::new(|| {
                let b = std::fs::read(&bin).unwrap();
                std::fs::write(&bin, &b[..b.len() / 3]).unwrap();
            }),
        ),
        (
            "missing buffer",
            Box::new(|| std::fs::remove_file(&bin).unwrap()),
        ),
        (
            "truncated image",
            Box::new(|| {
                let b = std::fs::read(&image).unwrap();
                std::fs::write(&image, &b[..b.len() / 2]).unwrap();
            }),
        ),
        (
            "missing image",
            Box::new(|| std::fs::remove_file(&image).unwrap()),
        ),
        (
            "absurd image header",
            Box::new(|| std::fs::write(&image, absurd_png()).unwrap()),
        ),
    ];
    for (what, damage) in cases {
        restore();
        damage();
        check_structural(&file, what, triangles);
        assert!(
            matches!(load(&file), Outcome::Failed(_)),
            "{what} was accepted"
        );
    }
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn valid_files_are_not_refused_by_the_checks() {
    let source = assets().join("models/BoxTextured");
    let Outcome::Loaded { triangles, .. } = load(&source.join("BoxTextured.gltf")) else {
        panic!("the original does not load")
    };
    let dir = scratch("valid");
    copy_dir(&source, &dir);
    // A percent-encoded, non-ASCII image name, as Blender writes them.
    std::fs::rename(dir.join("CesiumLogoFlat.png"), dir.join("Logo é.png")).unwrap();
    let file = dir.join("BoxTextured.gltf");
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    doc["images"][0]["uri"] = json!("Logo%20%C3%A9.png");
    // A deep node chain above the model: a forest, checked in linear time.
    let nodes = doc["nodes"].as_array().unwrap().len();
    let chain = 100_000;
    let roots: Vec<Value> = doc["scenes"][0]["nodes"].as_array().unwrap().clone();
    for k in 0..chain {
        let child = if k + 1 < chain {
            json!([nodes + k + 1])
        } else {
            Value::Array(roots.clone())
        };
        doc["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!({ "children": child }));
    }
    doc["scenes"][0]["nodes"] = json!([nodes]);
    std::fs::write(&file, serde_json::to_string(&doc).unwrap()).unwrap();
    match load(&file) {
        Outcome::Loaded { triangles: t, .. } => assert_eq!(t, triangles),
        Outcome::Failed(message) => panic!("a valid file was refused: {message}"),
    }
}
