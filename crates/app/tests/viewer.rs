//! The viewer under egui_kittest with the wgpu renderer (lavapipe in CI):
//! the toggle, the light count, errors shown in the app, and a snapshot.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use mediancut_app::viewer::{ViewerApp, ViewerOptions, wgpu_setup};
use mediancut_core::partition::Method;
use mediancut_gpu::Mode;

/// The snapshot tolerance, in one place (egui_kittest's YIQ distance per
/// pixel, and how many pixels may exceed it).
const SNAPSHOT_THRESHOLD: f32 = 2.0;
const SNAPSHOT_FAILED_PIXELS: usize = 400;

fn harness(size: (u32, u32)) -> Harness<'static, ViewerApp> {
    let options = ViewerOptions {
        prefer_cpu: true,
        size: Some(size),
        ..Default::default()
    };
    Harness::builder()
        .with_size(eframe::egui::vec2(1100.0, 720.0))
        .wgpu_setup(wgpu_setup(None, true))
        .build_eframe(move |cc| ViewerApp::new(cc, &options).unwrap())
}

/// Run frames until the frame has `samples` samples (or give up).
fn run_until_samples(h: &mut Harness<'_, ViewerApp>, samples: u32) {
    for _ in 0..400 {
        if h.state().samples() >= samples {
            return;
        }
        h.step();
    }
    panic!(
        "no {samples} samples after 400 frames (have {})",
        h.state().samples()
    );
}

fn frame_pixels(h: &mut Harness<'_, ViewerApp>) -> Vec<u8> {
    h.render().expect("render the window").into_raw()
}

#[test]
fn toggle_light_count_and_errors() {
    let mut h = harness((160, 120));
    assert_eq!(h.state().lighting.mode, Mode::Environment);
    run_until_samples(&mut h, 8);
    let environment = frame_pixels(&mut h);

    // The toggle switches the lighting; the image changes.
    h.get_by_label("Median cut").click();
    h.step();
    assert_eq!(h.state().lighting.mode, Mode::MedianCut);
    assert!(h.state().samples() <= 1, "accumulation restarts on toggle");
    run_until_samples(&mut h, 2);
    let median_cut = frame_pixels(&mut h);
    let changed = environment
        .iter()
        .zip(&median_cut)
        .filter(|(a, b)| a.abs_diff(**b) > 8)
        .count();
    assert!(
        changed > 1000,
        "only {changed} bytes changed when the lighting toggled"
    );
    // The status line says so.
    h.get_by_label_contains("Median cut: 64 lights");

    // The light-count slider sets 2^k lights.
    h.get_by_role_and_label(eframe::egui::accesskit::Role::Slider, "lights 2^k")
        .set_value_accesskit(4.0);
    h.step();
    assert_eq!(h.state().lighting.light_count, 16);
    assert_eq!(h.state().lighting.lights.lights.len(), 16);
    h.get_by_label("x2").click();
    h.step();
    assert_eq!(h.state().lighting.lights.lights.len(), 32);
    // Stratified lighting's regions: as many, cut for its estimator.
    let strata = &h.state().lighting.strata;
    assert_eq!(strata.lights.len(), 32);
    assert_eq!(strata.method, Method::Visibility);
    assert_eq!(h.state().lighting.lights.method, Method::MedianCut);
    // Stratified lighting renders with them (its lane takes them with its
    // frame); the map panel shows the regions of the lighting shown. The
    // rest of the test runs in stratified mode.
    h.step();
    h.get_by_label_contains("32 regions (median-cut)");
    h.state_mut().set_mode(Mode::Stratified);
    run_until_samples(&mut h, 1);
    h.step();
    h.get_by_label_contains("Stratified: 32 regions");
    h.get_by_label_contains("32 stratified regions (visibility)");
    assert!(
        h.state().panels.error.is_none(),
        "{:?}",
        h.state().panels.error
    );

    // An unreadable file: the error is shown, and the app keeps rendering.
    let bad = std::env::temp_dir().join(format!("mediancut-viewer-bad-{}.exr", std::process::id()));
    std::fs::write(&bad, b"definitely not an image").unwrap();
    h.state_mut().open(&bad);
    h.step();
    let error = h.state().panels.error.clone().expect("the error is kept");
    assert!(error.contains("mediancut-viewer-bad"), "{error}");
    h.get_by_label_contains("error:");
    let before = h.state().samples();
    run_until_samples(&mut h, before + 1);
    assert_eq!(
        h.state().inputs.map.name,
        "built-in sky",
        "the map it had is kept"
    );
}

#[test]
fn snapshot_of_the_window_in_median_cut_mode() {
    let mut h = harness((160, 120));
    h.state_mut().toggle_mode();
    // Exactly 4 samples, whatever the frame budget did: deterministic pixels.
    h.state_mut().pace.stop_at = Some(4);
    run_until_samples(&mut h, 4);
    for _ in 0..3 {
        h.step();
    }
    assert_eq!(h.state().samples(), 4);
    // Hide what changes from run to run.
    h.state_mut().pace.show_timings = false;
    h.step();
    let options = egui_kittest::SnapshotOptions::default()
        .threshold(SNAPSHOT_THRESHOLD)
        .max_failed_pixels(SNAPSHOT_FAILED_PIXELS);
    h.snapshot_options("viewer_median_cut", &options);
}

#[test]
fn the_split_view_renders_both_lightings() {
    let mut h = harness((160, 120));
    run_until_samples(&mut h, 2);
    let single = frame_pixels(&mut h);
    h.get_by_label("A/B split (drag the divider)").click();
    h.step();
    assert!(h.state().split_enabled());
    for _ in 0..400 {
        if h.state().samples() >= 2 && h.state().split_samples().unwrap_or(0) >= 2 {
            break;
        }
        h.step();
    }
    assert!(
        h.state().split_samples().unwrap() >= 2,
        "the right-hand lighting never accumulated"
    );
    let split = frame_pixels(&mut h);
    let changed = single
        .iter()
        .zip(&split)
        .filter(|(a, b)| a.abs_diff(**b) > 8)
        .count();
    assert!(
        changed > 1000,
        "only {changed} bytes changed with the split on"
    );
    // The difference view turns the median cut side into a heat map.
    h.get_by_label("difference (median cut vs environment)")
        .click();
    h.step();
    h.step();
    assert!(h.state().difference_enabled());
    let difference = frame_pixels(&mut h);
    let changed = split
        .iter()
        .zip(&difference)
        .filter(|(a, b)| a.abs_diff(**b) > 8)
        .count();
    assert!(
        changed > 1000,
        "only {changed} bytes changed with the difference view on"
    );
    h.get_by_label("A/B split (drag the divider)").click();
    h.step();
    assert!(!h.state().split_enabled());
}

/// A file dropped on the window, as the windowing integration would hand it over.
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl eframe::egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn a_dropped_map_is_opened() {
    // A 4x2 Radiance map, flat RGBE, every texel 1.0.
    let path =
        std::env::temp_dir().join(format!("mediancut-viewer-drop-{}.hdr", std::process::id()));
    let mut bytes = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 4\n".to_vec();
    for _ in 0..8 {
        bytes.extend_from_slice(&[128, 128, 128, 129]);
    }
    std::fs::write(&path, bytes).unwrap();
    let mut h = harness((64, 48));
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(path.clone())));
    h.step();
    assert_eq!(h.state().panels.error, None);
    assert_eq!(h.state().inputs.map.width(), 4);
    assert!(h.state().inputs.map.name.contains("mediancut-viewer-drop"));
    assert!((h.state().inputs.map.texel(0, 0)[0] - 1.0).abs() < 1e-6);
    // The lights follow the new map, their count limited to its 8 pixels.
    assert_eq!(h.state().lighting.lights.map.width, 4);
    assert_eq!(h.state().lighting.lights.lights.len(), 8);
}

#[test]
fn the_divider_follows_a_quick_drag_that_starts_on_it() {
    use eframe::egui::{Event, Modifiers, PointerButton, pos2};
    let mut h = harness((160, 120));
    h.get_by_label("A/B split (drag the divider)").click();
    h.step();
    h.step();
    let rect = h.state().view.image_rect.expect("the image was drawn");
    let orbit = h.state().view.orbit;
    let on_divider = pos2(rect.center().x, rect.center().y);
    let target = pos2(rect.left() + 0.8 * rect.width(), rect.center().y);
    // Press on the divider, and in the same (slow) frame move well past
    // egui's drag threshold: the drag is recognised away from the divider.
    h.input_mut().events.push(Event::PointerMoved(on_divider));
    h.step();
    h.input_mut().events.extend([
        Event::PointerButton {
            pos: on_divider,
            button: PointerButton::Primary,
            pressed: true,
            modifiers: Modifiers::NONE,
        },
        Event::PointerMoved(pos2(on_divider.x + 30.0, on_divider.y)),
    ]);
    h.step();
    h.input_mut().events.push(Event::PointerMoved(target));
    h.step();
    h.input_mut().events.push(Event::PointerButton {
        pos: target,
        button: PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.step();
    let divider = h.state().divider().unwrap();
    assert!((divider - 0.8).abs() < 0.05, "the divider is at {divider}");
    assert_eq!(h.state().view.orbit, orbit, "the camera moved instead");
}

#[test]
fn bad_files_named_at_start_are_all_shown() {
    let dir = std::env::temp_dir().join(format!("mediancut-viewer-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("bad.jpg");
    std::fs::write(&map, b"not a map").unwrap();
    let options = ViewerOptions {
        prefer_cpu: true,
        size: Some((64, 48)),
        scene: Some(dir.join("missing.glb")),
        env: Some(map),
        ..Default::default()
    };
    let mut h = Harness::builder()
        .with_size(eframe::egui::vec2(1100.0, 720.0))
        .wgpu_setup(wgpu_setup(None, true))
        .build_eframe(move |cc| ViewerApp::new(cc, &options).unwrap());
    h.step();
    let error = h
        .state()
        .panels
        .error
        .clone()
        .expect("the errors are shown");
    assert!(
        error.contains("missing.glb") && error.contains("bad.jpg"),
        "{error}"
    );
    assert_eq!(h.state().inputs.scene.name, "built-in scene");
    // The whole message is on screen, wrapped, not cut off at the edge.
    h.get_by_label_contains("bad.jpg");
}

#[test]
fn toggling_back_resumes_the_accumulation() {
    let mut h = harness((64, 48));
    run_until_samples(&mut h, 6);
    let environment = h.state().samples();
    h.get_by_label("Median cut").click();
    h.step();
    assert_eq!(h.state().lighting.mode, Mode::MedianCut);
    run_until_samples(&mut h, 2);
    let median_cut = h.state().samples();
    // Back: the environment frame is where it was, not at 0.
    h.get_by_label("Environment").click();
    h.step();
    assert_eq!(h.state().lighting.mode, Mode::Environment);
    assert!(
        h.state().samples() >= environment,
        "environment restarted: {} samples, had {environment}",
        h.state().samples()
    );
    // And again for median cut, with Space.
    h.key_press(eframe::egui::Key::Space);
    h.step();
    assert_eq!(h.state().lighting.mode, Mode::MedianCut);
    assert!(h.state().samples() >= median_cut, "median cut restarted");
    // A change of view restarts both.
    h.state_mut().view.orbit.yaw += 0.3;
    h.step();
    assert!(h.state().samples() <= 1);
}

#[test]
fn the_viewer_renders_with_ray_queries_and_says_so() {
    // Needs a driver with ray queries, as CI installs (Mesa 24+).
    let ctx = mediancut_gpu::GpuContext::new_preferring_cpu().unwrap_or_else(|e| panic!("{e}"));
    if !mediancut_gpu::device::ray_queries_for_tests(&ctx, "the viewer with ray queries") {
        return;
    }
    drop(ctx);
    let options = ViewerOptions {
        prefer_cpu: true,
        size: Some((64, 48)),
        tracer: mediancut_app::inputs::TracerArg::RayQuery,
        ..Default::default()
    };
    let mut h = Harness::builder()
        .with_size(eframe::egui::vec2(1100.0, 720.0))
        .wgpu_setup(wgpu_setup(None, true))
        .build_eframe(move |cc| ViewerApp::new(cc, &options).unwrap());
    run_until_samples(&mut h, 2);
    h.get_by_label("tracer: ray-query");
    // The A/B split's second lane traces the same way.
    h.get_by_label("A/B split (drag the divider)").click();
    h.step();
    run_until_samples(&mut h, 1);
    h.get_by_label("tracer: ray-query");
    assert!(h.query_by_label_contains("error").is_none());
}

#[test]
fn every_glyph_the_file_dialog_draws_is_in_the_fonts() {
    // The icons egui_file 0.29 draws (its title, folder and file marks and
    // buttons): each must have a glyph in the fonts the viewer installs, or
    // it shows as a missing-glyph box.
    let mut h = harness((64, 48));
    h.step();
    let missing: Vec<char> = h.ctx.fonts_mut(|fonts| {
        let font = eframe::egui::FontId::proportional(14.0);
        ['⟲', '⬆', '💾', '📁', '📂', '🗀', '🗋']
            .into_iter()
            .filter(|&c| !fonts.has_glyph(&font, c))
            .collect()
    });
    assert!(missing.is_empty(), "no glyph for {missing:?}");
}

#[test]
fn the_specular_split_and_mis_restart_their_lighting() {
    let mut h = harness((160, 120));
    // Median cut: the split of the specular lobe is the renderer's state,
    // so toggling it must start the frame again.
    h.state_mut().toggle_mode();
    h.state_mut().pace.stop_at = Some(4);
    run_until_samples(&mut h, 4);
    h.get_by_label("specular from map").click();
    h.step();
    assert!(h.state().lighting.specular_from_map);
    assert!(
        h.state().samples() < 4,
        "the median cut frame went on with {} samples",
        h.state().samples()
    );
    run_until_samples(&mut h, 4);
    // Environment: MIS is part of its frame.
    h.state_mut().toggle_mode();
    run_until_samples(&mut h, 4);
    h.get_by_label("MIS").click();
    h.step();
    assert!(h.state().lighting.mis);
    assert!(
        h.state().samples() < 4,
        "the environment frame went on with {} samples",
        h.state().samples()
    );
    run_until_samples(&mut h, 2);
}

#[test]
fn the_engine_rig_is_a_fourth_lighting() {
    let mut h = harness((96, 72));
    h.get_by_label("Engine rig").click();
    h.step();
    assert_eq!(h.state().lighting.mode, Mode::Engine);
    run_until_samples(&mut h, 4);
    h.get_by_label_contains("Engine rig: ");
    assert!(
        h.state().panels.error.is_none(),
        "{:?}",
        h.state().panels.error
    );
    // The built-in sky's sun was found, and said so.
    assert!(
        h.state()
            .panels
            .log
            .iter()
            .any(|l| l.contains("engine rig: sun toward")),
        "{:?}",
        h.state().panels.log
    );
    // The toggle sets it against median cut, and back.
    h.state_mut().toggle_mode();
    h.step();
    assert_eq!(h.state().lighting.mode, Mode::MedianCut);
    h.state_mut().toggle_mode();
    h.step();
    assert_eq!(h.state().lighting.mode, Mode::Engine);
}

#[test]
fn a_hostile_file_dropped_is_refused_and_the_scene_kept() {
    // A glTF whose buffer names a device, and one that declares 2^31
    // zeros: each is refused with an error naming the file, and the scene
    // and map shown stay as they were.
    let dir = std::env::temp_dir().join(format!("mediancut-viewer-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let triangle = |buffer: serde_json::Value, extra_accessor: bool| {
        let mut accessors = vec![serde_json::json!({
            "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
            "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]
        })];
        if extra_accessor {
            accessors.push(serde_json::json!({ "componentType": 5126, "count": 2147483000u64, "type": "VEC3" }));
        }
        serde_json::json!({
            "asset": { "version": "2.0" }, "scene": 0, "scenes": [{ "nodes": [0] }],
            "nodes": [{ "mesh": 0 }],
            "meshes": [{ "primitives": [{ "attributes": if extra_accessor {
                serde_json::json!({ "POSITION": 0, "NORMAL": 1 })
            } else {
                serde_json::json!({ "POSITION": 0 })
            } }] }],
            "accessors": accessors,
            "bufferViews": [{ "buffer": 0, "byteLength": 36 }],
            "buffers": [buffer]
        })
    };
    let bin = dir.join("tri.bin");
    std::fs::write(&bin, [0u8; 36]).unwrap();
    let device = dir.join("device.gltf");
    std::fs::write(
        &device,
        triangle(
            serde_json::json!({ "uri": "/dev/zero", "byteLength": 36 }),
            false,
        )
        .to_string(),
    )
    .unwrap();
    let zeros = dir.join("zeros.gltf");
    std::fs::write(
        &zeros,
        triangle(
            serde_json::json!({ "uri": "tri.bin", "byteLength": 36 }),
            true,
        )
        .to_string(),
    )
    .unwrap();
    let mut h = harness((64, 48));
    run_until_samples(&mut h, 1);
    let (scene, triangles) = (
        h.state().inputs.scene.name.clone(),
        h.state().inputs.scene.triangles.len(),
    );
    for (path, expect) in [(&device, "regular file"), (&zeros, "budget")] {
        h.input_mut()
            .dropped_files
            .push(std::sync::Arc::new(Dropped(path.clone())));
        h.step();
        let error = h.state().panels.error.clone().unwrap_or_default();
        assert!(
            error.contains(&path.display().to_string()) && error.contains(expect),
            "{}: {error}",
            path.display()
        );
        assert_eq!(h.state().inputs.scene.name, scene);
        assert_eq!(h.state().inputs.scene.triangles.len(), triangles);
        // It keeps rendering what it had.
        h.step();
        h.get_by_label_contains("error:");
    }
}

#[test]
fn a_lost_device_keeps_the_window_and_says_so() {
    let mut h = harness((64, 48));
    run_until_samples(&mut h, 2);
    h.state().lose_device_for_tests();
    // wgpu reports the loss once the work in flight is done: within a few
    // frames. Then frames go on, no panic, no hang, and every one says the
    // device was lost, not what failed after it.
    let said = |h: &Harness<'_, ViewerApp>| {
        h.state()
            .panels
            .error
            .as_ref()
            .is_some_and(|e| e.contains("device was lost"))
    };
    for _ in 0..50 {
        h.step();
        if said(&h) {
            break;
        }
    }
    for _ in 0..5 {
        assert!(said(&h), "{:?}", h.state().panels.error);
        h.step();
    }
    h.get_by_label_contains("device was lost");
    // The scene and the map are still there, to save or reopen elsewhere.
    assert_eq!(h.state().inputs.scene.name, "built-in scene");
}
