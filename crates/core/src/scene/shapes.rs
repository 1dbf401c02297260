//! Builders of simple geometry and the built-in scene (made by our own
//! code), for the default render and for tests.

use glam::{Mat4, Vec2, Vec3};

use super::{Camera, Material, Scene, Triangle};

/// A UV sphere.
pub fn sphere(
    centre: Vec3,
    radius: f32,
    segments: u32,
    rings: u32,
    material: u32,
) -> Vec<Triangle> {
    let point = |i: u32, j: u32| {
        let phi = std::f32::consts::TAU * i as f32 / segments as f32;
        let theta = std::f32::consts::PI * j as f32 / rings as f32;
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        )
    };
    let mut out = Vec::new();
    for j in 0..rings {
        for i in 0..segments {
            let n = [
                point(i, j),
                point(i + 1, j),
                point(i + 1, j + 1),
                point(i, j + 1),
            ];
            let mut push = |a: usize, b: usize, c: usize| {
                out.push(Triangle {
                    positions: [
                        centre + radius * n[a],
                        centre + radius * n[b],
                        centre + radius * n[c],
                    ],
                    normals: Some([n[a], n[b], n[c]]),
                    uvs: [Vec2::ZERO; 3],
                    material,
                    tangents: None,
                    colors: None,
                })
            };
            if j != 0 {
                push(0, 1, 2);
            }
            if j != rings - 1 {
                push(0, 2, 3);
            }
        }
    }
    out
}

/// An axis-aligned box, flat-shaded, transformed by `world`.
pub fn cuboid(world: Mat4, material: u32) -> Vec<Triangle> {
    let mut out = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::from({
                let mut a = [0.0; 3];
                a[axis] = sign;
                a
            });
            let u = Vec3::from({
                let mut a = [0.0; 3];
                a[(axis + 1) % 3] = 1.0;
                a
            });
            let v = n.cross(u);
            let c = 0.5 * n;
            let q = [
                c - 0.5 * u - 0.5 * v,
                c + 0.5 * u - 0.5 * v,
                c + 0.5 * u + 0.5 * v,
                c - 0.5 * u + 0.5 * v,
            ]
            .map(|p| world.transform_point3(p));
            out.push(quad_triangle([q[0], q[1], q[2]], material));
            out.push(quad_triangle([q[0], q[2], q[3]], material));
        }
    }
    out
}

/// A horizontal square of side `size` centred on the origin at height `y`.
pub fn ground(size: f32, y: f32, material: u32) -> Vec<Triangle> {
    let h = 0.5 * size;
    let q = [
        Vec3::new(-h, y, -h),
        Vec3::new(h, y, -h),
        Vec3::new(h, y, h),
        Vec3::new(-h, y, h),
    ];
    vec![
        quad_triangle([q[0], q[2], q[1]], material),
        quad_triangle([q[0], q[3], q[2]], material),
    ]
}

fn quad_triangle(p: [Vec3; 3], material: u32) -> Triangle {
    Triangle {
        positions: p,
        normals: None,
        uvs: [Vec2::ZERO; 3],
        material,
        tangents: None,
        colors: None,
    }
}

/// The built-in scene: a ground plane with a sphere, a box, a small sphere
/// and a pillar that shadow the ground and each other, and a camera.
pub fn default_scene() -> Scene {
    let material = |name: &str, rgb: [f32; 3]| Material {
        name: name.into(),
        base_color: [rgb[0], rgb[1], rgb[2], 1.0],
        texture: None,
        pbr: None,
        emissive: [0.0; 3],
        emissive_texture: None,
        normal_texture: None,
        ..Material::default()
    };
    let materials = vec![
        material("ground", [0.55, 0.55, 0.52]),
        material("white", [0.8, 0.8, 0.8]),
        material("red", [0.75, 0.18, 0.12]),
        material("blue", [0.15, 0.3, 0.7]),
        material("gold", [0.8, 0.6, 0.2]),
    ];
    let mut triangles = ground(14.0, 0.0, 0);
    triangles.extend(sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 64, 32, 1));
    triangles.extend(cuboid(
        Mat4::from_scale_rotation_translation(
            Vec3::splat(1.2),
            glam::Quat::from_rotation_y(0.5),
            Vec3::new(-2.3, 0.6, 0.6),
        ),
        2,
    ));
    triangles.extend(sphere(Vec3::new(1.9, 0.55, 1.2), 0.55, 48, 24, 3));
    triangles.extend(cuboid(
        Mat4::from_scale_rotation_translation(
            Vec3::new(0.5, 2.6, 0.5),
            glam::Quat::from_rotation_y(0.2),
            Vec3::new(1.6, 1.3, -1.6),
        ),
        4,
    ));
    Scene {
        name: "built-in scene".into(),
        triangles,
        materials,
        textures: Vec::new(),
        cameras: vec![Camera {
            eye: [0.6, 3.0, 7.8],
            target: [0.0, 0.8, 0.0],
            up: [0.0, 1.0, 0.0],
            yfov_deg: 40.0,
        }],
        warnings: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_is_closed_and_framed() {
        let s = default_scene();
        assert!(s.triangles.len() > 1000);
        let (min, max) = s.bounds();
        assert!(min.y >= -1e-6 && max.y > 2.0);
    }
}
