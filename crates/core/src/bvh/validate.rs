//! Walking the tree: the checks every upload makes before the GPU's
//! traversal (which ends because the BVH is a tree) is given a BVH.

use super::build::node_box;
use super::{Bvh, InvalidBvh};

impl Bvh {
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
    /// without wgpu's loop counters: mediancut_gpu::pipelines::shaders).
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
}
