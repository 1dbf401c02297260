//! The CPU traversal, the twin of bvh.wgsl (the same slab test, the same
//! Moller-Trumbore, the same order), which the tests compare the GPU
//! against ray by ray; and a brute-force test of every triangle.

use glam::Vec3;

use super::{Bvh, Hit, Node, STACK_SIZE, TrianglePositions};

impl Bvh {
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
