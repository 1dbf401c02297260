//! The BVH: valid trees and traversal equal to brute force, on real-ish and
//! degenerate inputs.

use crate::common;

use common::Pcg;
use glam::{Vec2, Vec3};
use mediancut_core::bvh::{Bvh, intersect_brute_force};
use mediancut_core::scene::{Triangle, default_scene, shapes};

fn tri(p: [Vec3; 3]) -> Triangle {
    Triangle {
        positions: p,
        normals: None,
        uvs: [Vec2::ZERO; 3],
        material: 0,
        tangents: None,
        colors: None,
    }
}

/// Random rays aimed at the scene's bounds; CPU traversal equals brute force.
fn check_traversal(triangles: &[Triangle], rays: usize, seed: u64) {
    let bvh = Bvh::build(triangles);
    bvh.validate().unwrap();
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for t in triangles {
        for p in t.positions {
            min = min.min(p);
            max = max.max(p);
        }
    }
    let centre = 0.5 * (min + max);
    let radius = 0.5 * (max - min).length().max(1e-30);
    let mut rng = Pcg::new(seed);
    let mut hits = 0;
    for _ in 0..rays {
        let o = centre + rng.unit_vector().as_vec3() * radius * 2.0;
        let target = centre + rng.unit_vector().as_vec3() * radius * 0.7;
        let d = (target - o).normalize();
        let got = bvh.intersect(o, d, 0.0, f32::INFINITY);
        let want = intersect_brute_force(&bvh.triangles, o, d, 0.0, f32::INFINITY);
        match (got, want) {
            (Some(g), Some(w)) => {
                // Overlapping coplanar triangles may tie to within rounding.
                assert!(
                    (g.t - w.t).abs() <= 1e-5 * w.t.abs(),
                    "distance {} vs {}",
                    g.t,
                    w.t
                );
                if (g.t - w.t).abs() > 0.0 {
                    assert_ne!(g.bvh_triangle, w.bvh_triangle);
                }
                hits += 1;
            }
            (None, None) => {}
            other => panic!("traversal {other:?}"),
        }
        assert_eq!(bvh.occluded(o, d, 0.0, f32::INFINITY), want.is_some());
    }
    assert!(
        rays < 10 || hits > 0,
        "no ray hit anything: the test aims badly"
    );
}

#[test]
fn default_scene_tree_is_valid_and_traversal_matches_brute_force() {
    let scene = default_scene();
    check_traversal(&scene.triangles, 3000, 1);
    let bvh = Bvh::build(&scene.triangles);
    assert!(
        bvh.stats.max_depth < 40 && bvh.stats.max_leaf_triangles <= 4,
        "{:?}",
        bvh.stats
    );
}

#[test]
fn degenerate_scenes() {
    // Empty.
    let empty = Bvh::build(&[]);
    empty.validate().unwrap();
    assert!(
        empty
            .intersect(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY)
            .is_none()
    );
    assert!(!empty.occluded(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY));
    // One triangle.
    let one = [tri([
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ])];
    check_traversal(&one, 500, 2);
    // All triangles identical.
    let same = vec![one[0]; 1000];
    check_traversal(&same, 300, 3);
    // Coplanar, overlapping triangles.
    let mut rng = Pcg::new(4);
    let coplanar: Vec<Triangle> = (0..500)
        .map(|_| {
            let c = Vec3::new(rng.next_f32() * 4.0, rng.next_f32() * 4.0, 0.0);
            tri([
                c,
                c + Vec3::new(1.0, 0.0, 0.0),
                c + Vec3::new(0.0, 1.0, 0.0),
            ])
        })
        .collect();
    check_traversal(&coplanar, 1000, 5);
    // Huge and tiny coordinates.
    for scale in [1e-12f32, 1e9] {
        let scaled: Vec<Triangle> = shapes::sphere(Vec3::splat(3.0 * scale), scale, 24, 12, 0);
        check_traversal(&scaled, 1000, 6);
    }
    // Degenerate (zero-area) triangles among real ones.
    let mut mixed = shapes::sphere(Vec3::ZERO, 1.0, 16, 8, 0);
    mixed.push(tri([Vec3::ZERO; 3]));
    mixed.push(tri([Vec3::ZERO, Vec3::X, Vec3::X * 2.0]));
    check_traversal(&mixed, 1000, 7);
}

#[test]
fn a_bvh_that_is_not_a_tree_is_refused_without_walking_forever() {
    let scene = mediancut_core::scene::default_scene();
    let good = Bvh::build(&scene.triangles);
    good.validate_tree().unwrap();
    let root_first = good.nodes[0].first as usize;
    assert_eq!(
        good.nodes[0].count, 0,
        "the default scene's root is an inner node"
    );
    // A child pointing back at the root: a cycle.
    let mut cycle = good.clone();
    let inner = (root_first..cycle.nodes.len())
        .find(|&i| cycle.nodes[i].count == 0)
        .unwrap();
    cycle.nodes[inner].first = 0;
    let err = cycle.validate_tree().unwrap_err().to_string();
    assert!(err.contains("reached twice"), "{err}");
    assert!(cycle.validate().is_err());
    // Children past the end, and a leaf past the triangles.
    let mut out = good.clone();
    out.nodes[0].first = out.nodes.len() as u32 - 1;
    assert!(
        out.validate_tree()
            .unwrap_err()
            .to_string()
            .contains("out of range")
    );
    let mut leaf = good.clone();
    let l = leaf.nodes.iter().position(|n| n.count > 0).unwrap();
    leaf.nodes[l].first = leaf.triangles.len() as u32;
    assert!(
        leaf.validate_tree()
            .unwrap_err()
            .to_string()
            .contains("past the end")
    );
    Bvh::build(&[]).validate_tree().unwrap();
}
