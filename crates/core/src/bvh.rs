//! A bounding volume hierarchy over triangles: a binned SAH build, the flat
//! node layout the GPU's is packed from (`mediancut_gpu::layout::pack_nodes`
//! keeps the node order and quantizes each inner node's children's boxes
//! outward), a `validate()` that walks the tree, and the CPU traversal the
//! tests compare the GPU against.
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

use crate::scene::Triangle;

/// One node of the flattened tree (packed for the GPU by `mediancut-gpu`'s
/// `layout::pack_nodes`).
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

const BINS: usize = 16;
const MAX_LEAF: usize = 4;
/// Beyond this depth splits are by median index, which bounds the depth
/// (and the GPU's traversal stack of 64) for any input.
const SAH_DEPTH_LIMIT: usize = 32;
/// The traversal stack of the GPU and CPU walkers.
pub const STACK_SIZE: usize = 64;

#[derive(Clone, Copy)]
struct Aabb {
    min: Vec3,
    max: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    fn union(&mut self, o: &Aabb) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }
    /// Half the surface area, in f64 so that huge coordinates do not overflow.
    fn half_area(&self) -> f64 {
        if self.min.x > self.max.x {
            return 0.0;
        }
        let d = (self.max - self.min).as_dvec3();
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

impl Bvh {
    /// Build with binned SAH (16 bins, leaves of up to 4 triangles).
    pub fn build(scene_triangles: &[Triangle]) -> Self {
        let n = scene_triangles.len();
        let bounds: Vec<Aabb> = scene_triangles
            .iter()
            .map(|t| {
                let mut b = Aabb::EMPTY;
                for p in t.positions {
                    b.grow(p);
                }
                b
            })
            .collect();
        let centroids: Vec<Vec3> = bounds.iter().map(|b| 0.5 * (b.min + b.max)).collect();
        let mut indices: Vec<u32> = (0..n as u32).collect();
        let mut nodes: Vec<Node> = Vec::with_capacity(2 * n.max(1));
        nodes.push(Node {
            min: [0.0; 3],
            count: 0,
            max: [0.0; 3],
            first: 0,
        });
        let mut stats = BvhStats::default();
        // (node index, start, end, depth)
        let mut work = vec![(0usize, 0usize, n, 0usize)];
        while let Some((node, start, end, depth)) = work.pop() {
            let mut b = Aabb::EMPTY;
            let mut cb = Aabb::EMPTY;
            for &i in &indices[start..end] {
                b.union(&bounds[i as usize]);
                cb.grow(centroids[i as usize]);
            }
            if start == end {
                // Only an empty scene (traversal visits its root and leaves).
                b = Aabb {
                    min: Vec3::ZERO,
                    max: Vec3::ZERO,
                };
            }
            nodes[node].min = b.min.to_array();
            nodes[node].max = b.max.to_array();
            stats.max_depth = stats.max_depth.max(depth);
            let count = end - start;
            let split = if count <= 1 {
                None
            } else if depth >= SAH_DEPTH_LIMIT {
                Some(start + count / 2)
            } else {
                sah_split(&mut indices[start..end], &bounds, &centroids, &b, &cb)
                    .map(|m| start + m)
                    .or_else(|| (count > MAX_LEAF).then_some(start + count / 2))
            };
            match split {
                None => {
                    nodes[node].count = count as u32;
                    nodes[node].first = start as u32;
                    stats.leaves += 1;
                    stats.max_leaf_triangles = stats.max_leaf_triangles.max(count);
                    // An empty leaf must not read as an inner node.
                    if count == 0 {
                        nodes[node].count = 0;
                        nodes[node].first = u32::MAX;
                    }
                }
                Some(mid) => {
                    let left = nodes.len();
                    nodes[node].count = 0;
                    nodes[node].first = left as u32;
                    let blank = nodes[node];
                    nodes.push(blank);
                    nodes.push(blank);
                    work.push((left + 1, mid, end, depth + 1));
                    work.push((left, start, mid, depth + 1));
                }
            }
        }
        stats.nodes = nodes.len();
        let triangles = indices
            .iter()
            .map(|&i| scene_triangles[i as usize].positions)
            .collect();
        let mut bvh = Bvh {
            nodes,
            triangles,
            order: indices,
            stats,
        };
        bvh.stats.sah_cost = bvh.sah_cost();
        bvh
    }

    fn sah_cost(&self) -> f64 {
        let root = node_box(&self.nodes[0]).half_area();
        if root <= 0.0 || self.triangles.is_empty() {
            return 0.0;
        }
        self.nodes
            .iter()
            .map(|n| {
                let a = node_box(n).half_area() / root;
                if n.count == 0 { a } else { a * n.count as f64 }
            })
            .sum()
    }

    /// Walk the tree: every node reached exactly once, children inside their
    /// parents, every triangle in exactly one leaf and inside its leaf's box.
    pub fn validate(&self) -> Result<(), InvalidBvh> {
        self.check().map_err(InvalidBvh)
    }

    /// The part of [`Bvh::validate`] that a traversal's termination and its
    /// reads depend on, cheap enough to run before every upload: from the
    /// root, every child index and leaf range in range and no node reached
    /// twice (no cycle, no shared child), so that a traversal visits each
    /// node at most once. The GPU kernels rely on it (their loops run
    /// without wgpu's loop counters: mediancut_gpu::shaders).
    pub fn validate_tree(&self) -> Result<(), InvalidBvh> {
        let n = self.nodes.len();
        let fail = |m: String| Err(InvalidBvh(m));
        if n == 0 {
            return fail("no root node".into());
        }
        let mut reached = vec![false; n];
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            if std::mem::replace(&mut reached[i], true) {
                return fail(format!("node {i} is reached twice"));
            }
            let node = &self.nodes[i];
            if node.count > 0 {
                let end = node.first as usize + node.count as usize;
                if node.first == u32::MAX || end > self.triangles.len() {
                    return fail(format!("leaf {i} references triangles past the end"));
                }
            } else if node.first == u32::MAX {
                // The empty tree's root: traversal visits it and leaves.
            } else {
                let first = node.first as usize;
                if first + 1 >= n {
                    return fail(format!(
                        "node {i}: children {first}, {} out of range ({n} nodes)",
                        first + 1
                    ));
                }
                stack.extend([first, first + 1]);
            }
        }
        Ok(())
    }

    fn check(&self) -> Result<(), String> {
        self.validate_tree().map_err(|e| e.0)?;
        let n = self.nodes.len();
        let mut reached = vec![0u32; n];
        let mut triangle_seen = vec![0u32; self.triangles.len()];
        let mut stack = vec![0usize];
        if self.triangles.is_empty() {
            return if n == 1 {
                Ok(())
            } else {
                Err(format!("empty scene with {n} nodes"))
            };
        }
        while let Some(i) = stack.pop() {
            if i >= n {
                return Err(format!("node index {i} out of range ({n} nodes)"));
            }
            reached[i] += 1;
            let node = &self.nodes[i];
            let b = node_box(node);
            if node.count == 0 {
                for c in [node.first as usize, node.first as usize + 1] {
                    let child = self
                        .nodes
                        .get(c)
                        .ok_or(format!("node {i}: child {c} out of range"))?;
                    let cb = node_box(child);
                    if cb.min.cmplt(b.min).any() || cb.max.cmpgt(b.max).any() {
                        return Err(format!("node {c} is not inside its parent {i}"));
                    }
                    stack.push(c);
                }
            } else {
                let (first, count) = (node.first as usize, node.count as usize);
                if first + count > self.triangles.len() {
                    return Err(format!("leaf {i} references triangles past the end"));
                }
                for t in first..first + count {
                    triangle_seen[t] += 1;
                    for p in self.triangles[t] {
                        if p.cmplt(b.min).any() || p.cmpgt(b.max).any() {
                            return Err(format!("triangle {t} pokes out of leaf {i}"));
                        }
                    }
                }
            }
        }
        if let Some(i) = reached.iter().position(|&r| r != 1) {
            return Err(format!("node {i} reached {} times", reached[i]));
        }
        if let Some(t) = triangle_seen.iter().position(|&s| s != 1) {
            return Err(format!("triangle {t} is in {} leaves", triangle_seen[t]));
        }
        let mut sorted = self.order.clone();
        sorted.sort_unstable();
        if sorted.iter().enumerate().any(|(i, &o)| i as u32 != o) {
            return Err("the triangle order is not a permutation".into());
        }
        Ok(())
    }

    /// The closest hit with `t` in `(t_min, t_max)`.
    pub fn intersect(&self, origin: Vec3, direction: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        let inv = safe_inverse(direction);
        // An empty scene has a root with no triangles (the GPU visits it and
        // leaves, first being NO_HIT).
        if self.triangles.is_empty()
            || slab(&self.nodes[0], origin, inv, t_min, t_max) == f32::INFINITY
        {
            return None;
        }
        let mut best: Option<Hit> = None;
        let mut t_far = t_max;
        // Each pushed node with its entry distance: a pop skips the nodes
        // that begin beyond the closest hit found since the push.
        let mut stack = [(0u32, 0f32); STACK_SIZE];
        let mut sp = 0usize;
        let mut node = 0u32;
        loop {
            let n = &self.nodes[node as usize];
            if n.count > 0 {
                for i in n.first..n.first + n.count {
                    if let Some((t, b1, b2)) = intersect_triangle(
                        &self.triangles[i as usize],
                        origin,
                        direction,
                        t_min,
                        t_far,
                    ) {
                        t_far = t;
                        best = Some(Hit {
                            t,
                            bvh_triangle: i,
                            b1,
                            b2,
                        });
                    }
                }
            } else {
                let (a, b) = (n.first, n.first + 1);
                let ta = slab(&self.nodes[a as usize], origin, inv, t_min, t_far);
                let tb = slab(&self.nodes[b as usize], origin, inv, t_min, t_far);
                let (near, far, t_near, t_farther) = if ta <= tb {
                    (a, b, ta, tb)
                } else {
                    (b, a, tb, ta)
                };
                if t_near < f32::INFINITY {
                    if t_farther < f32::INFINITY && sp < STACK_SIZE {
                        stack[sp] = (far, t_farther);
                        sp += 1;
                    }
                    node = near;
                    continue;
                }
            }
            match stack[..sp].iter().rposition(|&(_, t)| t < t_far) {
                Some(k) => {
                    node = stack[k].0;
                    sp = k;
                }
                None => break,
            }
        }
        best
    }

    /// Whether anything lies along the ray with `t` in `(t_min, t_max)`.
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_min: f32, t_max: f32) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let inv = safe_inverse(direction);
        if slab(&self.nodes[0], origin, inv, t_min, t_max) == f32::INFINITY {
            return false;
        }
        // As bvh.wgsl: children tested at their parent, the nearer hit one
        // visited next, the other pushed only if hit too.
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0usize;
        let mut node = 0u32;
        loop {
            let n = &self.nodes[node as usize];
            let mut descended = false;
            if n.count > 0 {
                for i in n.first..n.first + n.count {
                    if intersect_triangle(
                        &self.triangles[i as usize],
                        origin,
                        direction,
                        t_min,
                        t_max,
                    )
                    .is_some()
                    {
                        return true;
                    }
                }
            } else {
                let (a, b) = (n.first, n.first + 1);
                let ta = slab(&self.nodes[a as usize], origin, inv, t_min, t_max);
                let tb = slab(&self.nodes[b as usize], origin, inv, t_min, t_max);
                let (near, far) = if ta <= tb { (a, b) } else { (b, a) };
                if ta.min(tb) < f32::INFINITY {
                    if ta.max(tb) < f32::INFINITY && sp < STACK_SIZE {
                        stack[sp] = far;
                        sp += 1;
                    }
                    node = near;
                    descended = true;
                }
            }
            if !descended {
                if sp == 0 {
                    return false;
                }
                sp -= 1;
                node = stack[sp];
            }
        }
    }
}

fn node_box(n: &Node) -> Aabb {
    Aabb {
        min: Vec3::from(n.min),
        max: Vec3::from(n.max),
    }
}

/// Binned SAH over all three centroid axes; returns the
/// partition point within `indices`, or `None` when a leaf is cheaper.
fn sah_split(
    indices: &mut [u32],
    bounds: &[Aabb],
    centroids: &[Vec3],
    b: &Aabb,
    cb: &Aabb,
) -> Option<usize> {
    let count = indices.len();
    let extent = cb.max - cb.min;
    let parent_area = b.half_area();
    let mut best: Option<(f64, usize, usize)> = None; // (cost, axis, first bin on the right)
    for axis in 0..3 {
        // Skip flat (or NaN) extents: nothing to bin.
        if extent[axis].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        let lo = cb.min[axis];
        let scale = BINS as f32 / extent[axis];
        let bin_of = |c: Vec3| (((c[axis] - lo) * scale) as usize).min(BINS - 1);
        let mut bins = [(Aabb::EMPTY, 0usize); BINS];
        for &i in indices.iter() {
            let k = bin_of(centroids[i as usize]);
            bins[k].0.union(&bounds[i as usize]);
            bins[k].1 += 1;
        }
        // Sweep from the right, then from the left.
        let mut right_area = [0.0f64; BINS];
        let mut right_count = [0usize; BINS];
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        for k in (1..BINS).rev() {
            acc.union(&bins[k].0);
            n += bins[k].1;
            right_area[k] = acc.half_area();
            right_count[k] = n;
        }
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        for k in 0..BINS - 1 {
            acc.union(&bins[k].0);
            n += bins[k].1;
            if n == 0 || right_count[k + 1] == 0 {
                continue;
            }
            let cost = 1.0
                + (acc.half_area() * n as f64 + right_area[k + 1] * right_count[k + 1] as f64)
                    / parent_area.max(f64::MIN_POSITIVE);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, k + 1));
            }
        }
    }
    let (cost, axis, best_k) = best?;
    if cost >= count as f64 && count <= MAX_LEAF {
        return None;
    }
    // Partition by the same binning used to cost the split.
    let lo = cb.min[axis];
    let scale = BINS as f32 / extent[axis];
    let mut left = 0;
    for i in 0..count {
        let k = (((centroids[indices[i] as usize][axis] - lo) * scale) as usize).min(BINS - 1);
        if k < best_k {
            indices.swap(i, left);
            left += 1;
        }
    }
    (left > 0 && left < count).then_some(left)
}

fn safe_inverse(d: Vec3) -> Vec3 {
    // As the WGSL: components below 1e-20 in magnitude become +-1e-20 (+ for zero).
    let fix = |x: f32| {
        if x.abs() >= 1e-20 {
            x
        } else if x >= 0.0 {
            1e-20
        } else {
            -1e-20
        }
    };
    Vec3::ONE / Vec3::new(fix(d.x), fix(d.y), fix(d.z))
}

/// Entry distance of the ray into the node's box, or infinity on a miss.
#[inline]
fn slab(n: &Node, origin: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> f32 {
    let t0 = (Vec3::from(n.min) - origin) * inv;
    let t1 = (Vec3::from(n.max) - origin) * inv;
    let near = t0.min(t1).max_element().max(t_min);
    let far = t0.max(t1).min_element().min(t_max);
    if near <= far { near } else { f32::INFINITY }
}

/// Moller-Trumbore, exactly as the WGSL does it: `(t, b1, b2)`.
#[inline]
pub fn intersect_triangle(
    tri: &TrianglePositions,
    origin: Vec3,
    direction: Vec3,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let p = direction.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = origin - tri[0];
    let b1 = s.dot(p) * inv_det;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let q = s.cross(e1);
    let b2 = direction.dot(q) * inv_det;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    (t > t_min && t < t_max).then_some((t, b1, b2))
}

/// Brute force over all triangles, for tests of the tree.
pub fn intersect_brute_force(
    triangles: &[TrianglePositions],
    origin: Vec3,
    direction: Vec3,
    t_min: f32,
    t_max: f32,
) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let mut t_far = t_max;
    for (i, tri) in triangles.iter().enumerate() {
        if let Some((t, b1, b2)) = intersect_triangle(tri, origin, direction, t_min, t_far) {
            t_far = t;
            best = Some(Hit {
                t,
                bvh_triangle: i as u32,
                b1,
                b2,
            });
        }
    }
    best
}

/// The diagonal of the root's box, in f64 (it scales the shadow-ray offset).
pub fn diagonal(bvh: &Bvh) -> f64 {
    let b = node_box(&bvh.nodes[0]);
    if b.min.x > b.max.x {
        0.0
    } else {
        (b.max.as_dvec3() - b.min.as_dvec3()).length()
    }
}
