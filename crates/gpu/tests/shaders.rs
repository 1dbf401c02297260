//! Every WGSL file parsed and validated by naga (as part of every kernel
//! that includes it), all errors collected and reported at once; every GPU
//! struct's size and field offsets checked against naga's reflection.

use mediancut_gpu::Tracer;
use mediancut_gpu::abi::mirrored_structs;
use mediancut_gpu::pipelines::shaders::{ALL_KERNELS, BVH, RAY_QUERY, all_files};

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
    // Each kernel's generated prelude (constants and bindings) stands alone too.
    for kernel in ALL_KERNELS {
        for tracer in [Tracer::Bvh, Tracer::RayQuery] {
            let mut source = kernel.prelude(tracer);
            for (name, _) in mediancut_gpu::abi::SHARED {
                source.push_str(&format!("fn use_{name}() -> u32 {{ return {name}; }}\n"));
            }
            if tracer == Tracer::RayQuery {
                source = format!("enable wgpu_ray_query;\n{source}");
            }
            // The prelude names the kernels' structs; declare stand-ins.
            for ty in [
                "Params",
                "Light",
                "Accumulator",
                "TraceParams",
                "TraceRay",
                "Hit",
                "DisplayParams",
                "AccumulatorView",
                "PrefilterParams",
                "RasterParams",
            ] {
                source.push_str(&format!("struct {ty} {{ x: u32 }}\n"));
            }
            let with = naga::valid::Capabilities::default() | naga::valid::Capabilities::RAY_QUERY;
            if let Err(e) = validate_with(
                &format!("{} prelude ({tracer})", kernel.name),
                &source,
                with,
            ) {
                errors.push(e);
            }
        }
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
    let mut known: Vec<String> = all_files().iter().map(|f| f.name.to_string()).collect();
    known.sort();
    assert_eq!(
        on_disk, known,
        "shaders/ and mediancut_gpu::pipelines::shaders::all_files disagree"
    );
    for file in all_files() {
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
fn shared_constants_match_the_wgsl() {
    let kernel = &mediancut_gpu::pipelines::shaders::ENVIRONMENT_KERNEL;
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
    use mediancut_gpu::abi::{MATERIAL_ROW, NODE_ROW_TEXELS, SHADING_ROW, TRIANGLE_ROW};
    assert_eq!(value("NODE_ROW_TEXELS"), NODE_ROW_TEXELS);
    assert_eq!(value("TRIANGLE_ROW"), TRIANGLE_ROW);
    assert_eq!(value("SHADING_ROW"), SHADING_ROW);
    assert_eq!(value("MATERIAL_ROW"), MATERIAL_ROW);
    for (name, v) in mediancut_gpu::abi::SHARED {
        assert_eq!(value(name), *v, "{name}");
    }
}

/// Every kernel's WGSL binds exactly its binding table: each global
/// resource at the table's index, with the table's name, and nothing else.
#[test]
fn every_kernel_binds_its_binding_table() {
    let mut errors = Vec::new();
    for kernel in ALL_KERNELS {
        for tracer in [Tracer::Bvh, Tracer::RayQuery] {
            if tracer == Tracer::RayQuery && !kernel.traces() {
                continue;
            }
            let source = kernel.source_for(tracer);
            let with = naga::valid::Capabilities::default() | naga::valid::Capabilities::RAY_QUERY;
            let module = match validate_with(kernel.name, &source, with) {
                Ok(m) => m,
                Err(e) => {
                    errors.push(e);
                    continue;
                }
            };
            let mut in_wgsl: Vec<(u32, String)> = module
                .global_variables
                .iter()
                .filter_map(|(_, g)| {
                    let b = g.binding.as_ref()?;
                    assert_eq!(b.group, 0);
                    Some((b.binding, g.name.clone().unwrap_or_default()))
                })
                .collect();
            in_wgsl.sort();
            let mut table: Vec<(u32, String)> = kernel
                .bindings_for(tracer)
                .iter()
                .map(|b| (b.index, b.name.to_string()))
                .collect();
            table.sort();
            if in_wgsl != table {
                errors.push(format!(
                    "{} ({tracer}): WGSL {in_wgsl:?}, table {table:?}",
                    kernel.name
                ));
            }
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}
