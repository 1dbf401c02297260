//! Khronos' test models for what a renderer must get right about glTF
//! materials, checked in our renders by what each model is built to show
//! (asset tests: MEDIANCUT_ASSETS points at ../shared/assets):
//! - TextureSettingsTest: every test box shows a green check mark or a solid
//!   green box; a wrong wrap mode (REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT) or
//!   a single-sided polygon seen from behind shows a red X or a red box.
//! - NormalTangentTest: every square's normal map describes the same bump, so
//!   under one light each square is brighter on the light's side; a wrong
//!   tangent frame (a flipped bitangent, swapped axes) lights some of them
//!   from elsewhere.
//!
//! Both run on each tracer (the alpha and side tests go through accept_hit).
use crate::common;

use common::{Job, context, look_at, one_light, render_with, tracers};
use glam::{Vec2, Vec3};
use mediancut_core::envmap::{EnvMap, EnvTransform};
use mediancut_core::image::Image;
use mediancut_core::scene::{Camera, Scene};
use mediancut_gpu::Mode;

fn model(name: &str) -> Scene {
    let dir = std::path::PathBuf::from(
        std::env::var("MEDIANCUT_ASSETS")
            .expect("MEDIANCUT_ASSETS is not set: point it at ../shared/assets"),
    );
    Scene::load_gltf(&dir.join(format!("models/{name}/{name}.gltf")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Looking at the model's front (+Z) from straight ahead, framing it.
fn front_camera(scene: &Scene, yfov_deg: f32) -> Camera {
    let (min, max) = scene.bounds();
    let centre = 0.5 * (min + max);
    let half = 0.5 * (max - min);
    let distance = 1.15 * half.x.max(half.y) / (0.5 * yfov_deg.to_radians()).tan() + half.z;
    look_at(centre + Vec3::new(0.0, 0.0, distance), centre, yfov_deg)
}

/// Pixels that read as red and as green (hue, whatever the brightness).
fn red_and_green(image: &Image) -> (usize, usize) {
    let (mut red, mut green) = (0, 0);
    for p in image.pixels() {
        let [r, g, b, _] = *p;
        let bright = r.max(g).max(b);
        if bright <= 1e-4 {
            continue;
        }
        if r > 2.5 * g && r > 2.5 * b {
            red += 1;
        }
        if g > 2.5 * r && g > 1.5 * b {
            green += 1;
        }
    }
    (red, green)
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn texture_settings_test_shows_green_checks_and_no_red() {
    let scene = model("TextureSettingsTest");
    // A uniform white sky: colour is the texture's, brightness only what the
    // geometry hides (the single-sided panels still cast shadows).
    let map = EnvMap::uniform(64, 32, [1.0; 3]);
    let ctx = context();
    for tracer in tracers(&ctx) {
        let image = render_with(
            &ctx,
            &Job {
                scene: &scene,
                map: &map,
                lights: None,
                mode: Mode::Environment,
                camera: front_camera(&scene, 30.0),
                size: (480, 360),
                spp: 16,
                transform: EnvTransform::default(),
            },
            tracer,
        )
        .image;
        let (red, green) = red_and_green(&image);
        println!(
            "{tracer:?}: {red} red pixels, {green} green of {}",
            image.pixels().len()
        );
        assert!(
            green > image.pixels().len() / 50,
            "{tracer:?}: too little green ({green})"
        );
        // A failed test shows an X or a box of red: hundreds of pixels here.
        assert!(
            red * 200 < green,
            "{tracer:?}: {red} red pixels against {green} green"
        );
    }
}

/// The connected groups of covered pixels (4-neighbours), as pixel lists.
fn components(image: &Image) -> Vec<Vec<(u32, u32)>> {
    let (w, h) = (image.width(), image.height());
    let covered = |x: u32, y: u32| image.pixel(x, y)[3] >= 1.0;
    let mut seen = vec![false; (w * h) as usize];
    let mut out = Vec::new();
    for start in 0..w * h {
        if seen[start as usize] || !covered(start % w, start / w) {
            continue;
        }
        seen[start as usize] = true;
        let mut stack = vec![(start % w, start / w)];
        let mut pixels = Vec::new();
        while let Some((x, y)) = stack.pop() {
            pixels.push((x, y));
            let around = [
                (x.wrapping_sub(1), y),
                (x + 1, y),
                (x, y.wrapping_sub(1)),
                (x, y + 1),
            ];
            for (nx, ny) in around {
                if nx < w && ny < h && !seen[(ny * w + nx) as usize] && covered(nx, ny) {
                    seen[(ny * w + nx) as usize] = true;
                    stack.push((nx, ny));
                }
            }
        }
        out.push(pixels);
    }
    out
}

#[test]
#[ignore = "needs MEDIANCUT_ASSETS"]
fn normal_tangent_test_squares_are_lit_from_the_lights_side() {
    let mut scene = model("NormalTangentTest");
    // White Lambertian that keeps each material's normal map: brightness
    // is the shading normal's alone.
    for m in &mut scene.materials {
        m.base_color = [0.8, 0.8, 0.8, 1.0];
        m.texture = None;
        m.pbr = None;
    }
    assert!(scene.materials.iter().any(|m| m.normal_texture.is_some()));
    let camera = front_camera(&scene, 30.0);
    let map = EnvMap::uniform(8, 4, [0.0; 3]);
    let ctx = context();
    // From the upper left, in front: a flat square is lit evenly, a bump
    // brighter on its upper left, i.e. toward -x and -y in image rows.
    for (toward_light, expected) in [
        (Vec3::new(-1.0, 1.0, 1.0), Vec2::new(-1.0, -1.0)),
        (Vec3::new(1.0, -0.3, 1.0), Vec2::new(1.0, 0.3)),
    ] {
        let lights = one_light(toward_light, 1.0);
        for tracer in tracers(&ctx) {
            let image = render_with(
                &ctx,
                &Job {
                    scene: &scene,
                    map: &map,
                    lights: Some(&lights),
                    mode: Mode::MedianCut,
                    camera,
                    size: (400, 400),
                    spp: 4,
                    transform: EnvTransform::default(),
                },
                tracer,
            )
            .image;
            let mut squares = components(&image);
            squares.sort_by_key(|s| std::cmp::Reverse(s.len()));
            // 30 squares of one size, and the label: as large, but wide.
            let square = |s: &Vec<(u32, u32)>| {
                let (x0, x1) = (
                    s.iter().map(|p| p.0).min().unwrap(),
                    s.iter().map(|p| p.0).max().unwrap(),
                );
                let (y0, y1) = (
                    s.iter().map(|p| p.1).min().unwrap(),
                    s.iter().map(|p| p.1).max().unwrap(),
                );
                let aspect = (x1 - x0 + 1) as f32 / (y1 - y0 + 1) as f32;
                (0.8..1.25).contains(&aspect)
            };
            squares.retain(square);
            assert!(
                squares.len() >= 30,
                "{tracer:?}: {} square shapes found",
                squares.len()
            );
            let typical = squares[15].len();
            squares.retain(|s| s.len() * 2 > typical && s.len() < typical * 2);
            assert!(
                squares.len() >= 30,
                "{tracer:?}: {} squares found",
                squares.len()
            );
            let mut worst = 1.0f32;
            for (k, s) in squares.iter().enumerate() {
                let lum = |&(x, y): &(u32, u32)| {
                    let p = image.pixel(x, y);
                    0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
                };
                let n = s.len() as f32;
                let centre = s
                    .iter()
                    .fold(Vec2::ZERO, |c, &(x, y)| c + Vec2::new(x as f32, y as f32))
                    / n;
                let mean = s.iter().map(lum).sum::<f32>() / n;
                // Where the square is bright: luminance-weighted offsets.
                let toward_bright = s.iter().fold(Vec2::ZERO, |g, p| {
                    g + (lum(p) - mean) * (Vec2::new(p.0 as f32, p.1 as f32) - centre)
                });
                let cos = toward_bright.normalize_or_zero().dot(expected.normalize());
                worst = worst.min(cos);
                assert!(
                    cos > 0.7,
                    "{tracer:?}, light {toward_light}: square {k} at {centre} is brightest toward {toward_bright} (cos {cos:.2} to {expected})"
                );
            }
            println!(
                "{tracer:?}, light {toward_light}: {} squares, the least aligned at cos {worst:.3}",
                squares.len()
            );
        }
    }
}
