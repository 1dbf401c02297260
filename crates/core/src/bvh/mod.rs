//! A bounding volume hierarchy over triangles: a binned SAH build that
//! writes the flat node layout the GPU's is packed from (`build`;
//! `mediancut_gpu::pack::pack_nodes` keeps the node order and quantizes each
//! inner node's children's boxes outward), a `validate()` that walks the
//! tree (`validate`), and the CPU traversal the tests compare the GPU
//! against (`traverse`).
//!
//! Our own builder rather than a crate: the node order is the one the WGSL
//! traversal walks (below), the build is ~200 lines, and it lets the CPU and
//! GPU share every detail of the ray-triangle test.
//!
//! Layout: `Node { min: vec3f, count: u32, max: vec3f, first: u32 }`, 32
//! bytes. `count == 0` marks an inner node whose children are `first` and
//! `first + 1`; a leaf holds triangles `first .. first + count` of
//! [`Bvh::triangles`] (the scene's triangles reordered; [`Bvh::order`] maps
//! back). The root is node 0.

use glam::Vec3;

mod build;
mod traverse;
mod validate;

use build::node_box;

pub use traverse::{intersect_brute_force, intersect_triangle};

/// One node of the flattened tree (packed for the GPU by `mediancut-gpu`'s
/// `pack::pack_nodes`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    pub min: [f32; 3],
    pub count: u32,
    pub max: [f32; 3],
    pub first: u32,
}

/// Triangle vertices in BVH order.
pub type TrianglePositions = [Vec3; 3];

/// What [`Bvh::validate`] found wrong.
#[derive(Debug, thiserror::Error)]
#[error("invalid BVH: {0}")]
pub struct InvalidBvh(pub String);

/// How the tree came out: for `--stats` and for judging a build.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct BvhStats {
    pub nodes: usize,
    pub leaves: usize,
    pub max_depth: usize,
    pub max_leaf_triangles: usize,
    /// Expected cost of a random ray by the surface area heuristic, in units
    /// of one triangle test (a node visit costs 1 as well).
    pub sah_cost: f64,
}

#[derive(Debug, Clone)]
pub struct Bvh {
    pub nodes: Vec<Node>,
    /// Triangle positions in the order leaves reference them.
    pub triangles: Vec<TrianglePositions>,
    /// `order[i]` is the index in the scene of BVH triangle `i`.
    pub order: Vec<u32>,
    pub stats: BvhStats,
}

/// A ray hit: distance, the scene's triangle index, barycentrics of vertices 1 and 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Index into the BVH's triangle order.
    pub bvh_triangle: u32,
    pub b1: f32,
    pub b2: f32,
}

/// The traversal stack of the GPU and CPU walkers.
pub const STACK_SIZE: usize = 64;

/// The diagonal of the root's box, in f64 (it scales the shadow-ray offset).
pub fn diagonal(bvh: &Bvh) -> f64 {
    let b = node_box(&bvh.nodes[0]);
    if b.min.x > b.max.x {
        0.0
    } else {
        (b.max.as_dvec3() - b.min.as_dvec3()).length()
    }
}
