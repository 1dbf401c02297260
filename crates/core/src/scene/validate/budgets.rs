//! Budgets over the whole document, checked before anything is allocated
//! from a declared size: what the importer would build must fit a machine.

use gltf::json::mesh::Mode;
use gltf::json::validation::Checked;

use super::Validator;

/// The most nodes a document may have: a million (a scene of that many
/// objects is far beyond what the tracer's budgets place anyway).
pub const MAX_NODES: usize = 1 << 20;

/// What loading one scene may take, each budget checked before anything
/// is allocated from a declared size, all derived from one memory ceiling
/// (`--max-memory`). At the default 8 GiB they are: 16 M triangles (about
/// 2.5 GB on the CPU, twice what lavapipe's textures hold), 4 GiB of
/// decoded textures, 4 GiB of external buffer files, 2 GiB of
/// EXT_meshopt_compression fallbacks, 256 MiB for one accessor without a
/// buffer view, and a million nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budgets {
    /// The ceiling the others come from, in bytes.
    pub memory: u64,
    /// Every primitive times every node that places its mesh.
    pub triangles: u64,
    /// Each image decoded (4 bytes a texel) plus each material's use of
    /// one (its packed mip chain).
    pub texture_bytes: u64,
    /// External buffer files together (read whole).
    pub external_buffer_bytes: u64,
    /// EXT_meshopt_compression's fallback buffers together (allocated,
    /// then decoded into).
    pub decoded_bytes: u64,
    /// One accessor without a buffer view (zeros, or a sparse accessor's base).
    pub unbacked_accessor_bytes: u64,
    pub nodes: usize,
}

impl Budgets {
    /// The default ceiling: 8 GiB, which fits a laptop.
    pub const DEFAULT_MEMORY: u64 = 8 << 30;

    /// The budgets for `memory` bytes: half for textures, half for buffer
    /// files, a quarter for decoded buffers, 512 bytes a triangle (its
    /// record, corners and BVH share), a 32nd for one unbacked accessor.
    pub fn for_memory(memory: u64) -> Self {
        Budgets {
            memory,
            triangles: memory / 512,
            texture_bytes: memory / 2,
            external_buffer_bytes: (memory / 2).min(crate::files::MAX_FILE_BYTES),
            decoded_bytes: memory / 4,
            unbacked_accessor_bytes: memory / 32,
            nodes: MAX_NODES,
        }
    }

    /// "above the budget of N (for M of memory: --max-memory)".
    pub(super) fn above(&self, budget: impl std::fmt::Display) -> String {
        format!(
            "above the budget of {budget} (for {} of memory: --max-memory)",
            human_bytes(self.memory)
        )
    }
}

impl Default for Budgets {
    fn default() -> Self {
        Self::for_memory(Self::DEFAULT_MEMORY)
    }
}

/// Bytes as the largest binary unit that divides them, or in bytes.
pub fn human_bytes(bytes: u64) -> String {
    for (shift, unit) in [(40, "TiB"), (30, "GiB"), (20, "MiB"), (10, "KiB")] {
        if bytes >= 1 << shift && bytes.is_multiple_of(1 << shift) {
            return format!("{} {unit}", bytes >> shift);
        }
    }
    format!("{bytes} bytes")
}

impl Validator<'_> {
    pub(super) fn budgets(&mut self) {
        if self.root.nodes.len() > self.budgets.nodes {
            self.problem(
                "nodes",
                format!(
                    "{} nodes, {}",
                    self.root.nodes.len(),
                    self.budgets.above(self.budgets.nodes)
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
            let budget = self.budgets.unbacked_accessor_bytes;
            if bytes > budget {
                self.problem(
                    format!("accessors[{i}].count"),
                    format!(
                        "{} elements of {element} bytes with no bufferView would be {bytes} bytes of zeros, {}",
                        a.count.0,
                        self.budgets.above(budget)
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
        if total > self.budgets.triangles {
            self.problem(
                "nodes",
                format!(
                    "the scene places {total} triangles (its meshes times the nodes that place them), {}",
                    self.budgets.above(self.budgets.triangles)
                ),
            );
        }
    }
}
