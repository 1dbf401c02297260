//! Faults mid-render: a device lost between passes (wgpu's
//! `Device::destroy`) ends the render, the read-back and the next upload
//! in an error, never in a hang or a panic, and only on that device. Each
//! step runs on a thread that must answer within a minute.

use crate::common;

use std::sync::mpsc;
use std::time::Duration;

use common::context;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{EnvMap, EnvSampler, EnvTransform};
use mediancut_core::lights::{CutOptions, cut_lights};
use mediancut_core::scene::shapes;
use mediancut_gpu::{GpuContext, Mode, RenderSettings, Renderer, Tracer};

#[test]
fn a_lost_device_is_an_error_not_a_hang_or_a_panic() {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let ctx = context();
        let scene = shapes::default_scene();
        let bvh = Bvh::build(&scene.triangles);
        let map = EnvMap::uniform(64, 32, [1.0; 3]);
        let lights = cut_lights(&map, &EnvTransform::default(), &CutOptions::default()).unwrap();
        let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
        r.upload_scene(&scene, &bvh).unwrap();
        r.upload_environment(&map, &EnvSampler::new(&map)).unwrap();
        r.upload_lights(&lights).unwrap();
        r.begin(RenderSettings::new(
            Mode::MedianCut,
            scene.cameras[0],
            64,
            48,
        ))
        .unwrap();
        // One pass on a live device, then the device goes.
        r.render(1, &mut |_, _| {}).unwrap();
        ctx.device.destroy();
        let render = r.render(4, &mut |_, _| {}).err().map(|e| e.to_string());
        let read = r.read().err().map(|e| e.to_string());
        let upload = r.upload_scene(&scene, &bvh).err().map(|e| e.to_string());
        let _ = tx.send((render, read, upload));
    });
    let (render, read, upload) = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the renderer hung (or panicked) on a lost device");
    println!("render: {render:?}\nread: {read:?}\nupload: {upload:?}");
    // Every call after the loss says so: no image, no upload, from a
    // device that is gone.
    for (what, error) in [("render", &render), ("read", &read), ("upload", &upload)] {
        let message = error
            .as_ref()
            .unwrap_or_else(|| panic!("{what} on a destroyed device reported no error"));
        assert!(
            message.contains("device was lost (Destroyed)"),
            "{what}: the error does not say the device was lost: {message}"
        );
    }
}

#[test]
fn a_lost_device_leaves_a_device_of_another_instance_alone() {
    // Two instances count their devices afresh, so their first devices
    // compare equal in wgpu: a loss looked up by device would be seen on
    // both (a viewer test lost its device under a second one that way).
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let lost = context();
        let kept = context();
        let scene = shapes::default_scene();
        let bvh = Bvh::build(&scene.triangles);
        let map = EnvMap::uniform(64, 32, [1.0; 3]);
        let renderer = |ctx: &GpuContext| {
            let mut r = Renderer::new(&ctx.device, &ctx.queue, &ctx.lost, Tracer::Bvh).unwrap();
            r.upload_scene(&scene, &bvh).unwrap();
            r.upload_environment(&map, &EnvSampler::new(&map)).unwrap();
            r.begin(RenderSettings::new(
                Mode::Environment,
                scene.cameras[0],
                32,
                24,
            ))
            .unwrap();
            r
        };
        let mut on_lost = renderer(&lost);
        let mut on_kept = renderer(&kept);
        lost.device.destroy();
        let gone = on_lost
            .render(1, &mut |_, _| {})
            .err()
            .map(|e| e.to_string());
        let alive = on_kept
            .render(1, &mut |_, _| {})
            .and_then(|()| on_kept.read())
            .map(|out| out.image.width())
            .map_err(|e| e.to_string());
        let _ = tx.send((gone, alive));
    });
    let (gone, alive) = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("a renderer hung (or panicked)");
    assert!(
        gone.as_deref()
            .is_some_and(|m| m.contains("device was lost")),
        "the destroyed device: {gone:?}"
    );
    assert_eq!(alive, Ok(32), "the other instance's device must render on");
}
