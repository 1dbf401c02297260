//! WGSL sources, one file a concept (the environment map, the BVH, the
//! materials, ...). WGSL has no imports, so a kernel's module is a
//! generated prelude (the constants and bindings of [`crate::abi`]) and its
//! files, concatenated in the order of the kernel's table below. Why no
//! module composer (naga_oil) is used: docs/design.md, Shaders.

use crate::abi::bindings::{self, Binding};
use crate::abi::constants::{
    LIGHTING_ENGINE, LIGHTING_ENVIRONMENT, LIGHTING_MEDIAN_CUT, LIGHTING_STRATIFIED, wgsl_constants,
};
use crate::pipelines::tracer::Tracer;

/// A shader file of `shaders/`, embedded at build time.
pub struct ShaderFile {
    pub name: &'static str,
    pub source: &'static str,
}

macro_rules! shader_file {
    ($name:literal) => {
        ShaderFile {
            name: $name,
            source: include_str!(concat!("../../../../shaders/", $name)),
        }
    };
}

pub const MATH: ShaderFile = shader_file!("math.wgsl");
pub const SAMPLING: ShaderFile = shader_file!("sampling.wgsl");
pub const GEOMETRY: ShaderFile = shader_file!("geometry.wgsl");
pub const BVH: ShaderFile = shader_file!("bvh.wgsl");
/// Stands in for [`BVH`] in every kernel built for [`Tracer::RayQuery`].
pub const RAY_QUERY: ShaderFile = shader_file!("ray_query.wgsl");
pub const FRAME: ShaderFile = shader_file!("frame.wgsl");
pub const MATERIALS: ShaderFile = shader_file!("materials.wgsl");
pub const TEXTURES: ShaderFile = shader_file!("textures.wgsl");
pub const SURFACE: ShaderFile = shader_file!("surface.wgsl");
pub const BRDF: ShaderFile = shader_file!("brdf.wgsl");
pub const MAPPING: ShaderFile = shader_file!("mapping.wgsl");
pub const ENVMAP: ShaderFile = shader_file!("envmap.wgsl");
pub const LIGHTS: ShaderFile = shader_file!("lights.wgsl");
pub const MEDIAN_CUT: ShaderFile = shader_file!("median_cut.wgsl");
pub const ENVIRONMENT: ShaderFile = shader_file!("environment.wgsl");
pub const STRATIFIED: ShaderFile = shader_file!("stratified.wgsl");
pub const ENGINE: ShaderFile = shader_file!("engine.wgsl");
pub const PREFILTER: ShaderFile = shader_file!("prefilter.wgsl");
pub const LIGHTING: ShaderFile = shader_file!("lighting.wgsl");
pub const TRACE: ShaderFile = shader_file!("trace.wgsl");
pub const DISPLAY: ShaderFile = shader_file!("display.wgsl");
pub const RASTER: ShaderFile = shader_file!("raster.wgsl");

/// Every file in `shaders/` (a test checks that none is missing): the
/// lighting kernel's, and those of no other kernel.
pub fn all_files() -> Vec<&'static ShaderFile> {
    let mut files = LIGHTING_FILES.to_vec();
    files.extend([&RAY_QUERY, &TRACE, &DISPLAY, &PREFILTER, &RASTER]);
    files
}

/// A compute kernel: its name, entry point, its bindings, the files of its
/// module and the values of its pipeline-overridable constants.
pub struct Kernel {
    pub name: &'static str,
    pub entry_point: &'static str,
    /// Its bindings for the BVH tracer ([`bindings::with_tracer`] adds the
    /// acceleration structure for ray queries).
    pub bindings: &'static [Binding],
    pub files: &'static [&'static ShaderFile],
    pub constants: &'static [(&'static str, f64)],
}

impl Kernel {
    /// The module's WGSL for the BVH tracer: the files in order.
    pub fn source(&self) -> String {
        self.source_for(Tracer::Bvh)
    }

    /// The bindings of the kernel built for `tracer`.
    pub fn bindings_for(&self, tracer: Tracer) -> Vec<Binding> {
        bindings::with_tracer(self.bindings, tracer == Tracer::RayQuery)
    }

    /// The generated prelude of the kernel built for `tracer`: the shared
    /// constants, then the WGSL declarations of its bindings.
    pub fn prelude(&self, tracer: Tracer) -> String {
        wgsl_constants() + &bindings::wgsl_declarations(&self.bindings_for(tracer))
    }

    /// The module's WGSL for `tracer`: the prelude and the files in order,
    /// ray_query.wgsl in place of bvh.wgsl for ray queries, and every
    /// `enable` directive moved to the top (WGSL wants them before any
    /// declaration).
    pub fn source_for(&self, tracer: Tracer) -> String {
        let (mut head, mut body) = (String::new(), String::new());
        body.push_str("// ---- prelude (generated) ----\n");
        body.push_str(&self.prelude(tracer));
        for f in self.files {
            let f = match (tracer, f.name == BVH.name) {
                (Tracer::RayQuery, true) => &RAY_QUERY,
                _ => *f,
            };
            body.push_str(&format!("// ---- {} ----\n", f.name));
            for line in f.source.lines() {
                let target = match line.trim_start().starts_with("enable ") {
                    true => &mut head,
                    false => &mut body,
                };
                target.push_str(line);
                target.push('\n');
            }
        }
        head + &body
    }

    /// The kernel's shader module for `tracer`, compiled without the loop
    /// counters that wgpu otherwise adds to every loop (so that a loop that
    /// never ends cannot be assumed away by the driver's compiler). Every
    /// loop of these kernels is bounded: the sample and light loops by
    /// their parameters, the leaf loops by a leaf's count, the stack pops
    /// by the stack's depth, and a traversal visits each node at most once,
    /// the BVH being a tree: the builder makes one, and every upload
    /// (`Renderer::upload_scene`, `trace::trace_rays`) first checks it with
    /// `Bvh::validate_tree`, so that a BVH built or altered elsewhere cannot
    /// loop. The counters cost lavapipe about 5 % of a render. Bounds
    /// checks stay on. Crate-private: only modules bound as this crate
    /// binds them keep that promise.
    pub(crate) fn module(&self, device: &wgpu::Device, tracer: Tracer) -> wgpu::ShaderModule {
        let checks = wgpu::ShaderRuntimeChecks {
            force_loop_bounding: false,
            ..wgpu::ShaderRuntimeChecks::checked()
        };
        let descriptor = wgpu::ShaderModuleDescriptor {
            label: Some(self.name),
            source: wgpu::ShaderSource::Wgsl(self.source_for(tracer).into()),
        };
        // SAFETY: the loops of every kernel terminate (above), which is
        // all that turning off force_loop_bounding asks of the caller.
        unsafe { device.create_shader_module_trusted(descriptor, checks) }
    }

    /// Whether the kernel traces rays (and so has a ray-query form).
    pub fn traces(&self) -> bool {
        self.files.iter().any(|f| f.name == BVH.name)
    }
}

/// The files of the lighting kernel, in order: one module, whose
/// `LIGHTING` override picks the lighting (lighting.wgsl).
const LIGHTING_FILES: &[&ShaderFile] = &[
    &MATH,
    &SAMPLING,
    &GEOMETRY,
    &BVH,
    &FRAME,
    &MATERIALS,
    &TEXTURES,
    &SURFACE,
    &BRDF,
    &MAPPING,
    &ENVMAP,
    &LIGHTS,
    &MEDIAN_CUT,
    &ENVIRONMENT,
    &STRATIFIED,
    &ENGINE,
    &LIGHTING,
];

/// The lighting kernel with its `LIGHTING` override set to `lighting`.
const fn lighting_kernel(name: &'static str, lighting: u32) -> Kernel {
    Kernel {
        name,
        entry_point: "lighting",
        bindings: bindings::LIGHTING,
        files: LIGHTING_FILES,
        constants: match lighting {
            LIGHTING_MEDIAN_CUT => &[("LIGHTING", LIGHTING_MEDIAN_CUT as f64)],
            LIGHTING_ENVIRONMENT => &[("LIGHTING", LIGHTING_ENVIRONMENT as f64)],
            LIGHTING_STRATIFIED => &[("LIGHTING", LIGHTING_STRATIFIED as f64)],
            _ => &[("LIGHTING", LIGHTING_ENGINE as f64)],
        },
    }
}

pub const MEDIAN_CUT_KERNEL: Kernel = lighting_kernel("median_cut", LIGHTING_MEDIAN_CUT);
pub const ENVIRONMENT_KERNEL: Kernel = lighting_kernel("environment", LIGHTING_ENVIRONMENT);
pub const STRATIFIED_KERNEL: Kernel = lighting_kernel("stratified", LIGHTING_STRATIFIED);
pub const ENGINE_KERNEL: Kernel = lighting_kernel("engine", LIGHTING_ENGINE);
/// The engine rig's cube map from its residual map (prefilter.wgsl).
pub const PREFILTER_KERNEL: Kernel = Kernel {
    name: "prefilter",
    entry_point: "prefilter",
    bindings: bindings::PREFILTER,
    files: &[&MATH, &MAPPING, &PREFILTER],
    constants: &[],
};
pub const TRACE_KERNEL: Kernel = Kernel {
    name: "trace",
    entry_point: "trace",
    bindings: bindings::TRACE,
    files: &[&MATH, &GEOMETRY, &BVH, &TRACE],
    constants: &[],
};

pub const DISPLAY_KERNEL: Kernel = Kernel {
    name: "display",
    entry_point: "display",
    bindings: bindings::DISPLAY,
    files: &[&DISPLAY],
    constants: &[],
};

/// The difference view (same module as the display).
pub const DIFFERENCE_KERNEL: Kernel = Kernel {
    name: "difference",
    entry_point: "difference",
    bindings: bindings::DISPLAY,
    files: &[&DISPLAY],
    constants: &[],
};

/// The camera raster: a render pipeline's stages, not a compute kernel
/// (`raster_vertex`, and `raster_fragment` beside it; renderer::raster).
pub const RASTER_KERNEL: Kernel = Kernel {
    name: "camera raster",
    entry_point: "raster_vertex",
    bindings: bindings::RASTER,
    files: &[&RASTER],
    constants: &[],
};

pub const ALL_KERNELS: [&Kernel; 9] = [
    &MEDIAN_CUT_KERNEL,
    &ENVIRONMENT_KERNEL,
    &STRATIFIED_KERNEL,
    &ENGINE_KERNEL,
    &PREFILTER_KERNEL,
    &TRACE_KERNEL,
    &DISPLAY_KERNEL,
    &DIFFERENCE_KERNEL,
    &RASTER_KERNEL,
];
