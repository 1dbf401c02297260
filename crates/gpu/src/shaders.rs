//! WGSL sources. WGSL has no includes, so each kernel's module is its
//! include files followed by the kernel file, concatenated in order.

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
pub const SHADING: ShaderFile = shader_file!("shading.wgsl");
pub const MEDIAN_CUT: ShaderFile = shader_file!("median_cut.wgsl");
pub const ENVIRONMENT: ShaderFile = shader_file!("environment.wgsl");
pub const STRATIFIED: ShaderFile = shader_file!("stratified.wgsl");
pub const TRACE: ShaderFile = shader_file!("trace.wgsl");
pub const DISPLAY: ShaderFile = shader_file!("display.wgsl");

/// Every file in `shaders/` (a test checks that none is missing).
pub const ALL_FILES: [&ShaderFile; 8] = [
    &COMMON,
    &BVH,
    &SHADING,
    &MEDIAN_CUT,
    &ENVIRONMENT,
    &STRATIFIED,
    &TRACE,
    &DISPLAY,
];

/// A compute kernel: its entry point and the files of its module.
pub struct Kernel {
    pub entry_point: &'static str,
    pub files: &'static [&'static ShaderFile],
}

impl Kernel {
    /// The module's WGSL: the files in order.
    pub fn source(&self) -> String {
        let mut s = String::new();
        for f in self.files {
            s.push_str(&format!("// ---- {} ----\n", f.name));
            s.push_str(f.source);
            s.push('\n');
        }
        s
    }
}

pub const MEDIAN_CUT_KERNEL: Kernel = Kernel {
    entry_point: "median_cut",
    files: &[&COMMON, &BVH, &SHADING, &MEDIAN_CUT],
};
pub const ENVIRONMENT_KERNEL: Kernel = Kernel {
    entry_point: "environment",
    files: &[&COMMON, &BVH, &SHADING, &ENVIRONMENT],
};
pub const STRATIFIED_KERNEL: Kernel = Kernel {
    entry_point: "stratified",
    files: &[&COMMON, &BVH, &SHADING, &STRATIFIED],
};
pub const TRACE_KERNEL: Kernel = Kernel {
    entry_point: "trace",
    files: &[&COMMON, &BVH, &TRACE],
};

pub const DISPLAY_KERNEL: Kernel = Kernel {
    entry_point: "display",
    files: &[&DISPLAY],
};

/// The difference view (same module as the display).
pub const DIFFERENCE_KERNEL: Kernel = Kernel {
    entry_point: "difference",
    files: &[&DISPLAY],
};

pub const ALL_KERNELS: [&Kernel; 6] = [
    &MEDIAN_CUT_KERNEL,
    &ENVIRONMENT_KERNEL,
    &STRATIFIED_KERNEL,
    &TRACE_KERNEL,
    &DISPLAY_KERNEL,
    &DIFFERENCE_KERNEL,
];
