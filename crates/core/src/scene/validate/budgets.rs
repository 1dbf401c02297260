//! Budgets over the whole document, checked before anything is allocated
//! from a declared size: what the importer would build must fit a machine.

use gltf::json::mesh::Mode;
use gltf::json::validation::Checked;

use super::Validator;

/// The most triangles a scene may place (every primitive times every node
/// that places its mesh): 16 M, about 2.5 GB of triangles on the CPU and
/// twice what lavapipe's textures hold.
pub const MAX_SCENE_TRIANGLES: u64 = 16 << 20;

/// The most nodes a document may have: a million (a scene of that many
/// objects is far beyond what the tracer's budgets place anyway).
pub const MAX_NODES: usize = 1 << 20;

/// The most bytes an accessor without a buffer view (all zeros, or a
/// sparse accessor's base) may decode to: 256 MiB.
pub const MAX_UNBACKED_ACCESSOR_BYTES: u64 = 256 << 20;

impl Validator<'_> {
    pub(super) fn budgets(&mut self) {
        if self.root.nodes.len() > MAX_NODES {
            self.problem(
                "nodes",
                format!(
                    "{} nodes, above the budget of {MAX_NODES}",
                    self.root.nodes.len()
                ),
            );
        }
        self.unbacked_accessors();
        self.scene_triangles();
    }

    /// An accessor with no buffer view is made of zeros (sparse values on
    /// top): nothing in the file backs its count, so it is bounded here.
    fn unbacked_accessors(&mut self) {
        for (i, a) in self.root.accessors.iter().enumerate() {
            let (Checked::Valid(component), Checked::Valid(kind)) = (&a.component_type, &a.type_)
            else {
                continue;
            };
            if a.buffer_view.is_some() {
                continue;
            }
            let element = (component.0.size() * kind.multiplicity()) as u64;
            let bytes = a.count.0.saturating_mul(element);
            if bytes > MAX_UNBACKED_ACCESSOR_BYTES {
                self.problem(
                    format!("accessors[{i}].count"),
                    format!(
                        "{} elements of {element} bytes with no bufferView would be {bytes} bytes of zeros, above the budget of {MAX_UNBACKED_ACCESSOR_BYTES}",
                        a.count.0
                    ),
                );
            }
        }
    }

    /// The triangles the scene places, counted as the importer will make
    /// them: the default scene (else the first), each node of it with a
    /// mesh, each triangle primitive of that mesh (the node graph is a
    /// forest, checked before, so the walk is linear).
    fn scene_triangles(&mut self) {
        let r = self.root;
        let scene = r.scene.map_or(0, |s| s.value());
        let Some(scene) = r.scenes.get(scene) else {
            return;
        };
        let mesh_triangles: Vec<u64> = r
            .meshes
            .iter()
            .map(|m| {
                m.primitives
                    .iter()
                    .map(|p| {
                        let vertices = match p.indices {
                            Some(i) => r.accessors.get(i.value()).map_or(0, |a| a.count.0),
                            None => p
                                .attributes
                                .iter()
                                .find(|(s, _)| {
                                    matches!(
                                        s,
                                        Checked::Valid(gltf::json::mesh::Semantic::Positions)
                                    )
                                })
                                .and_then(|(_, a)| r.accessors.get(a.value()))
                                .map_or(0, |a| a.count.0),
                        };
                        match p.mode {
                            Checked::Valid(Mode::Triangles) => vertices / 3,
                            Checked::Valid(Mode::TriangleStrip | Mode::TriangleFan) => {
                                vertices.saturating_sub(2)
                            }
                            _ => 0,
                        }
                    })
                    .fold(0u64, u64::saturating_add)
            })
            .collect();
        let mut total = 0u64;
        let mut stack: Vec<usize> = scene.nodes.iter().map(|n| n.value()).collect();
        while let Some(i) = stack.pop() {
            let Some(node) = r.nodes.get(i) else { continue };
            if let Some(m) = node.mesh {
                total = total.saturating_add(mesh_triangles.get(m.value()).copied().unwrap_or(0));
            }
            stack.extend(node.children.iter().flatten().map(|c| c.value()));
        }
        if total > MAX_SCENE_TRIANGLES {
            self.problem(
                "nodes",
                format!(
                    "the scene places {total} triangles (its meshes times the nodes that place them), above the budget of {MAX_SCENE_TRIANGLES}"
                ),
            );
        }
    }
}
