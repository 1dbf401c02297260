//! Faults mid-render: a device lost between passes (wgpu's
//! `Device::destroy`) ends the render, the read-back and the next upload
//! in an error, never in a hang or a panic. Each step runs on a thread
//! that must answer within a minute.

mod common;

use std::sync::mpsc;
use std::time::Duration;

use common::context;
use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{EnvMap, EnvSampler, EnvTransform};
use mediancut_core::lights::{CutOptions, cut_lights};
use mediancut_core::scene::shapes;
use mediancut_gpu::{Mode, RenderSettings, Renderer, Tracer};

#[test]
fn a_lost_device_is_an_error_not_a_hang_or_a_panic() {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let ctx = context();
        let scene = shapes::default_scene();
        let bvh = Bvh::build(&scene.triangles);
        let map = EnvMap::uniform(64, 32, [1.0; 3]);
        let lights = cut_lights(&map, &EnvTransform::default(), &CutOptions::default()).unwrap();
        let mut r = Renderer::new(&ctx.device, &ctx.queue, Tracer::Bvh).unwrap();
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
