//! Accessor types against their use, as the glTF 2.0 specification (3.7.2)
//! and the Khronos validator require (with the integer types
//! `KHR_mesh_quantization` adds, where the file uses it): each vertex attribute and index
//! accessor of the allowed type, component type and normalization; its
//! offsets aligned to its component size; a vertex buffer view's stride at
//! least one element and a multiple of the component size. A SCALAR
//! accessor read as TEXCOORD_0 would otherwise render a silently different
//! scene, and a stride shorter than an element reach the importer's asserts.

use gltf::json::accessor::{ComponentType, Type};
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;

use super::Validator;

/// What a use of an accessor allows: types, and component types each with
/// whether it must be normalized (floats are never).
struct Allowed {
    types: &'static [Type],
    components: &'static [(ComponentType, bool)],
}

const FLOAT: (ComponentType, bool) = (ComponentType::F32, false);
const UBYTE_NORM: (ComponentType, bool) = (ComponentType::U8, true);
const USHORT_NORM: (ComponentType, bool) = (ComponentType::U16, true);

const BYTE: (ComponentType, bool) = (ComponentType::I8, false);
const BYTE_NORM: (ComponentType, bool) = (ComponentType::I8, true);
const UBYTE: (ComponentType, bool) = (ComponentType::U8, false);
const SHORT: (ComponentType, bool) = (ComponentType::I16, false);
const SHORT_NORM: (ComponentType, bool) = (ComponentType::I16, true);
const USHORT: (ComponentType, bool) = (ComponentType::U16, false);

/// What KHR_mesh_quantization adds to the core specification's types.
fn allowed_quantized(semantic: &Semantic) -> Option<Allowed> {
    const ANY_INTEGER: &[(ComponentType, bool)] = &[
        FLOAT,
        BYTE,
        BYTE_NORM,
        UBYTE,
        UBYTE_NORM,
        SHORT,
        SHORT_NORM,
        USHORT,
        USHORT_NORM,
    ];
    const SIGNED_NORM: &[(ComponentType, bool)] = &[FLOAT, BYTE_NORM, SHORT_NORM];
    Some(match semantic {
        Semantic::Positions => Allowed {
            types: &[Type::Vec3],
            components: ANY_INTEGER,
        },
        Semantic::Normals => Allowed {
            types: &[Type::Vec3],
            components: SIGNED_NORM,
        },
        Semantic::Tangents => Allowed {
            types: &[Type::Vec4],
            components: SIGNED_NORM,
        },
        Semantic::TexCoords(_) => Allowed {
            types: &[Type::Vec2],
            components: ANY_INTEGER,
        },
        _ => return None,
    })
}

fn allowed(semantic: &Semantic) -> Allowed {
    match semantic {
        Semantic::Positions | Semantic::Normals => Allowed {
            types: &[Type::Vec3],
            components: &[FLOAT],
        },
        Semantic::Tangents => Allowed {
            types: &[Type::Vec4],
            components: &[FLOAT],
        },
        Semantic::TexCoords(_) => Allowed {
            types: &[Type::Vec2],
            components: &[FLOAT, UBYTE_NORM, USHORT_NORM],
        },
        Semantic::Colors(_) => Allowed {
            types: &[Type::Vec3, Type::Vec4],
            components: &[FLOAT, UBYTE_NORM, USHORT_NORM],
        },
        Semantic::Joints(_) => Allowed {
            types: &[Type::Vec4],
            components: &[(ComponentType::U8, false), (ComponentType::U16, false)],
        },
        Semantic::Weights(_) => Allowed {
            types: &[Type::Vec4],
            components: &[FLOAT, UBYTE_NORM, USHORT_NORM],
        },
    }
}

const INDICES: Allowed = Allowed {
    types: &[Type::Scalar],
    components: &[
        (ComponentType::U8, false),
        (ComponentType::U16, false),
        (ComponentType::U32, false),
    ],
};

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

impl Validator<'_> {
    /// Every primitive's attributes and indices of a type their use allows.
    pub(super) fn accessor_types(&mut self) {
        let r = self.root;
        let quantized = r
            .extensions_used
            .iter()
            .any(|e| e == "KHR_mesh_quantization");
        for (i, m) in r.meshes.iter().enumerate() {
            for (j, p) in m.primitives.iter().enumerate() {
                let at = format!("meshes[{i}].primitives[{j}]");
                for (semantic, a) in &p.attributes {
                    // Application-specific attributes (`_NAME`) are not ours to judge.
                    let Checked::Valid(semantic) = semantic else {
                        continue;
                    };
                    let what = format!("{at}.attributes.{}", semantic.to_string());
                    let allowed = match quantized {
                        true => allowed_quantized(semantic).unwrap_or_else(|| allowed(semantic)),
                        false => allowed(semantic),
                    };
                    self.accessor_use(&what, a.value(), &allowed, true);
                }
                if let Some(a) = p.indices {
                    self.accessor_use(&format!("{at}.indices"), a.value(), &INDICES, false);
                }
            }
        }
    }

    /// Accessor `index`, used as `what`: its type, component type and
    /// normalization allowed; its offsets aligned; a vertex attribute's
    /// stride whole elements.
    fn accessor_use(&mut self, what: &str, index: usize, allowed: &Allowed, vertex: bool) {
        let r = self.root;
        let Some(a) = r.accessors.get(index) else {
            return;
        };
        let (Checked::Valid(component), Checked::Valid(kind)) = (&a.component_type, &a.type_)
        else {
            return;
        };
        let (component, kind) = (component.0, *kind);
        if !allowed.types.contains(&kind)
            || !allowed
                .components
                .iter()
                .any(|&(c, normalized)| c == component && normalized == a.normalized)
        {
            let expected: Vec<String> = allowed
                .components
                .iter()
                .map(|&(c, n)| {
                    format!(
                        "{}{}",
                        component_name(c),
                        if n { " normalized" } else { "" }
                    )
                })
                .collect();
            let types: Vec<&str> = allowed.types.iter().map(|&t| type_name(t)).collect();
            self.problem(
                format!("accessors[{index}]"),
                format!(
                    "used as {what}, it is {} {}{}; that use needs {} of {}",
                    type_name(kind),
                    component_name(component),
                    if a.normalized { " normalized" } else { "" },
                    types.join(" or "),
                    expected.join(", ")
                ),
            );
            return;
        }
        let size = component.size() as u64;
        let element = size * kind.multiplicity() as u64;
        let offset = a.byte_offset.map_or(0, |o| o.0);
        let Some(view) = a.buffer_view.and_then(|v| r.buffer_views.get(v.value())) else {
            return;
        };
        let view_offset = view.byte_offset.map_or(0, |o| o.0);
        if offset % size != 0
            || view_offset
                .checked_add(offset)
                .is_none_or(|o| o % size != 0)
        {
            self.problem(
                format!("accessors[{index}].byteOffset"),
                format!(
                    "{offset} (in a view at {view_offset}) is not a multiple of its component size {size}"
                ),
            );
        }
        if let Some(stride) = view.byte_stride.map(|s| s.0 as u64)
            && vertex
            && (stride < element || stride % size != 0)
        {
            self.problem(
                format!("bufferViews[{}].byteStride", a.buffer_view.map_or(0, |v| v.value())),
                format!(
                    "{stride} for accessors[{index}], whose elements are {element} bytes of {size}-byte components: a stride holds whole elements"
                ),
            );
        }
    }
}
