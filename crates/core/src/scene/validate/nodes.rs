//! The node graph (a forest) and the cameras.

use super::Validator;

impl Validator<'_> {
    /// Every node has at most one parent, no node is its own ancestor, and
    /// a scene's root nodes have no parent.
    pub(super) fn node_forest(&mut self) {
        let nodes = &self.root.nodes;
        let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
        for (i, n) in nodes.iter().enumerate() {
            for c in n.children.iter().flatten() {
                let c = c.value();
                if let Some(p) = parent[c] {
                    self.problem(
                        format!("nodes[{i}].children"),
                        format!(
                            "node {c} already has the parent {p}: the node graph must be a forest"
                        ),
                    );
                    return;
                }
                parent[c] = Some(i);
            }
        }
        // Walk up from each node, marking the walk; a walk that meets its
        // own marks is a cycle, one that meets an earlier walk's (or a
        // root) is done. Each node is walked through once: linear.
        const UNSEEN: usize = usize::MAX;
        let mut walk = vec![UNSEEN; nodes.len()];
        for start in 0..nodes.len() {
            let mut at = start;
            while walk[at] == UNSEEN {
                walk[at] = start;
                match parent[at] {
                    Some(p) => at = p,
                    None => break,
                }
            }
            if walk[at] == start && parent[at].is_some() {
                self.problem(
                    format!("nodes[{at}]"),
                    "is its own ancestor: the node graph has a cycle",
                );
                return;
            }
        }
        for (i, s) in self.root.scenes.iter().enumerate() {
            for (j, n) in s.nodes.iter().enumerate() {
                if let Some(p) = parent[n.value()] {
                    self.problem(
                        format!("scenes[{i}].nodes[{j}]"),
                        format!(
                            "node {} is a root of the scene but a child of node {p}",
                            n.value()
                        ),
                    );
                }
            }
        }
    }

    pub(super) fn cameras(&mut self) {
        for (i, c) in self.root.cameras.iter().enumerate() {
            if let Some(p) = &c.perspective {
                let ok_fov = p.yfov.is_finite() && p.yfov > 0.0 && p.yfov < std::f32::consts::PI;
                if !ok_fov {
                    self.problem(
                        format!("cameras[{i}].perspective.yfov"),
                        format!("{} is not an angle between 0 and pi radians", p.yfov),
                    );
                }
                if !(p.znear.is_finite() && p.znear > 0.0) {
                    self.problem(
                        format!("cameras[{i}].perspective.znear"),
                        format!("{} must be above 0", p.znear),
                    );
                }
                if let Some(far) = p.zfar
                    && (far.is_nan() || far <= p.znear)
                {
                    self.problem(
                        format!("cameras[{i}].perspective.zfar"),
                        format!("{far} must be above znear {}", p.znear),
                    );
                }
                if let Some(a) = p.aspect_ratio
                    && !(a.is_finite() && a > 0.0)
                {
                    self.problem(
                        format!("cameras[{i}].perspective.aspectRatio"),
                        format!("{a} must be above 0"),
                    );
                }
            }
            if let Some(o) = &c.orthographic
                && !(o.xmag != 0.0 && o.ymag != 0.0 && o.zfar > o.znear && o.znear >= 0.0)
            {
                self.problem(
                    format!("cameras[{i}].orthographic"),
                    "needs non-zero xmag and ymag and 0 <= znear < zfar",
                );
            }
        }
    }
}
