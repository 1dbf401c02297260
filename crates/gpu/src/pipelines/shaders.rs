//! WGSL sources. WGSL has no includes, so each kernel's module is its
//! include files followed by the kernel file, concatenated in order.

use crate::tracer::Tracer;

/// A shader file of `shaders/`, embedded at build time.
pub struct ShaderFile {
    pub name: &'static str,
    pub source: &'static str,
}

macro_rules! shader_file {
    ($name:literal) => {
        ShaderFile {
            name: $name,
            source: include_str!(concat!("../../../shaders/", $name)),
        }
    };
}

pub const COMMON: ShaderFile = shader_file!("common.wgsl");
pub const BVH: ShaderFile = shader_file!("bvh.wgsl");
/// Stands in for [`BVH`] in every kernel built for [`Tracer::RayQuery`].
pub const RAY_QUERY: ShaderFile = shader_file!("ray_query.wgsl");
pub const SHADING: ShaderFile = shader_file!("shading.wgsl");
pub const MEDIAN_CUT: ShaderFile = shader_file!("median_cut.wgsl");
pub const ENVIRONMENT: ShaderFile = shader_file!("environment.wgsl");
pub const STRATIFIED: ShaderFile = shader_file!("stratified.wgsl");
pub const LIGHTING: ShaderFile = shader_file!("lighting.wgsl");
pub const TRACE: ShaderFile = shader_file!("trace.wgsl");
pub const DISPLAY: ShaderFile = shader_file!("display.wgsl");

/// Every file in `shaders/` (a test checks that none is missing).
pub const ALL_FILES: [&ShaderFile; 10] = [
    &LIGHTING,
    &COMMON,
    &BVH,
    &RAY_QUERY,
    &SHADING,
    &MEDIAN_CUT,
    &ENVIRONMENT,
    &STRATIFIED,
    &TRACE,
    &DISPLAY,
];

/// A compute kernel: its name, entry point, the files of its module and the
/// values of its pipeline-overridable constants.
pub struct Kernel {
    pub name: &'static str,
    pub entry_point: &'static str,
    pub files: &'static [&'static ShaderFile],
    pub constants: &'static [(&'static str, f64)],
}

impl Kernel {
    /// The module's WGSL for the BVH tracer: the files in order.
    pub fn source(&self) -> String {
        self.source_for(Tracer::Bvh)
    }

    /// The module's WGSL for `tracer`: the files in order, ray_query.wgsl
    /// in place of bvh.wgsl for ray queries, and every `enable` directive
    /// moved to the top (WGSL wants them before any declaration).
    pub fn source_for(&self, tracer: Tracer) -> String {
        let (mut head, mut body) = (String::new(), String::new());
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

/// The files of the lighting kernel: one module, whose `LIGHTING`
/// override picks the lighting (lighting.wgsl).
const LIGHTING_FILES: &[&ShaderFile] = &[
    &COMMON,
    &BVH,
    &SHADING,
    &MEDIAN_CUT,
    &ENVIRONMENT,
    &STRATIFIED,
    &LIGHTING,
];

pub const MEDIAN_CUT_KERNEL: Kernel = Kernel {
    name: "median_cut",
    entry_point: "lighting",
    files: LIGHTING_FILES,
    constants: &[("LIGHTING", 0.0)],
};
pub const ENVIRONMENT_KERNEL: Kernel = Kernel {
    name: "environment",
    entry_point: "lighting",
    files: LIGHTING_FILES,
    constants: &[("LIGHTING", 1.0)],
};
pub const STRATIFIED_KERNEL: Kernel = Kernel {
    name: "stratified",
    entry_point: "lighting",
    files: LIGHTING_FILES,
    constants: &[("LIGHTING", 2.0)],
};
pub const TRACE_KERNEL: Kernel = Kernel {
    name: "trace",
    entry_point: "trace",
    files: &[&COMMON, &BVH, &TRACE],
    constants: &[],
};

pub const DISPLAY_KERNEL: Kernel = Kernel {
    name: "display",
    entry_point: "display",
    files: &[&DISPLAY],
    constants: &[],
};

/// The difference view (same module as the display).
pub const DIFFERENCE_KERNEL: Kernel = Kernel {
    name: "difference",
    entry_point: "difference",
    files: &[&DISPLAY],
    constants: &[],
};

pub const ALL_KERNELS: [&Kernel; 6] = [
    &MEDIAN_CUT_KERNEL,
    &ENVIRONMENT_KERNEL,
    &STRATIFIED_KERNEL,
    &TRACE_KERNEL,
    &DISPLAY_KERNEL,
    &DIFFERENCE_KERNEL,
];
