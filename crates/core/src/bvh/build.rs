//! The binned SAH build. It writes the flat layout directly: each node's
//! two children are pushed side by side as the node is split (depth first,
//! the left subtree first), so there is no separate flattening pass.

use glam::Vec3;

use super::{Bvh, BvhStats, Node};
use crate::scene::Triangle;

const BINS: usize = 16;

const MAX_LEAF: usize = 4;

/// Beyond this depth splits are by median index, which bounds the depth
/// (and the GPU's traversal stack of 64) for any input.
const SAH_DEPTH_LIMIT: usize = 32;

#[derive(Clone, Copy)]
pub(super) struct Aabb {
    pub(super) min: Vec3,
    pub(super) max: Vec3,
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
}

pub(super) fn node_box(n: &Node) -> Aabb {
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
