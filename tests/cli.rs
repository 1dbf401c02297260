//! The command line end to end: what it writes, and how it fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mediancut(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mediancut"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run mediancut")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mediancut-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn lights_on_the_built_in_sky_writes_json_and_figure() {
    let dir = scratch("lights");
    let out = mediancut(
        &dir,
        &["lights", "--gltf", "rig.gltf", "--stats", "stats.json"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("lights.json")).unwrap()).unwrap();
    assert_eq!(json["method"], "median-cut");
    assert_eq!(json["placement"], "centroid");
    assert_eq!(json["map"]["width"], 1024);
    assert_eq!(json["map"]["height"], 512);
    let lights = json["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 64);
    let mut total = [0.0f64; 3];
    for l in lights {
        let d: Vec<f64> = l["direction"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!((d.iter().map(|c| c * c).sum::<f64>() - 1.0).abs() < 1e-9);
        for c in 0..3 {
            total[c] += l["irradiance"][c].as_f64().unwrap();
        }
        for k in ["x0", "y0", "x1", "y1"] {
            assert!(l["region"][k].is_u64());
        }
        assert!(l["uv"][0].is_f64() && l["uv"][1].is_f64());
    }
    for c in 0..3 {
        let integral = json["map"]["integral"][c].as_f64().unwrap();
        assert!((total[c] / integral - 1.0).abs() < 1e-9);
    }
    let figure = image::open(dir.join("regions.png")).unwrap();
    assert_eq!((figure.width(), figure.height()), (1024, 512));
    // The glTF rig: one KHR_lights_punctual directional light per node, the
    // node's -Z (the light's travel) pointing away from the light.
    let rig: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("rig.gltf")).unwrap()).unwrap();
    let gl_lights = rig["extensions"]["KHR_lights_punctual"]["lights"]
        .as_array()
        .unwrap();
    assert_eq!(gl_lights.len(), 64);
    for (node, light) in rig["nodes"].as_array().unwrap().iter().zip(lights) {
        let q: Vec<f32> = node["rotation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() as f32)
            .collect();
        let travel = glam::Quat::from_xyzw(q[0], q[1], q[2], q[3]) * glam::Vec3::NEG_Z;
        let toward = glam::Vec3::new(
            light["direction"][0].as_f64().unwrap() as f32,
            light["direction"][1].as_f64().unwrap() as f32,
            light["direction"][2].as_f64().unwrap() as f32,
        );
        assert!((travel + toward).length() < 1e-4, "{travel} vs {toward}");
    }
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("stats.json")).unwrap()).unwrap();
    assert!(stats["ms"]["median_cut"].as_f64().unwrap() > 0.0);
    assert!(String::from_utf8_lossy(&out.stdout).contains("64 lights"));
}

#[test]
fn bad_maps_fail_clearly_and_inputs_are_never_overwritten() {
    let dir = scratch("bad");
    let out = mediancut(&dir, &["lights", "missing.hdr"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("missing.hdr"), "{}", stderr(&out));

    std::fs::write(dir.join("garbage.exr"), b"\x76\x2f\x31\x01garbage garbage").unwrap();
    let out = mediancut(&dir, &["lights", "garbage.exr"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("garbage.exr") && !err.contains("panicked"),
        "{err}"
    );

    // Asking to write the lights over the map is refused; the map survives.
    std::fs::write(dir.join("map.hdr"), b"#?RADIANCE\n").unwrap();
    let before = std::fs::read(dir.join("map.hdr")).unwrap();
    let out = mediancut(&dir, &["lights", "map.hdr", "-o", "map.hdr"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("refusing to overwrite"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read(dir.join("map.hdr")).unwrap(), before);

    let out = mediancut(&dir, &["lights", "-n", "0"]);
    assert!(
        !out.status.success() && stderr(&out).contains("at least 1"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn render_writes_png_exr_and_stats() {
    let dir = scratch("render");
    let out = mediancut(
        &dir,
        &[
            "render",
            "--size",
            "64x48",
            "--spp",
            "2",
            "-n",
            "16",
            "-o",
            "out.png",
            "--exr",
            "out.exr",
            "--stats",
            "stats.json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let png = image::open(dir.join("out.png")).unwrap();
    assert_eq!((png.width(), png.height()), (64, 48));
    let exr = mediancut_core::image::Image::read_exr(&dir.join("out.exr")).unwrap();
    assert_eq!((exr.width(), exr.height()), (64, 48));
    // Alpha: 1 on the ground in front, 0 in the sky at the top.
    assert_eq!(exr.pixel(32, 47)[3], 1.0);
    assert_eq!(exr.pixel(32, 0)[3], 0.0);
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("stats.json")).unwrap()).unwrap();
    for key in [
        "adapter",
        "mode",
        "lights",
        "spp",
        "width",
        "height",
        "triangles",
    ] {
        assert!(!stats[key].is_null(), "stats.{key} missing");
    }
    assert_eq!(stats["mode"], "median-cut");
    assert_eq!(stats["lights"], 16);
    // --tracer auto keeps the BVH on a CPU adapter (docs/performance.md);
    // a GPU with ray queries gets them.
    let tracer = stats["tracer"].as_str().unwrap();
    if stats["adapter"].as_str().unwrap().contains("llvmpipe") {
        assert_eq!(tracer, "bvh");
    } else {
        assert!(tracer == "bvh" || tracer == "ray-query", "{tracer}");
    }
    // The built-in sky's GPU memory: RGBA f32 texels, tables per texel.
    let gpu = &stats["map_gpu"];
    let texels = gpu["width"].as_u64().unwrap() * gpu["height"].as_u64().unwrap();
    assert_eq!(gpu["sampling_cell"], 1);
    assert_eq!(gpu["texture_bytes"].as_u64().unwrap(), 16 * texels);
    assert!(gpu["table_bytes"].as_u64().unwrap() >= 8 * texels);
    assert!(stats["ms"]["upload_map"].as_f64().is_some());
    for key in ["eye", "target", "up", "yfov_deg"] {
        assert!(
            !stats["camera"][key].is_null(),
            "stats.camera.{key} missing"
        );
    }
    for key in [
        "load_scene",
        "load_map",
        "bvh",
        "median_cut",
        "render",
        "total",
    ] {
        assert!(
            stats["ms"][key].as_f64().is_some(),
            "stats.ms.{key} missing"
        );
    }
    assert_eq!(stats["rays"]["primary"], 64 * 48 * 2);
    assert!(stats["rays"]["shadow"].as_u64().unwrap() > 0);
}

#[test]
fn the_ray_query_tracer_renders_what_the_bvh_does() {
    // Needs a driver with ray queries, as CI installs (docs/install.md).
    let ctx = mediancut_gpu::GpuContext::new_preferring_cpu().unwrap_or_else(|e| panic!("{e}"));
    if !mediancut_gpu::device::ray_queries_for_tests(&ctx, "render --tracer ray-query") {
        return;
    }
    drop(ctx);
    let dir = scratch("render-tracers");
    let mut means = Vec::new();
    for tracer in ["bvh", "ray-query"] {
        let (png, exr, stats) = (
            format!("{tracer}.png"),
            format!("{tracer}.exr"),
            format!("{tracer}.json"),
        );
        let out = mediancut(
            &dir,
            &[
                "render", "--size", "48x36", "--spp", "2", "--tracer", tracer, "-o", &png, "--exr",
                &exr, "--stats", &stats,
            ],
        );
        assert!(out.status.success(), "{tracer}: {}", stderr(&out));
        let stats: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join(&stats)).unwrap()).unwrap();
        assert_eq!(stats["tracer"], tracer);
        let image = mediancut_core::image::Image::read_exr(&dir.join(&exr)).unwrap();
        let sum: f64 = image.pixels().iter().map(|p| p[1] as f64).sum();
        means.push(sum / image.pixels().len() as f64);
    }
    assert!(
        means[0] > 0.0 && (means[0] - means[1]).abs() <= 1e-3 * means[0],
        "{means:?}"
    );
}

#[test]
fn specular_from_the_map_is_a_median_cut_option() {
    let dir = scratch("render-specular");
    let out = mediancut(
        &dir,
        &[
            "render",
            "--size",
            "32x24",
            "--spp",
            "2",
            "--specular",
            "environment",
            "-o",
            "a.png",
            "--stats",
            "a.json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("a.json")).unwrap()).unwrap();
    assert_eq!(stats["specular"], "environment");
    // The other lightings already sample the map's specular light.
    let out = mediancut(
        &dir,
        &[
            "render",
            "--mode",
            "environment",
            "--specular",
            "environment",
            "--size",
            "8x8",
            "-o",
            "b.png",
        ],
    );
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("--specular environment"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.join("b.png").exists());
}

/// Stratified mode cuts its regions for its estimator unless told:
/// `--method visibility`; median cut keeps median cut's; a --method given
/// is what both take.
#[test]
fn render_takes_each_modes_own_partition_unless_told() {
    let dir = scratch("render-method");
    let method = |args: &[&str]| {
        let mut all = vec![
            "render", "--size", "32x24", "--spp", "1", "-n", "8", "--stats", "s.json",
        ];
        all.extend_from_slice(args);
        let out = mediancut(&dir, &all);
        assert!(out.status.success(), "{}", stderr(&out));
        let stats: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("s.json")).unwrap()).unwrap();
        stats["method"].as_str().unwrap().to_string()
    };
    assert_eq!(method(&["--mode", "stratified"]), "visibility");
    assert_eq!(method(&["--mode", "median-cut"]), "median-cut");
    assert_eq!(
        method(&["--mode", "stratified", "--method", "median-cut"]),
        "median-cut"
    );
    assert_eq!(
        method(&["--mode", "median-cut", "--method", "strata"]),
        "strata"
    );
}

#[test]
fn render_errors_are_clear() {
    let dir = scratch("render-bad");
    std::fs::write(dir.join("broken.gltf"), b"{ not json").unwrap();
    let out = mediancut(&dir, &["render", "broken.gltf", "--size", "8x8"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("broken.gltf") && !err.contains("panicked"),
        "{err}"
    );
    // Draco and friends are refused by name.
    std::fs::write(
        dir.join("draco.gltf"),
        br#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"]}"#,
    )
    .unwrap();
    let out = mediancut(&dir, &["render", "draco.gltf", "--size", "8x8"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("KHR_draco_mesh_compression"),
        "{}",
        stderr(&out)
    );
    let out = mediancut(&dir, &["render", "--size", "0x8"]);
    assert!(!out.status.success());
    // --max-memory: a size, at least 1 MiB, and a scene above its budgets refused.
    for bad in ["lots", "12Q", "512K", "0"] {
        let out = mediancut(&dir, &["render", "--max-memory", bad, "--size", "8x8"]);
        assert!(
            !out.status.success() && stderr(&out).contains("--max-memory"),
            "{bad}: {}",
            stderr(&out)
        );
    }
    let mut big = String::from(
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"#,
    );
    big.push_str(r#""accessors":[{"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},{"componentType":5125,"count":900000,"type":"SCALAR"}]}"#);
    std::fs::write(dir.join("big.gltf"), big).unwrap();
    let out = mediancut(
        &dir,
        &[
            "render",
            "big.gltf",
            "--max-memory",
            "64M",
            "--size",
            "8x8",
            "-o",
            "big.png",
        ],
    );
    let err = stderr(&out);
    assert!(
        !out.status.success() && err.contains("big.gltf") && err.contains("64 MiB of memory"),
        "{err}"
    );
    assert!(!dir.join("big.png").exists());
    let out = mediancut(&dir, &["render", "--camera", "3", "--size", "8x8"]);
    assert!(
        !out.status.success() && stderr(&out).contains("camera 3"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn no_vulkan_adapter_says_what_to_install() {
    // Restricting wgpu to a backend this build does not have leaves no adapter.
    let dir = scratch("no-adapter");
    let out = Command::new(env!("CARGO_BIN_EXE_mediancut"))
        .args(["render", "--size", "8x8"])
        .env("WGPU_BACKEND", "metal")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("mesa-vulkan-drivers") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!dir.join("render.png").exists());
}

#[test]
fn no_output_overwrites_an_input_or_another_output() {
    let dir = scratch("overwrite");
    std::fs::write(dir.join("map.hdr"), b"#?RADIANCE\n").unwrap();
    let before = std::fs::read(dir.join("map.hdr")).unwrap();
    // --stats over the map.
    let out = mediancut(&dir, &["lights", "map.hdr", "--stats", "map.hdr"]);
    assert!(
        !out.status.success() && stderr(&out).contains("refusing to overwrite"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read(dir.join("map.hdr")).unwrap(), before);
    // Two outputs on one path.
    let out = mediancut(&dir, &["lights", "-o", "same.json", "--gltf", "same.json"]);
    assert!(
        !out.status.success() && stderr(&out).contains("two outputs"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.join("same.json").exists());
    // A file the scene refers to: its buffer.
    let doc = r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data.bin"}]}"#;
    std::fs::write(dir.join("scene.gltf"), doc).unwrap();
    std::fs::write(dir.join("data.bin"), b"abcd").unwrap();
    let out = mediancut(
        &dir,
        &[
            "render",
            "scene.gltf",
            "--size",
            "8x8",
            "--stats",
            "data.bin",
        ],
    );
    assert!(
        !out.status.success() && stderr(&out).contains("refusing to overwrite"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read(dir.join("data.bin")).unwrap(), b"abcd");
    // A missing referenced file is named.
    std::fs::remove_file(dir.join("data.bin")).unwrap();
    let out = mediancut(&dir, &["render", "scene.gltf", "--size", "8x8"]);
    assert!(
        !out.status.success() && stderr(&out).contains("data.bin"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn outputs_are_checked_before_the_work_and_written_as_named() {
    let dir = scratch("outputs");
    // Each fails at once, with nothing written.
    for (args, expect) in [
        (&["render", "-o", "missing/dir/x.png"][..], "does not exist"),
        (
            &["render", "--stats", "missing/s.json"][..],
            "does not exist",
        ),
        (
            &["render", "--exposure", "nan"][..],
            "--exposure must be a finite",
        ),
        (&["render", "-o", "out.bmp"][..], ".png or .jpg"),
        (&["render", "-o", "."][..], "is a folder"),
        (&["lights", "--preview", "regions.tiff"][..], ".png or .jpg"),
        (
            &["lights", "--exposure", "inf"][..],
            "--exposure must be a finite",
        ),
    ] {
        let out = mediancut(&dir, args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let message = stderr(&out);
        assert!(message.contains(expect), "{args:?}: {message}");
        assert!(!message.contains("panicked"), "{args:?}: {message}");
    }
    let written: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(written.is_empty(), "files were written: {written:?}");
    // A .jpg output is a JPEG.
    let out = mediancut(
        &dir,
        &["render", "--size", "32x24", "--spp", "1", "-o", "r.jpg"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(dir.join("r.jpg")).unwrap();
    assert_eq!(&bytes[..3], &[0xff, 0xd8, 0xff], "not a JPEG");
    let image = image::load_from_memory(&bytes).unwrap();
    assert_eq!((image.width(), image.height()), (32, 24));
}

#[test]
fn the_viewer_without_a_display_says_to_render_instead() {
    let dir = scratch("nodisplay");
    let out = Command::new(env!("CARGO_BIN_EXE_mediancut"))
        .arg("view")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(&dir)
        .output()
        .expect("run mediancut view");
    assert!(!out.status.success());
    let message = stderr(&out);
    assert!(
        message.contains("no display") && message.contains("mediancut render"),
        "{message}"
    );
}

#[test]
fn split_sun_writes_lights_and_a_residual_that_add_up_to_the_map() {
    let dir = scratch("split");
    let out = mediancut(
        &dir,
        &[
            "lights",
            "--split-sun",
            "--residual",
            "rest.exr",
            "--no-preview",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("lights.json")).unwrap()).unwrap();
    let rest = mediancut_core::image::Image::read_exr(&dir.join("rest.exr")).unwrap();
    let (w, h) = (rest.width(), rest.height());
    let mut total = [0.0f64; 3];
    for y in 0..h {
        let omega = mediancut_core::envmap::row_solid_angle(w, h, y);
        for x in 0..w {
            let p = rest.pixel(x, y);
            for c in 0..3 {
                total[c] += p[c] as f64 * omega;
            }
        }
    }
    for l in json["lights"].as_array().unwrap() {
        for c in 0..3 {
            total[c] += l["irradiance"][c].as_f64().unwrap();
        }
    }
    for c in 0..3 {
        let map = json["map"]["integral"][c].as_f64().unwrap();
        assert!(
            (total[c] / map - 1.0).abs() < 1e-5,
            "channel {c}: {} vs {map}",
            total[c]
        );
    }
}

#[test]
fn lights_sun_writes_one_sun_and_the_ambient_of_the_rest() {
    // The built-in sky has a sun: one light, the same as `sun`, residual
    // plus sun the map, and the SH9 of the residual and of the whole map
    // (whose constant terms differ by the sun's irradiance times Y0).
    let dir = scratch("sun-rig");
    let out = mediancut(
        &dir,
        &[
            "lights",
            "--sun",
            "--residual",
            "ambient.exr",
            "--no-preview",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("sun toward"));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("lights.json")).unwrap()).unwrap();
    let lights = json["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 1);
    let sun = &json["sun"];
    assert_eq!(sun["direction"], lights[0]["direction"]);
    assert_eq!(sun["irradiance"], lights[0]["irradiance"]);
    assert!(sun["angle_deg"].as_f64().unwrap() > 0.0);
    let ambient = &json["ambient"];
    assert_eq!(ambient["residual"], "ambient.exr");
    let rest = mediancut_core::image::Image::read_exr(&dir.join("ambient.exr")).unwrap();
    let (w, h) = (rest.width(), rest.height());
    let mut total = [0.0f64; 3];
    for y in 0..h {
        let omega = mediancut_core::envmap::row_solid_angle(w, h, y);
        for x in 0..w {
            let p = rest.pixel(x, y);
            for c in 0..3 {
                total[c] += p[c] as f64 * omega;
            }
        }
    }
    let y0 = 0.5 / std::f64::consts::PI.sqrt();
    for c in 0..3 {
        let e = sun["irradiance"][c].as_f64().unwrap();
        let map = json["map"]["integral"][c].as_f64().unwrap();
        assert!(((total[c] + e) / map - 1.0).abs() < 1e-6, "channel {c}");
        let l0 = ambient["sh9_radiance"][0][c].as_f64().unwrap();
        let whole = ambient["map_sh9_radiance"][0][c].as_f64().unwrap();
        assert!(
            (l0 - y0 * total[c]).abs() < 1e-6 * whole,
            "channel {c}: L0 {l0}"
        );
        assert!(
            (whole - l0 - y0 * e).abs() < 1e-6 * whole,
            "channel {c}: whole L0 {whole}"
        );
        let e0 = ambient["sh9_irradiance"][0][c].as_f64().unwrap();
        assert!((e0 - std::f64::consts::PI * l0).abs() < 1e-9 * e0);
    }
    // A uniform map has no sun: null, and no light.
    let flat = dir.join("flat.hdr");
    write_flat_hdr(&flat);
    let out = mediancut(
        &dir,
        &[
            "lights",
            "--sun",
            "flat.hdr",
            "-o",
            "flat.json",
            "--no-preview",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("no sun:"));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("flat.json")).unwrap()).unwrap();
    assert!(json["sun"].is_null() && json["lights"].as_array().unwrap().is_empty());
    // A map too small to look in is refused, naming it, and nothing is written.
    let tiny = dir.join("tiny.hdr");
    write_hdr(&tiny, 16, 8);
    let out = mediancut(
        &dir,
        &[
            "lights",
            "--sun",
            "tiny.hdr",
            "-o",
            "tiny.json",
            "--residual",
            "tiny.exr",
            "--no-preview",
        ],
    );
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("tiny.hdr") && err.contains("too small"),
        "{err}"
    );
    assert!(!dir.join("tiny.json").exists() && !dir.join("tiny.exr").exists());
}

/// A Radiance .hdr of `w x h` texels of radiance 1, flat RGBE.
fn write_hdr(path: &Path, w: u32, h: u32) {
    let mut bytes = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n").into_bytes();
    for _ in 0..w * h {
        bytes.extend_from_slice(&[128, 128, 128, 129]);
    }
    std::fs::write(path, bytes).unwrap();
}

fn write_flat_hdr(path: &Path) {
    write_hdr(path, 128, 64);
}

#[test]
fn render_mode_engine_draws_the_engine_rig() {
    let dir = scratch("engine-mode");
    let out = mediancut(
        &dir,
        &[
            "render",
            "--mode",
            "engine",
            "--size",
            "64x48",
            "--spp",
            "4",
            "--cube-size",
            "16",
            "-o",
            "engine.png",
            "--stats",
            "stats.json",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("engine rig: sun toward"), "{stdout}");
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("stats.json")).unwrap()).unwrap();
    assert_eq!(stats["mode"], "engine");
    // One shadow ray a sample at most: the sun's.
    assert!(stats["rays"]["shadow"].as_u64().unwrap() <= 64 * 48 * 4);
    assert!(dir.join("engine.png").is_file());
    // A cube size that is no power of two is refused, and nothing written.
    let out = mediancut(
        &dir,
        &[
            "render",
            "--mode",
            "engine",
            "--size",
            "64x48",
            "--cube-size",
            "48",
            "-o",
            "bad.png",
        ],
    );
    assert!(!out.status.success());
    assert!(stderr(&out).contains("power of two"), "{}", stderr(&out));
    assert!(!dir.join("bad.png").exists());
}

#[test]
fn lights_sun_gltf_carries_the_cube_map_and_the_sh() {
    // The engine rig as glTF: the sun a KHR_lights_punctual light, the
    // ambient an EXT_lights_image_based light whose cube map (prefiltered
    // on the GPU) is one RGBD PNG a face a mip beside the file. (CI also
    // runs the Khronos validator on it: scripts/validate-gltf.mjs.)
    let dir = scratch("sun-gltf");
    let out = mediancut(
        &dir,
        &[
            "lights",
            "--sun",
            "--gltf",
            "rig.gltf",
            "--cube-size",
            "16",
            "--no-preview",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let gltf: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("rig.gltf")).unwrap()).unwrap();
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("lights.json")).unwrap()).unwrap();
    assert_eq!(
        gltf["extensions"]["KHR_lights_punctual"]["lights"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    let ibl = &gltf["extensions"]["EXT_lights_image_based"]["lights"][0];
    assert_eq!(ibl["specularImageSize"], 16);
    let mips = ibl["specularImages"].as_array().unwrap();
    assert_eq!(mips.len(), 4, "faces of 16, 8, 4 and 2");
    let images = gltf["images"].as_array().unwrap();
    assert_eq!(images.len(), 4 * 6);
    for (m, mip) in mips.iter().enumerate() {
        for index in mip.as_array().unwrap() {
            let uri = images[index.as_u64().unwrap() as usize]["uri"]
                .as_str()
                .unwrap();
            let image = image::open(dir.join(uri)).unwrap();
            assert_eq!(image.width(), 16 >> m, "{uri}");
        }
    }
    assert_eq!(
        gltf["scenes"][0]["extensions"]["EXT_lights_image_based"]["light"],
        0
    );
    // Without a rotation the map's frame is the world's: the coefficients
    // are lights.json's, divided as the intensity is multiplied.
    let intensity = ibl["intensity"].as_f64().unwrap();
    for i in 0..9 {
        for c in 0..3 {
            let ours = json["ambient"]["sh9_irradiance"][i][c].as_f64().unwrap();
            let theirs = ibl["irradianceCoefficients"][i][c].as_f64().unwrap() * intensity;
            assert!(
                (ours - theirs).abs() <= 1e-9 * ours.abs().max(1e-6),
                "E_{i}[{c}]"
            );
        }
    }
}

/// A full disk: outputs are written under a temporary name and renamed, so
/// a render onto a 64 KiB tmpfs fails with an error naming the file, leaves
/// no partial file, and the file it would have replaced is unchanged. It
/// needs root, to mount the tmpfs (CI runs as root and sets
/// MEDIANCUT_REQUIRE_TMPFS=1, so that it cannot skip there).
#[test]
fn a_full_disk_leaves_no_partial_output_and_the_old_file_intact() {
    let dir = scratch("full-disk");
    let disk = dir.join("disk");
    std::fs::create_dir_all(&disk).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&disk)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        assert!(
            std::env::var_os("MEDIANCUT_REQUIRE_TMPFS").is_none(),
            "MEDIANCUT_REQUIRE_TMPFS is set but a tmpfs could not be mounted (not root?)"
        );
        println!("SKIPPED: mounting a small tmpfs needs root");
        return;
    }
    struct Unmount(PathBuf);
    impl Drop for Unmount {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(&self.0).status();
        }
    }
    let _unmount = Unmount(disk.clone());
    let old = b"the render that was here before";
    std::fs::write(disk.join("render.png"), old).unwrap();
    let out = mediancut(&disk, &["render", "--size", "800x600", "--spp", "1"]);
    let message = stderr(&out);
    assert!(!out.status.success(), "{message}");
    assert!(
        message.contains("render.png") && message.contains("No space left"),
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");
    assert_eq!(std::fs::read(disk.join("render.png")).unwrap(), old);
    let left: Vec<String> = std::fs::read_dir(&disk)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["render.png"], "partial files left behind");
}
