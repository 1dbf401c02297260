//! Every WGSL file parsed and validated by naga (as part of every kernel
//! that includes it), all errors collected and reported at once; every GPU
//! struct's size and field offsets checked against naga's reflection.

use mediancut_gpu::Tracer;
use mediancut_gpu::layout::mirrored_structs;
use mediancut_gpu::shaders::{ALL_FILES, ALL_KERNELS, BVH, RAY_QUERY};

fn parse_and_validate(name: &str, source: &str) -> Result<naga::Module, String> {
    validate_with(name, source, naga::valid::Capabilities::default())
}

fn validate_with(
    name: &str,
    source: &str,
    capabilities: naga::valid::Capabilities,
) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| format!("{name}: {}", e.emit_to_string(source)))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities)
        .validate(&module)
        .map_err(|e| format!("{name}: {}", e.emit_to_string(source)))?;
    Ok(module)
}

#[test]
fn every_kernel_parses_and_validates() {
    let mut errors = Vec::new();
    for kernel in ALL_KERNELS {
        if let Err(e) = parse_and_validate(kernel.name, &kernel.source()) {
            errors.push(e);
        }
        // The ray-query form of every kernel that traces, with only the
        // capability it adds.
        if kernel.traces() {
            let name = format!("{} (ray-query)", kernel.name);
            let source = kernel.source_for(Tracer::RayQuery);
            assert!(source.starts_with("enable wgpu_ray_query;"), "{name}");
            assert!(!source.contains("fn slab("), "{name} still has the BVH");
            let with = naga::valid::Capabilities::default() | naga::valid::Capabilities::RAY_QUERY;
            if let Err(e) = validate_with(&name, &source, with) {
                errors.push(e);
            }
        }
    }
    // common.wgsl stands alone too: it declares only the triangles and needs nothing.
    if let Err(e) = parse_and_validate("common.wgsl", mediancut_gpu::shaders::COMMON.source) {
        errors.push(e);
    }
    assert!(errors.is_empty(), "{}", errors.join("\n\n"));
}

#[test]
fn every_file_in_shaders_is_part_of_a_kernel() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".wgsl"))
        .collect();
    on_disk.sort();
    let mut known: Vec<String> = ALL_FILES.iter().map(|f| f.name.to_string()).collect();
    known.sort();
    assert_eq!(
        on_disk, known,
        "shaders/ and mediancut_gpu::shaders::ALL_FILES disagree"
    );
    for file in ALL_FILES {
        // ray_query.wgsl stands in for bvh.wgsl (Kernel::source_for).
        let stands_for = match file.name == RAY_QUERY.name {
            true => BVH.name,
            false => file.name,
        };
        assert!(
            ALL_KERNELS
                .iter()
                .any(|k| k.files.iter().any(|f| f.name == stands_for)),
            "{} is in no kernel, so naga never validates it",
            file.name
        );
    }
}

#[test]
fn gpu_structs_match_the_wgsl_layouts() {
    let mut errors = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for kernel in ALL_KERNELS {
        let module = parse_and_validate(kernel.name, &kernel.source()).unwrap();
        for (_, ty) in module.types.iter() {
            let (Some(name), naga::TypeInner::Struct { members, span }) = (&ty.name, &ty.inner)
            else {
                continue;
            };
            let Some((_, size, fields)) =
                mirrored_structs().into_iter().find(|(n, _, _)| n == name)
            else {
                continue;
            };
            seen.insert(name.clone());
            if *span as usize != size {
                errors.push(format!("{name}: WGSL size {span}, Rust size {size}"));
            }
            for (field, offset) in fields {
                match members.iter().find(|m| m.name.as_deref() == Some(field)) {
                    Some(m) if m.offset as usize == offset => {}
                    Some(m) => errors.push(format!(
                        "{name}.{field}: WGSL offset {}, Rust offset {offset}",
                        m.offset
                    )),
                    None => errors.push(format!("{name}.{field}: no such WGSL member")),
                }
            }
        }
    }
    for (name, _, _) in mirrored_structs() {
        if !seen.contains(name) {
            errors.push(format!("{name}: not found in any kernel"));
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

#[test]
fn texture_row_constants_match_the_wgsl() {
    use mediancut_gpu::layout::{MATERIAL_ROW, NODE_ROW_TEXELS, SHADING_ROW, TRIANGLE_ROW};
    let kernel = &mediancut_gpu::shaders::ENVIRONMENT_KERNEL;
    let module = parse_and_validate(kernel.name, &kernel.source()).unwrap();
    let value = |name: &str| {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no const {name} in the WGSL"));
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("{name} is {e:?}"),
        }
    };
    assert_eq!(value("NODE_ROW_TEXELS"), NODE_ROW_TEXELS);
    assert_eq!(value("TRIANGLE_ROW"), TRIANGLE_ROW);
    assert_eq!(value("SHADING_ROW"), SHADING_ROW);
    assert_eq!(value("MATERIAL_ROW"), MATERIAL_ROW);
}
