//! The shared real assets (ignored by default; CI runs them with
//! MEDIANCUT_ASSETS set): every model renders, every map cuts.

use std::path::PathBuf;
use std::process::Command;

fn assets() -> PathBuf {
    let dir = PathBuf::from(
        std::env::var_os("MEDIANCUT_ASSETS")
            .expect("MEDIANCUT_ASSETS is not set: point it at ../shared/assets"),
    );
    assert!(
        dir.join("models").is_dir(),
        "{}/models is missing",
        dir.display()
    );
    dir
}

fn models() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(assets().join("models")).unwrap() {
        let dir = entry.unwrap().path();
        for f in std::fs::read_dir(&dir).unwrap() {
            let p = f.unwrap().path();
            if matches!(p.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
                out.push(p);
            }
        }
    }
    out.sort();
    assert!(out.len() >= 4, "expected the shared models, found {out:?}");
    out
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mediancut-assets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn every_shared_model_renders_in_both_modes() {
    let out_dir = scratch();
    let map = assets().join("env/potsdamer_platz_1k.hdr");
    for model in models() {
        for mode in ["median-cut", "environment"] {
            let stem = model.file_stem().unwrap().to_string_lossy().into_owned();
            let exr = out_dir.join(format!("{stem}-{mode}.exr"));
            let out = Command::new(env!("CARGO_BIN_EXE_mediancut"))
                .args([
                    "render",
                    model.to_str().unwrap(),
                    "--env",
                    map.to_str().unwrap(),
                    "--mode",
                    mode,
                ])
                .args(["--size", "96x72", "--spp", "4", "-n", "32", "-o"])
                .arg(out_dir.join(format!("{stem}-{mode}.png")))
                .arg("--exr")
                .arg(&exr)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}: {}",
                model.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            let image = mediancut_core::image::Image::read_exr(&exr).unwrap();
            let covered = image.pixels().iter().filter(|p| p[3] > 0.0).count();
            let total = image.pixels().len();
            // The automatic framing puts the model in view: neither empty nor a wall.
            assert!(
                covered > total / 20 && covered < total,
                "{}: {covered} of {total} pixels hit",
                model.display()
            );
            let lit = image
                .pixels()
                .iter()
                .filter(|p| p[3] >= 1.0 && p[0] + p[1] + p[2] > 0.0)
                .count();
            assert!(
                lit > covered / 2,
                "{}: model mostly black ({lit} lit of {covered})",
                model.display()
            );
            assert!(
                image
                    .pixels()
                    .iter()
                    .all(|p| p.iter().all(|c| c.is_finite()))
            );
        }
    }
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn box_textured_shows_its_texture() {
    // The texture (a logo on a light background) makes albedo vary across
    // each face; clay mode makes it constant.
    let model = assets().join("models/BoxTextured/BoxTextured.gltf");
    let dir = scratch();
    let spread = |clay: bool| {
        let exr = dir.join(format!("box-{clay}.exr"));
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_mediancut"));
        cmd.args([
            "render",
            model.to_str().unwrap(),
            "--size",
            "64x64",
            "--spp",
            "4",
            "-n",
            "4",
            "-o",
        ])
        .arg(dir.join("box.png"))
        .arg("--exr")
        .arg(&exr);
        if clay {
            cmd.arg("--clay");
        }
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let image = mediancut_core::image::Image::read_exr(&exr).unwrap();
        // Colour variation: spread of (R - B) over covered pixels.
        let d: Vec<f32> = image
            .pixels()
            .iter()
            .filter(|p| p[3] >= 1.0)
            .map(|p| p[0] - p[2])
            .collect();
        let mean = d.iter().sum::<f32>() / d.len() as f32;
        (d.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / d.len() as f32).sqrt()
    };
    let textured = spread(false);
    let clay = spread(true);
    assert!(
        textured > 5.0 * clay.max(1e-4),
        "textured {textured} vs clay {clay}"
    );
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn every_shared_map_cuts_from_the_command_line() {
    let dir = scratch();
    for entry in std::fs::read_dir(assets().join("env")).unwrap() {
        let map = entry.unwrap().path();
        if !matches!(
            map.extension().and_then(|e| e.to_str()),
            Some("exr" | "hdr")
        ) {
            continue;
        }
        let out = Command::new(env!("CARGO_BIN_EXE_mediancut"))
            .args(["lights", map.to_str().unwrap(), "-n", "256", "-o"])
            .arg(dir.join("lights.json"))
            .arg("--preview")
            .arg(dir.join("regions.png"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}: {}",
            map.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
