//! `mediancut compare` on a small synthetic setup: errors fall as lights and
//! samples grow, the reference is reused exactly when its settings match,
//! and summary.json agrees with what the saved EXRs give.

use std::path::{Path, PathBuf};
use std::process::Command;

use mediancut_core::image::Image;

fn run(dir: &Path, extra: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_mediancut"))
        .args([
            "compare",
            "--size",
            "48x36",
            "--lights",
            "2,16,128",
            "--methods",
            "median-cut,variance",
        ])
        .args(["--spp", "1,16,128"])
        .args(match extra.contains(&"--mc-spp") {
            true => &[][..],
            false => &["--mc-spp", "4"][..],
        })
        .arg("-o")
        .arg(dir)
        .args(extra)
        .output()
        .expect("run mediancut compare");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mediancut-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn rmse(a: &Image, b: &Image) -> f64 {
    let mut se = 0.0;
    for (p, r) in a.pixels().iter().zip(b.pixels()) {
        for c in 0..3 {
            se += ((p[c] - r[c]) as f64).powi(2);
        }
    }
    (se / (3 * a.pixels().len()) as f64).sqrt()
}

#[test]
fn compare_report_errors_reuse_and_consistency() {
    let dir = scratch();
    let summary = run(&dir, &["--reference-spp", "1024"]);
    assert_eq!(summary["reference"]["spp"], 1024);
    assert_eq!(summary["reference"]["reused"], false);
    let runs = summary["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2 * 3 + 3);
    let find = |mode: &str, method: Option<&str>, key: &str, value: u64| -> &serde_json::Value {
        runs.iter()
            .find(|r| {
                r["mode"] == mode
                    && (method.is_none() || r["method"] == method.unwrap())
                    && r[key] == value
            })
            .unwrap_or_else(|| panic!("no run {mode} {method:?} {key}={value}"))
    };
    // Errors fall as lights and samples grow.
    for method in ["median-cut", "variance"] {
        let e2 = find("median-cut", Some(method), "lights", 2)["rmse"]
            .as_f64()
            .unwrap();
        let e128 = find("median-cut", Some(method), "lights", 128)["rmse"]
            .as_f64()
            .unwrap();
        assert!(e128 < e2, "{method}: 128 lights {e128} vs 2 lights {e2}");
    }
    let s1 = find("environment", None, "spp", 1)["rmse"]
        .as_f64()
        .unwrap();
    let s16 = find("environment", None, "spp", 16)["rmse"]
        .as_f64()
        .unwrap();
    let s128 = find("environment", None, "spp", 128)["rmse"]
        .as_f64()
        .unwrap();
    assert!(
        s128 < s16 && s16 < s1,
        "environment errors {s1} {s16} {s128}"
    );
    // The summary's numbers are what the saved EXRs give.
    let reference =
        Image::read_exr(&dir.join(summary["reference"]["exr"].as_str().unwrap())).unwrap();
    for r in runs {
        let image = Image::read_exr(&dir.join(r["exr"].as_str().unwrap())).unwrap();
        let recomputed = rmse(&image, &reference);
        let reported = r["rmse"].as_f64().unwrap();
        assert!(
            (recomputed - reported).abs() <= 1e-9 * reported.max(1e-12),
            "{}: {recomputed} vs {reported}",
            r["id"]
        );
        for key in ["preprocess", "render", "total"] {
            assert!(r["ms"][key].as_f64().is_some());
        }
        assert!(r["rel_mse"].as_f64().unwrap() >= 0.0);
    }
    assert!(dir.join("index.html").exists() && dir.join("error-vs-time.svg").exists());
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("error-vs-time.svg") && html.contains("runs/env-16spp-48x36-error.png"));

    // Same settings: the reference and every run are reused, untouched.
    let ref_time = std::fs::metadata(dir.join("ref.exr"))
        .unwrap()
        .modified()
        .unwrap();
    let again = run(&dir, &["--reference-spp", "1024"]);
    assert_eq!(again["reference"]["reused"], true);
    assert!(
        again["runs"]
            .as_array()
            .unwrap()
            .iter()
            .all(|r| r["reused"] == true)
    );
    assert_eq!(
        std::fs::metadata(dir.join("ref.exr"))
            .unwrap()
            .modified()
            .unwrap(),
        ref_time
    );
    assert_eq!(again["runs"][0]["rmse"], summary["runs"][0]["rmse"]);

    // Other settings: the reference is rendered again.
    let changed = run(&dir, &["--reference-spp", "512"]);
    assert_eq!(changed["reference"]["reused"], false);
    assert_eq!(changed["reference"]["spp"], 512);
}

#[test]
fn object_pixel_errors_noise_floor_and_the_new_modes() {
    let dir = std::env::temp_dir().join(format!("mediancut-compare-modes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let summary = run(
        &dir,
        &[
            "--reference-spp",
            "256",
            "--strata",
            "16",
            "--lights-per-sample",
            "all,interleaved",
            "--mis",
            "--engine",
        ],
    );
    // The reference's own noise, from its two halves: positive, and below
    // every environment run's error.
    let floor = summary["reference"]["noise_rmse"].as_f64().unwrap();
    assert!(floor > 0.0);
    let reference = Image::read_exr(&dir.join("ref.exr")).unwrap();
    let runs = summary["runs"].as_array().unwrap();
    for r in runs {
        if r["mode"] == "environment" {
            assert_eq!(r["mis"], true, "{}", r["id"]);
            assert!(
                r["rmse"].as_f64().unwrap() > floor,
                "{} below the floor",
                r["id"]
            );
        }
        // The object-pixel error is the RMSE over fully covered pixels.
        let image = Image::read_exr(&dir.join(r["exr"].as_str().unwrap())).unwrap();
        let (mut se, mut n) = (0.0f64, 0usize);
        for (p, q) in image.pixels().iter().zip(reference.pixels()) {
            if q[3] >= 0.999 {
                for c in 0..3 {
                    se += ((p[c] - q[c]) as f64).powi(2);
                    n += 1;
                }
            }
        }
        let objects = r["rmse_objects"].as_f64().unwrap();
        assert!(n > 0 && ((se / n as f64).sqrt() - objects).abs() <= 1e-9 * objects.max(1e-12));
    }
    // Both lights-per-sample choices and the stratified mode are there.
    let count = |f: &dyn Fn(&serde_json::Value) -> bool| runs.iter().filter(|r| f(r)).count();
    assert_eq!(
        count(&|r| r["lights_per_sample"] == "all" && r["mode"] == "median-cut"),
        6
    );
    assert_eq!(
        count(&|r| r["lights_per_sample"] == "interleaved" && r["mode"] == "median-cut"),
        6
    );
    // Stratified at each spp, with its own default partition.
    assert_eq!(
        count(&|r| r["mode"] == "stratified" && r["method"] == "visibility"),
        3
    );
    assert_eq!(count(&|r| r["mode"] == "stratified"), 3);
    // The engine rig at each spp, its error measured like the others'.
    assert_eq!(count(&|r| r["mode"] == "engine"), 3);
    assert!(
        runs.iter()
            .filter(|r| r["mode"] == "engine")
            .all(|r| r["rmse_objects"].as_f64().unwrap() > 0.0)
    );
}

#[test]
fn matched_anti_aliasing_gives_each_light_its_own_sample() {
    let dir = std::env::temp_dir().join(format!("mediancut-compare-aa-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let summary = run(
        &dir,
        &[
            "--reference-spp",
            "64",
            "--lights-per-sample",
            "interleaved",
            "--mc-spp",
            "matched",
        ],
    );
    let runs = summary["runs"].as_array().unwrap();
    let mut seen = 0;
    for r in runs.iter().filter(|r| r["mode"] == "median-cut") {
        // One sample per light, up to the reference's samples.
        let n = r["lights"].as_u64().unwrap();
        assert_eq!(r["spp"].as_u64().unwrap(), n.min(64), "{}", r["id"]);
        seen += 1;
    }
    assert_eq!(seen, 6);
    // An unknown word is a clear error.
    let out = Command::new(env!("CARGO_BIN_EXE_mediancut"))
        .args(["compare", "--mc-spp", "lots", "-o"])
        .arg(dir.join("never"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("'matched'"));
    // With every light at every sample it would be n^2 shadow rays: refused.
    let out = Command::new(env!("CARGO_BIN_EXE_mediancut"))
        .args([
            "compare",
            "--mc-spp",
            "matched",
            "--lights-per-sample",
            "all",
            "-o",
        ])
        .arg(dir.join("never"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("interleaved"));
    assert!(!dir.join("never").exists());
}
