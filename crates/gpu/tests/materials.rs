//! The GPU's metallic-roughness BRDF against its CPU twin
//! (mediancut_core::brdf): a plane under one directional light, seen
//! through a narrow camera, must be f(v, l) E (n . l) for random materials.

use crate::common;

use common::{Job, context, look_at, one_light, render};
use glam::{DVec3, Vec3};
use mediancut_core::EnvMap;
use mediancut_core::brdf;
use mediancut_core::envmap::EnvTransform;
use mediancut_core::scene::{Dielectric, Material, MetallicRoughness, Scene, shapes};
use mediancut_gpu::Mode;

/// World (y up) to the BRDF's shading frame (z up); isotropic, so any
/// frame with the normal on z will do.
fn local(d: DVec3) -> DVec3 {
    DVec3::new(d.x, d.z, d.y)
}

/// The radiance at the centre of a narrow view of the origin from `eye`
/// (every pixel sees nearly the same point and direction), lit only by one
/// directional light toward `light` of irradiance 2.
fn lit_centre(ctx: &mediancut_gpu::GpuContext, scene: &Scene, eye: Vec3, light: Vec3) -> [f32; 4] {
    let map = EnvMap::uniform(8, 4, [0.0; 3]);
    let set = one_light(light, 2.0);
    let out = render(
        ctx,
        &Job {
            scene,
            map: &map,
            lights: Some(&set),
            mode: Mode::MedianCut,
            camera: look_at(eye, Vec3::ZERO, 0.5),
            size: (8, 8),
            spp: 4,
            transform: EnvTransform::default(),
        },
    );
    out.image.pixel(4, 4)
}

#[test]
fn the_gpu_brdf_is_the_cpu_twin() {
    let ctx = context();
    // A small xorshift: the cases only need to differ.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let eye = Vec3::new(0.0, 1.2, 1.6);
    let view = -eye.as_dvec3().normalize();
    for case in 0..10 {
        let base = [next() as f32, next() as f32, next() as f32];
        let (metallic, roughness) = (next() as f32, 0.15 + 0.85 * next() as f32);
        // From case 4 on, KHR_materials_ior and _specular: another ior, a
        // weaker and tinted specular layer.
        let dielectric = match case {
            0..4 => Dielectric::GLTF_DEFAULT,
            _ => Dielectric {
                ior: 1.0 + 2.0 * next() as f32,
                specular: next() as f32,
                specular_color: [2.0 * next() as f32, next() as f32, next() as f32],
            },
        };
        let l = DVec3::new(next() - 0.5, 0.5 + next(), next() - 0.5).normalize();
        let scene = Scene {
            name: "plane".into(),
            triangles: shapes::ground(10.0, 0.0, 0),
            materials: vec![Material {
                name: "test".into(),
                base_color: [base[0], base[1], base[2], 1.0],
                texture: None,
                pbr: Some(MetallicRoughness {
                    metallic,
                    roughness,
                    texture: None,
                    dielectric,
                }),
                ..Default::default()
            }],
            ..Default::default()
        };
        // Every pixel sees v = -view.
        let p = lit_centre(&ctx, &scene, eye, l.as_vec3());
        let f0 = dielectric.f0();
        let twin = brdf::MetallicRoughness {
            dielectric_f0: DVec3::new(f0[0] as f64, f0[1] as f64, f0[2] as f64),
            specular_weight: dielectric.specular as f64,
            ..brdf::MetallicRoughness::new(
                DVec3::new(base[0] as f64, base[1] as f64, base[2] as f64),
                metallic as f64,
                roughness as f64,
            )
        };
        let expected = twin.eval(local(-view), local(l)) * 2.0 * l.y;
        for c in 0..3 {
            let got = p[c] as f64;
            assert!(
                (got - expected[c]).abs() <= 0.01 * expected[c].abs() + 1e-5,
                "case {case} (metallic {metallic}, roughness {roughness}, {dielectric:?}): GPU {p:?} vs CPU {expected}"
            );
        }
    }
}

#[test]
fn emission_is_seen_by_the_camera_and_lights_nothing() {
    let ctx = context();
    let map = EnvMap::uniform(32, 16, [0.0; 3]);
    let mut triangles = shapes::ground(10.0, 0.0, 0);
    // A grey box beside the glowing floor: emission lights nothing.
    triangles.extend(shapes::cuboid(
        glam::Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)),
        1,
    ));
    let scene = Scene {
        name: "glowing floor".into(),
        triangles,
        materials: vec![
            Material {
                name: "glow".into(),
                base_color: [0.0, 0.0, 0.0, 1.0],
                emissive: [0.5, 0.25, 1.0],
                pbr: Some(MetallicRoughness::GLTF_DEFAULT),
                ..Default::default()
            },
            Material::default(),
        ],
        ..Default::default()
    };
    for mode in [Mode::Environment, Mode::MedianCut] {
        let out = render(
            &ctx,
            &Job {
                scene: &scene,
                map: &map,
                lights: None,
                mode,
                camera: look_at(Vec3::new(0.0, 4.0, 6.0), Vec3::ZERO, 50.0),
                size: (32, 24),
                spp: 4,
                transform: EnvTransform::default(),
            },
        );
        // A floor pixel near the bottom shows its emission exactly.
        let floor = out.image.pixel(2, 22);
        for (c, e) in [0.5f32, 0.25, 1.0].iter().enumerate() {
            assert!((floor[c] - e).abs() < 1e-5, "{mode:?}: floor {floor:?}");
        }
        // The box in the middle is black: the floor's glow lights nothing.
        let boxed = out.image.pixel(16, 12);
        assert!(
            boxed[0] == 0.0 && boxed[3] == 1.0,
            "{mode:?}: box {boxed:?}"
        );
    }
}

#[test]
fn normal_maps_tilt_the_shading_normal_in_the_tangent_frame() {
    use glam::{Vec2, Vec4};
    use mediancut_core::scene::{Texture, Wrap};
    let ctx = context();
    let eye = Vec3::new(0.0, 3.0, 0.5);
    // One texel: a tangent-space normal tilted 30 degrees toward +x (its
    // tangent) or +y (its bitangent), as 8-bit (n + 1) / 2.
    let texel = |n: Vec3| {
        let c = ((n + Vec3::ONE) * 0.5 * 255.0).round();
        c.x as u32 | (c.y as u32) << 8 | (c.z as u32) << 16 | 255 << 24
    };
    let tilt = 30f32.to_radians();
    let cases = [
        // (tangent-space normal, scale, bitangent sign, expected world normal)
        (Vec3::new(tilt.sin(), 0.0, tilt.cos()), 1.0, 1.0, None),
        (Vec3::new(0.0, tilt.sin(), tilt.cos()), 1.0, 1.0, None),
        (Vec3::new(0.0, tilt.sin(), tilt.cos()), 1.0, -1.0, None),
        (
            Vec3::new(tilt.sin(), 0.0, tilt.cos()),
            0.0,
            1.0,
            Some(Vec3::Y),
        ),
    ];
    for (case, (n_ts, scale, w, expected_normal)) in cases.into_iter().enumerate() {
        let mut triangles = shapes::ground(10.0, 0.0, 0);
        for t in &mut triangles {
            t.normals = Some([Vec3::Y; 3]);
            t.uvs = [Vec2::splat(0.5); 3];
            t.tangents = Some([Vec4::new(1.0, 0.0, 0.0, w); 3]);
        }
        let scene = Scene {
            name: "bumped plane".into(),
            triangles,
            materials: vec![Material {
                name: "bumped".into(),
                normal_texture: Some((0, scale)),
                ..Default::default()
            }],
            textures: vec![Texture {
                width: 1,
                height: 1,
                texels: vec![texel(n_ts)],
                wrap_s: Wrap::Repeat,
                wrap_t: Wrap::Repeat,
                srgb: false,
                transform: mediancut_core::scene::IDENTITY_UV,
            }],
            ..Default::default()
        };
        // The normal the GPU should shade with, from the decoded texel:
        // T = +x, N = +y, B = cross(N, T) w = -z w.
        let decoded = Vec3::new(
            (texel(n_ts) & 255) as f32,
            (texel(n_ts) >> 8 & 255) as f32,
            (texel(n_ts) >> 16 & 255) as f32,
        ) / 255.0
            * 2.0
            - Vec3::ONE;
        let normal = expected_normal.unwrap_or_else(|| {
            (Vec3::X * decoded.x * scale
                + Vec3::NEG_Z * w * decoded.y * scale
                + Vec3::Y * decoded.z)
                .normalize()
        });
        // A light 30 degrees off the vertical toward +x, and one toward -z.
        for l in [
            Vec3::new(tilt.sin(), tilt.cos(), 0.0),
            Vec3::new(0.0, tilt.cos(), -tilt.sin()),
        ] {
            let expected = 2.0 / std::f32::consts::PI * normal.dot(l).max(0.0);
            let got = lit_centre(&ctx, &scene, eye, l)[1];
            assert!(
                (got - expected).abs() <= 2e-3 * expected + 1e-5,
                "case {case}, light {l}: {got} against {expected} (normal {normal})"
            );
        }
    }
}

/// A 2x2 quad at height 1 over a white floor, facing down (its geometric
/// normal is -y), with u along x.
fn quad_over_floor(quad: Material, textures: Vec<mediancut_core::scene::Texture>) -> Scene {
    use glam::Vec2;
    use mediancut_core::scene::Triangle;
    let p = |x: f32, z: f32| Vec3::new(x, 1.0, z);
    let uv = |x: f32, z: f32| Vec2::new((x + 1.0) / 2.0, (z + 1.0) / 2.0);
    let corner = |c: [(f32, f32); 3]| Triangle {
        positions: c.map(|(x, z)| p(x, z)),
        normals: None,
        uvs: c.map(|(x, z)| uv(x, z)),
        material: 1,
        tangents: None,
        colors: None,
    };
    let mut triangles = shapes::ground(20.0, 0.0, 0);
    triangles.push(corner([(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0)]));
    triangles.push(corner([(-1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]));
    Scene {
        name: "quad over a floor".into(),
        triangles,
        materials: vec![Material::default(), quad],
        textures,
        ..Default::default()
    }
}

/// Render `scene` from above under one light straight overhead (E = 2),
/// with each tracer; the mean green over columns `x0..x1` of the middle rows.
fn from_above(scene: &Scene, spp: u32, columns: [(u32, u32); 2]) -> Vec<[f64; 2]> {
    let ctx = context();
    let map = EnvMap::uniform(8, 4, [0.0; 3]);
    let set = one_light(Vec3::Y, 2.0);
    common::tracers(&ctx)
        .into_iter()
        .map(|tracer| {
            let out = common::render_with(
                &ctx,
                &Job {
                    scene,
                    map: &map,
                    lights: Some(&set),
                    mode: Mode::MedianCut,
                    camera: look_at(Vec3::new(0.0, 6.0, 0.5), Vec3::ZERO, 14.0),
                    size: (32, 32),
                    spp,
                    transform: EnvTransform::default(),
                },
                tracer,
            );
            columns.map(|(x0, x1)| {
                let mut sum = 0.0;
                for y in 12..20 {
                    for x in x0..x1 {
                        sum += out.image.pixel(x, y)[1] as f64;
                    }
                }
                sum / (8 * (x1 - x0)) as f64
            })
        })
        .collect()
}

#[test]
fn alpha_mask_cut_outs_let_camera_and_shadow_rays_through() {
    use mediancut_core::scene::AlphaMode;
    // Alpha 0 on the quad's left half, 1 on its right; the quad is black.
    let quad = Material {
        name: "mask".into(),
        base_color: [0.0, 0.0, 0.0, 1.0],
        texture: Some(0),
        alpha: AlphaMode::Mask(0.5),
        ..Default::default()
    };
    let texture = common::half_cut_out_texture();
    let lit_floor = 2.0 / std::f64::consts::PI;
    for [left, right] in from_above(
        &quad_over_floor(quad, vec![texture]),
        4,
        [(4, 10), (22, 28)],
    ) {
        // Left: through the cut-out to a floor the cut-out lets the light reach.
        assert!((left - lit_floor).abs() < 1e-3 * lit_floor, "left {left}");
        // Right: the quad's black top.
        assert!(right.abs() < 1e-6, "right {right}");
    }
}

#[test]
fn alpha_blend_is_stochastic_opacity_for_camera_and_shadow_rays() {
    use mediancut_core::scene::AlphaMode;
    let quad = Material {
        name: "blend".into(),
        base_color: [0.0, 0.0, 0.0, 0.25],
        alpha: AlphaMode::Blend,
        ..Default::default()
    };
    // The camera sees the floor through the quad 3/4 of the time, and the
    // floor there gets 3/4 of the light: 0.75 x 0.75 x 2 / pi.
    let expected = 0.5625 * 2.0 / std::f64::consts::PI;
    for [middle, _] in from_above(&quad_over_floor(quad, vec![]), 512, [(10, 22), (0, 1)]) {
        assert!(
            (middle - expected).abs() < 0.02 * expected,
            "{middle} against {expected}"
        );
    }
}

#[test]
fn single_sided_back_faces_are_unseen_but_cast_shadows() {
    // The quad faces down, the camera looks at its back from above.
    for (double_sided, expected) in [(true, 2.0 / std::f64::consts::PI), (false, 0.0)] {
        let quad = Material {
            name: "sided".into(),
            double_sided,
            ..Default::default()
        };
        for [middle, _] in from_above(&quad_over_floor(quad, vec![]), 4, [(10, 22), (0, 1)]) {
            // Double-sided: its lit white back; single-sided: through it,
            // the floor in its shadow.
            assert!(
                (middle - expected).abs() < 1e-3,
                "double-sided {double_sided}: {middle} against {expected}"
            );
        }
    }
}

#[test]
fn texture_transforms_sample_where_the_cpu_twin_does() {
    use glam::Vec2;
    use mediancut_core::scene::{Texture, Wrap, texture_transform};
    let ctx = context();
    // A 4x4 texture of distinct greys, repeated.
    let texels: Vec<u32> = (0..16u32)
        .map(|i| {
            let g = 15 * i + 10;
            g | g << 8 | g << 16 | 255 << 24
        })
        .collect();
    let texture = Texture {
        width: 4,
        height: 4,
        texels,
        wrap_s: Wrap::Repeat,
        wrap_t: Wrap::MirroredRepeat,
        srgb: false,
        transform: texture_transform([0.1, -0.3], 0.7, [1.5, 0.8]),
    };
    let uv = Vec2::new(0.3, 0.7);
    let mut triangles = shapes::ground(10.0, 0.0, 0);
    for t in &mut triangles {
        t.uvs = [uv; 3];
    }
    let scene = Scene {
        name: "transformed".into(),
        triangles,
        materials: vec![Material {
            name: "textured".into(),
            texture: Some(0),
            ..Default::default()
        }],
        textures: vec![texture.clone()],
        ..Default::default()
    };

    let expected = 2.0 / std::f32::consts::PI * texture.sample(uv).x;
    let untransformed = Texture {
        transform: mediancut_core::scene::IDENTITY_UV,
        ..texture.clone()
    }
    .sample(uv)
    .x;
    assert!(
        (texture.sample(uv).x - untransformed).abs() > 0.05,
        "the transform must matter here"
    );
    let got = lit_centre(&ctx, &scene, Vec3::new(0.0, 3.0, 0.5), Vec3::Y)[0];
    assert!(
        (got - expected).abs() < 1e-3 * expected,
        "{got} against {expected}"
    );
}

#[test]
fn ray_cones_filter_distant_textures_to_their_mean_and_keep_near_ones_sharp() {
    use mediancut_core::scene::{Texture, Wrap};
    // A ground of a single-texel black-and-white checker, half a unit a
    // texel, seen at a grazing angle from one unit up, at one sample per
    // pixel, lit from straight above with irradiance 2.
    let texels = (0..64u32)
        .map(|i| {
            if (i % 8 + i / 8) % 2 == 0 {
                0xff00_0000
            } else {
                0xffff_ffff
            }
        })
        .collect();
    let texture = Texture {
        width: 8,
        height: 8,
        texels,
        wrap_s: Wrap::Repeat,
        wrap_t: Wrap::Repeat,
        srgb: false,
        transform: mediancut_core::scene::IDENTITY_UV,
    };
    let mut triangles = shapes::ground(400.0, 0.0, 0);
    for t in &mut triangles {
        // Texture coordinates a quarter of x and z: 8 texels every 4 units.
        t.uvs = t.positions.map(|p| glam::Vec2::new(p.x, p.z) * 0.25);
    }
    let scene = Scene {
        name: "checker".into(),
        triangles,
        materials: vec![Material {
            name: "checker".into(),
            texture: Some(0),
            ..Default::default()
        }],
        textures: vec![texture],
        ..Default::default()
    };
    let (size, yfov) = (64u32, 40.0f32);
    let (eye, target) = (Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, -20.0));
    let camera = look_at(eye, target, yfov);
    let map = EnvMap::uniform(8, 4, [0.0; 3]);
    let light = one_light(Vec3::Y, 2.0);
    let image = render(
        &context(),
        &Job {
            scene: &scene,
            map: &map,
            lights: Some(&light),
            mode: Mode::MedianCut,
            camera,
            size: (size, size),
            spp: 1,
            transform: EnvTransform::default(),
        },
    )
    .image;
    // Each pixel centre's level of detail, as surface_at computes it: the
    // cone (a pixel's angle at one sample) times t over cos, in texels
    // (8 texels to 4 units: 2 texels a unit).
    let cone = 2.0 * camera.tan_half_fov() / size as f32;
    let lod_at = |x: u32, y: u32| {
        let d = camera.ray_direction((size, size), (x as f32 + 0.5, y as f32 + 0.5));
        let t = -eye.y / d.y;
        (t > 0.0).then(|| (cone * t / -d.y * 2.0).log2())
    };
    // The levels' grey, 128/255 (one byte), times 2 / pi.
    let flat = 128.0 / 255.0 * 2.0 / std::f32::consts::PI;
    let (mut far, mut near) = (0, Vec::new());
    for y in 0..size {
        for x in 0..size {
            let [v, _, _, covered] = image.pixel(x, y);
            if covered < 1.0 {
                continue; // its sample passed over the horizon
            }
            match lod_at(x, y) {
                // Two texels a footprint and wider: levels of uniform grey.
                Some(lod) if lod > 1.5 => {
                    assert!(
                        (v - flat).abs() < 2e-3 * flat,
                        "pixel ({x}, {y}), lod {lod}: {v}"
                    );
                    far += 1;
                }
                // Under a quarter of a texel: the checker itself.
                Some(lod) if lod < -2.0 => near.push(v),
                _ => {}
            }
        }
    }
    assert!(far > 200, "{far} distant pixels");
    let mean = near.iter().sum::<f32>() / near.len() as f32;
    let sd = (near.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / near.len() as f32).sqrt();
    // Point samples of a bilinear checker spread with sd 1/6 of albedo (the
    // mean of ((1 - 2u)(1 - 2v))^2 is 1/9): the near ones must keep most of it.
    let point_sampled = 0.5 / 3.0 * 2.0 / std::f32::consts::PI;
    println!(
        "near: {} pixels, sd {sd} (point sampling {point_sampled}); far: {far} at {flat}",
        near.len()
    );
    assert!(near.len() > 200, "{} near pixels", near.len());
    assert!(
        sd > 0.6 * point_sampled,
        "near pixels blurred: sd {sd} against {point_sampled}"
    );
}

#[test]
fn vertex_colours_multiply_the_base_colour_as_the_cpu_twin_does() {
    use glam::{Vec2, Vec4};
    use mediancut_core::bvh::Bvh;
    use mediancut_core::scene::{Camera, Triangle};
    // A 2x2 plane facing up with COLOR_0 a linear function of position (so
    // that a pixel's jittered samples average to its centre's value, across
    // the diagonal too), under one light straight overhead (E = 2).
    let color = |x: f32, z: f32| Vec4::new(0.5 + 0.25 * x, 0.5 + 0.25 * z, 0.3, 1.0);
    let corner = |c: [(f32, f32); 3]| Triangle {
        positions: c.map(|(x, z)| Vec3::new(x, 0.0, z)),
        normals: None,
        uvs: [Vec2::ZERO; 3],
        material: 0,
        tangents: None,
        colors: Some(c.map(|(x, z)| color(x, z))),
    };
    let scene = Scene {
        name: "coloured plane".into(),
        triangles: vec![
            corner([(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]),
            corner([(-1.0, -1.0), (1.0, 1.0), (1.0, -1.0)]),
        ],
        materials: vec![Material {
            base_color: [0.9, 0.8, 1.0, 1.0],
            double_sided: true,
            ..Material::default()
        }],
        ..Default::default()
    };
    let bvh = Bvh::build(&scene.triangles);
    let camera = Camera {
        up: [0.0, 0.0, -1.0],
        ..look_at(Vec3::new(0.0, 4.0, 0.0), Vec3::ZERO, 20.0)
    };
    let (w, h) = (24u32, 24u32);
    let map = EnvMap::uniform(8, 4, [0.0; 3]);
    let set = one_light(Vec3::Y, 2.0);
    let ctx = context();
    for tracer in common::tracers(&ctx) {
        let out = common::render_with(
            &ctx,
            &Job {
                scene: &scene,
                map: &map,
                lights: Some(&set),
                mode: Mode::MedianCut,
                camera,
                size: (w, h),
                spp: 64,
                transform: EnvTransform::default(),
            },
            tracer,
        );
        // 64 jittered samples average the colour's slope over the pixel:
        // about 0.1 % of noise about the centre's value.
        let mut compared = 0;
        for y in 0..h {
            for x in 0..w {
                let d = camera.ray_direction((w, h), (x as f32 + 0.5, y as f32 + 0.5));
                let Some(hit) = bvh.intersect(Vec3::from(camera.eye), d, 0.0, f32::INFINITY) else {
                    continue;
                };
                let got = out.image.pixel(x, y);
                if got[3] < 1.0 {
                    continue; // the plane's edge crosses the pixel
                }
                let original = bvh.order[hit.bvh_triangle as usize] as usize;
                let expected =
                    scene.albedo(original, hit.b1, hit.b2) * (2.0 / std::f32::consts::PI);
                for c in 0..3 {
                    assert!(
                        (got[c] - expected[c]).abs() < 0.01 * expected[c],
                        "{tracer}: pixel ({x}, {y}) GPU {got:?} vs CPU {expected}"
                    );
                }
                compared += 1;
            }
        }
        assert!(compared > 200, "compared {compared} pixels");
    }
}
