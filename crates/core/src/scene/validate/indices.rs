//! Every index in the file points at an entry that exists, section by
//! section of the glTF document.

use gltf::json::validation::Checked;

use super::Validator;

impl Validator<'_> {
    /// Every index, section by section (the first problem is reported).
    pub(super) fn indices(&mut self) {
        self.scene_indices();
        self.node_indices();
        self.mesh_indices();
        self.accessor_indices();
        self.material_indices();
        self.skin_indices();
        self.animation_indices();
    }

    /// The default scene and each scene's root nodes.
    fn scene_indices(&mut self) {
        let r = self.root;
        if let Some(s) = r.scene {
            self.index("scene", s.value(), "scenes", r.scenes.len());
        }
        for (i, s) in r.scenes.iter().enumerate() {
            for (j, n) in s.nodes.iter().enumerate() {
                self.index(
                    format!("scenes[{i}].nodes[{j}]"),
                    n.value(),
                    "nodes",
                    r.nodes.len(),
                );
            }
        }
    }

    /// Each node's children, mesh, camera and skin.
    fn node_indices(&mut self) {
        let r = self.root;
        for (i, n) in r.nodes.iter().enumerate() {
            for (j, c) in n.children.iter().flatten().enumerate() {
                self.index(
                    format!("nodes[{i}].children[{j}]"),
                    c.value(),
                    "nodes",
                    r.nodes.len(),
                );
            }
            if let Some(m) = n.mesh {
                self.index(
                    format!("nodes[{i}].mesh"),
                    m.value(),
                    "meshes",
                    r.meshes.len(),
                );
            }
            if let Some(c) = n.camera {
                self.index(
                    format!("nodes[{i}].camera"),
                    c.value(),
                    "cameras",
                    r.cameras.len(),
                );
            }
            if let Some(s) = n.skin {
                self.index(
                    format!("nodes[{i}].skin"),
                    s.value(),
                    "skins",
                    r.skins.len(),
                );
            }
        }
    }

    /// Each primitive's attributes, indices, material and morph targets.
    fn mesh_indices(&mut self) {
        let r = self.root;
        for (i, m) in r.meshes.iter().enumerate() {
            for (j, p) in m.primitives.iter().enumerate() {
                let at = format!("meshes[{i}].primitives[{j}]");
                for (semantic, a) in &p.attributes {
                    let name = match semantic {
                        Checked::Valid(s) => s.to_string(),
                        Checked::Invalid => "?".into(),
                    };
                    self.index(
                        format!("{at}.attributes.{name}"),
                        a.value(),
                        "accessors",
                        r.accessors.len(),
                    );
                }
                if let Some(a) = p.indices {
                    self.index(
                        format!("{at}.indices"),
                        a.value(),
                        "accessors",
                        r.accessors.len(),
                    );
                }
                if let Some(m) = p.material {
                    self.index(
                        format!("{at}.material"),
                        m.value(),
                        "materials",
                        r.materials.len(),
                    );
                }
                for (k, t) in p.targets.iter().flatten().enumerate() {
                    for (name, a) in [
                        ("POSITION", t.positions),
                        ("NORMAL", t.normals),
                        ("TANGENT", t.tangents),
                    ] {
                        if let Some(a) = a {
                            self.index(
                                format!("{at}.targets[{k}].{name}"),
                                a.value(),
                                "accessors",
                                r.accessors.len(),
                            );
                        }
                    }
                }
            }
        }
    }

    /// Accessors into buffer views (sparse ones too), views into buffers.
    fn accessor_indices(&mut self) {
        let r = self.root;
        for (i, a) in r.accessors.iter().enumerate() {
            if let Some(v) = a.buffer_view {
                self.index(
                    format!("accessors[{i}].bufferView"),
                    v.value(),
                    "bufferViews",
                    r.buffer_views.len(),
                );
            }
            if let Some(s) = &a.sparse {
                self.index(
                    format!("accessors[{i}].sparse.indices.bufferView"),
                    s.indices.buffer_view.value(),
                    "bufferViews",
                    r.buffer_views.len(),
                );
                self.index(
                    format!("accessors[{i}].sparse.values.bufferView"),
                    s.values.buffer_view.value(),
                    "bufferViews",
                    r.buffer_views.len(),
                );
            }
        }
        for (i, v) in r.buffer_views.iter().enumerate() {
            self.index(
                format!("bufferViews[{i}].buffer"),
                v.buffer.value(),
                "buffers",
                r.buffers.len(),
            );
        }
    }

    /// Materials' textures, textures' images and samplers, images' sources.
    fn material_indices(&mut self) {
        let r = self.root;
        for (i, m) in r.materials.iter().enumerate() {
            let pbr = &m.pbr_metallic_roughness;
            let textures = [
                (
                    "pbrMetallicRoughness.baseColorTexture",
                    pbr.base_color_texture.as_ref().map(|t| t.index),
                ),
                (
                    "pbrMetallicRoughness.metallicRoughnessTexture",
                    pbr.metallic_roughness_texture.as_ref().map(|t| t.index),
                ),
                ("normalTexture", m.normal_texture.as_ref().map(|t| t.index)),
                (
                    "occlusionTexture",
                    m.occlusion_texture.as_ref().map(|t| t.index),
                ),
                (
                    "emissiveTexture",
                    m.emissive_texture.as_ref().map(|t| t.index),
                ),
            ];
            for (name, t) in textures {
                if let Some(t) = t {
                    self.index(
                        format!("materials[{i}].{name}.index"),
                        t.value(),
                        "textures",
                        r.textures.len(),
                    );
                }
            }
        }
        for (i, t) in r.textures.iter().enumerate() {
            // A texture may lack `source` only where an extension gives one.
            for extension in super::IMAGE_EXTENSIONS {
                let Some(e) = t.extensions.as_ref().and_then(|e| e.others.get(extension)) else {
                    continue;
                };
                let at = format!("textures[{i}].extensions.{extension}.source");
                match e.get("source").and_then(serde_json::Value::as_u64) {
                    Some(s) => self.index(at, s as usize, "images", r.images.len()),
                    None => self.problem(at, "is missing or not an index"),
                }
            }
            let others = t.extensions.as_ref().map_or(0, |e| e.others.len());
            if t.source.value() == u32::MAX as usize {
                if others == 0 {
                    self.problem(
                        format!("textures[{i}].source"),
                        "is missing (and no extension gives the texture an image)",
                    );
                }
            } else {
                self.index(
                    format!("textures[{i}].source"),
                    t.source.value(),
                    "images",
                    r.images.len(),
                );
            }
            if let Some(s) = t.sampler {
                self.index(
                    format!("textures[{i}].sampler"),
                    s.value(),
                    "samplers",
                    r.samplers.len(),
                );
            }
        }
        for (i, im) in r.images.iter().enumerate() {
            if let Some(v) = im.buffer_view {
                self.index(
                    format!("images[{i}].bufferView"),
                    v.value(),
                    "bufferViews",
                    r.buffer_views.len(),
                );
                if im.mime_type.is_none() {
                    self.problem(
                        format!("images[{i}].mimeType"),
                        "an image in a buffer view must name its MIME type",
                    );
                }
            } else if im.uri.is_none() {
                self.problem(format!("images[{i}]"), "has neither a uri nor a bufferView");
            }
        }
    }

    /// Skins' joints, inverse bind matrices and skeletons.
    fn skin_indices(&mut self) {
        let r = self.root;
        for (i, s) in r.skins.iter().enumerate() {
            for (j, n) in s.joints.iter().enumerate() {
                self.index(
                    format!("skins[{i}].joints[{j}]"),
                    n.value(),
                    "nodes",
                    r.nodes.len(),
                );
            }
            if let Some(a) = s.inverse_bind_matrices {
                self.index(
                    format!("skins[{i}].inverseBindMatrices"),
                    a.value(),
                    "accessors",
                    r.accessors.len(),
                );
            }
            if let Some(n) = s.skeleton {
                self.index(
                    format!("skins[{i}].skeleton"),
                    n.value(),
                    "nodes",
                    r.nodes.len(),
                );
            }
        }
    }

    /// Animations' channels and samplers.
    fn animation_indices(&mut self) {
        let r = self.root;
        for (i, a) in r.animations.iter().enumerate() {
            for (j, c) in a.channels.iter().enumerate() {
                self.index(
                    format!("animations[{i}].channels[{j}].sampler"),
                    c.sampler.value(),
                    "this animation's samplers",
                    a.samplers.len(),
                );
                self.index(
                    format!("animations[{i}].channels[{j}].target.node"),
                    c.target.node.value(),
                    "nodes",
                    r.nodes.len(),
                );
            }
            for (j, s) in a.samplers.iter().enumerate() {
                self.index(
                    format!("animations[{i}].samplers[{j}].input"),
                    s.input.value(),
                    "accessors",
                    r.accessors.len(),
                );
                self.index(
                    format!("animations[{i}].samplers[{j}].output"),
                    s.output.value(),
                    "accessors",
                    r.accessors.len(),
                );
            }
        }
    }
}
