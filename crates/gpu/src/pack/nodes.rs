//! BVH nodes in their GPU form: each inner node's children's boxes
//! quantized to 8 bits per bound and axis.

use crate::abi::{GpuNode, NO_HIT};

/// The GPU form of a BVH (`mediancut_core::bvh`, whose node order it keeps):
/// each inner node's children's boxes quantized outward, on a grid of a
/// power-of-two step per axis spanning the node's own box, so that every
/// decoded box (computed as the shader does, origin + q x step, exact but
/// for one rounding) contains the exact one. Rays then find the same hits
/// as with the exact boxes (but for ties between triangles at exactly the
/// same distance); they may visit a few more nodes.
///
/// # Panics
/// On a leaf of 256 triangles or more (the builder makes at most 4), or,
/// in debug builds, a child outside its parent's box.
pub fn pack_nodes(nodes: &[mediancut_core::bvh::Node]) -> Vec<GpuNode> {
    nodes
        .iter()
        .map(|n| {
            assert!(n.count < 256, "a leaf of {} triangles", n.count);
            if n.count > 0 || n.first == NO_HIT {
                return GpuNode {
                    origin: [0.0; 3],
                    scale: n.count << 24,
                    boxes: [0; 3],
                    first: n.first,
                };
            }
            let children = [&nodes[n.first as usize], &nodes[n.first as usize + 1]];
            let mut scale = 0;
            let mut bytes = [0u8; 12];
            for axis in 0..3 {
                let origin = n.min[axis];
                let exponent = step_exponent(origin, n.max[axis]);
                let step = quantization_step(exponent);
                let decoded = |q: u32| origin + q as f32 * step;
                scale |= exponent << (8 * axis);
                for (c, child) in children.iter().enumerate() {
                    let (lo, hi) = (child.min[axis], child.max[axis]);
                    debug_assert!(
                        lo >= n.min[axis] && hi <= n.max[axis],
                        "a child outside its parent"
                    );
                    let mut q_lo = ((lo - origin) / step).floor().clamp(0.0, 255.0) as u32;
                    while q_lo > 0 && decoded(q_lo) > lo {
                        q_lo -= 1;
                    }
                    let mut q_hi = ((hi - origin) / step).ceil().clamp(0.0, 255.0) as u32;
                    while q_hi < 255 && decoded(q_hi) < hi {
                        q_hi += 1;
                    }
                    bytes[6 * c + axis] = q_lo as u8;
                    bytes[6 * c + 3 + axis] = q_hi as u8;
                }
            }
            let word = |k: usize| {
                u32::from_le_bytes([
                    bytes[4 * k],
                    bytes[4 * k + 1],
                    bytes[4 * k + 2],
                    bytes[4 * k + 3],
                ])
            };
            GpuNode {
                origin: n.min,
                scale,
                boxes: [word(0), word(1), word(2)],
                first: n.first,
            }
        })
        .collect()
}

/// The step of a biased exponent: 2^(exponent - 127), as the shader makes it
/// (child_boxes in bvh.wgsl: the exponent bits of an f32).
fn quantization_step(exponent: u32) -> f32 {
    f32::from_bits(exponent << 23)
}

/// The biased exponent of the smallest power-of-two step with which 255
/// steps from `min` reach `max` in f32 arithmetic (at least 1: a normal
/// step, which a flat axis also gets).
fn step_exponent(min: f32, max: f32) -> u32 {
    let extent = (max - min).max(0.0);
    let mut exponent = if !extent.is_finite() {
        254
    } else if extent > 0.0 {
        ((extent / 255.0).log2().ceil() as i32 + 127).clamp(1, 254) as u32
    } else {
        1
    };
    while exponent < 254 && min + 255.0 * quantization_step(exponent) < max {
        exponent += 1;
    }
    exponent
}

#[cfg(test)]
mod tests {
    use super::*;
    use mediancut_core::bvh::{Bvh, Node};

    /// A node's children's boxes as the shader decodes them (child_boxes
    /// in bvh.wgsl): origin + q x step, per axis.
    fn decoded(n: &GpuNode) -> [([f32; 3], [f32; 3]); 2] {
        let bytes: Vec<u8> = n.boxes.iter().flat_map(|w| w.to_le_bytes()).collect();
        let value = |byte: usize, axis: usize| {
            let step = quantization_step((n.scale >> (8 * axis)) & 255);
            n.origin[axis] + bytes[byte] as f32 * step
        };
        let corner = |first: usize| std::array::from_fn(|axis| value(first + axis, axis));
        [(corner(0), corner(3)), (corner(6), corner(9))]
    }

    fn check(nodes: &[Node]) -> f64 {
        let packed = pack_nodes(nodes);
        assert_eq!(packed.len(), nodes.len());
        let mut growth = 0.0f64;
        let mut inner = 0;
        for (n, p) in nodes.iter().zip(&packed) {
            assert_eq!(p.first, n.first);
            assert_eq!(p.scale >> 24, n.count);
            if n.count > 0 || n.first == u32::MAX {
                continue;
            }
            inner += 1;
            for (c, (lo, hi)) in decoded(p).iter().enumerate() {
                let exact = &nodes[n.first as usize + c];
                for axis in 0..3 {
                    assert!(
                        lo[axis] <= exact.min[axis] && hi[axis] >= exact.max[axis],
                        "{lo:?}..{hi:?} must hold {exact:?}"
                    );
                    let extent = (n.max[axis] - n.min[axis]) as f64;
                    if extent > 0.0 {
                        let slack = (exact.min[axis] - lo[axis]) as f64
                            + (hi[axis] - exact.max[axis]) as f64;
                        growth = growth.max(slack / extent);
                    }
                }
            }
        }
        assert!(inner > 0);
        growth
    }

    #[test]
    fn quantized_child_boxes_hold_the_exact_ones_and_stay_tight() {
        let scene = mediancut_core::scene::default_scene();
        let growth = check(&Bvh::build(&scene.triangles).nodes);
        // Each bound moves out by less than two steps of a grid whose 255
        // steps span at most twice the parent's extent.
        assert!(
            growth < 4.0 / 255.0,
            "boxes grew by {growth} of their parent"
        );
    }

    #[test]
    fn quantization_survives_extreme_and_flat_boxes() {
        let node = |min: [f32; 3], max: [f32; 3], count, first| Node {
            min,
            count,
            max,
            first,
        };
        for (lo, hi) in [
            (-1e30f32, 1e30f32),
            (1e6, 1e6 + 1.0),
            (-3.0, -3.0),
            (0.0, 1e-30),
            (12345.678, 12345.679),
        ] {
            let mid = lo + (hi - lo) * 0.37;
            let nodes = [
                node([lo, 0.0, lo], [hi, 0.0, hi], 0, 1),
                node([lo, 0.0, lo], [mid, 0.0, hi], 1, 0),
                node([mid, 0.0, lo], [hi, 0.0, mid], 1, 1),
            ];
            check(&nodes);
        }
    }
}
