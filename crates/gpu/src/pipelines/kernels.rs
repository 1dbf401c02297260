//! The long-lived part of rendering: the bind group layout and the compute
//! pipelines of the four lightings, each built on first use (on lavapipe a
//! kernel's first compilation takes a minute or more, so a render compiles
//! only its own lighting's).

use super::shaders::{
    ENGINE_KERNEL, ENVIRONMENT_KERNEL, Kernel, MEDIAN_CUT_KERNEL, PREFILTER_KERNEL,
    STRATIFIED_KERNEL,
};
use std::sync::OnceLock;

use super::tracer::Tracer;
use crate::abi::bindings;

/// Which lighting a frame uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The median cut lights, one shadow ray per light.
    MedianCut,
    /// The full map, importance-sampled (the ground truth).
    Environment,
    /// Regions of the map as its strata (any partition's; by default the
    /// app cuts them with `Method::STRATIFIED_DEFAULT`): one importance
    /// sample inside each region, unbiased like `Environment`, with far
    /// less noise.
    Stratified,
    /// What a real-time engine draws from the engine rig: the sun with its
    /// soft shadow, SH9 diffuse ambient and prefiltered glossy ambient
    /// (`Renderer::upload_engine`).
    Engine,
}

impl Mode {
    /// Every lighting, in the order of the enum.
    pub const ALL: [Mode; 4] = [
        Mode::MedianCut,
        Mode::Environment,
        Mode::Stratified,
        Mode::Engine,
    ];

    /// Whether the frame goes through the lights (median cut and stratified).
    pub fn uses_lights(self) -> bool {
        matches!(self, Mode::MedianCut | Mode::Stratified)
    }

    pub fn name(self) -> &'static str {
        match self {
            Mode::MedianCut => "median-cut",
            Mode::Environment => "environment",
            Mode::Stratified => "stratified",
            Mode::Engine => "engine",
        }
    }
}

pub struct RenderKernels {
    pub tracer: Tracer,
    pub layout: wgpu::BindGroupLayout,
    /// One a lighting, in the order of [`Mode::ALL`].
    lightings: [OnceLock<wgpu::ComputePipeline>; 4],
    /// Engine mode's upload (`Renderer::upload_engine`) needs it.
    prefilter: OnceLock<(wgpu::ComputePipeline, wgpu::BindGroupLayout)>,
    device: wgpu::Device,
    pipeline_layout: wgpu::PipelineLayout,
}

impl RenderKernels {
    pub fn new(device: &wgpu::Device, tracer: Tracer) -> Self {
        // The three lightings are one module (lighting.wgsl) with one set
        // of bindings.
        let entries = bindings::layout_entries(&MEDIAN_CUT_KERNEL.bindings_for(tracer));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render bindings"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        RenderKernels {
            tracer,
            lightings: Default::default(),
            prefilter: Default::default(),
            device: device.clone(),
            pipeline_layout,
            layout,
        }
    }

    /// `mode`'s pipeline, built on first use.
    pub fn pipeline(&self, mode: Mode) -> &wgpu::ComputePipeline {
        self.lightings[mode as usize].get_or_init(|| {
            let kernel = match mode {
                Mode::MedianCut => &MEDIAN_CUT_KERNEL,
                Mode::Environment => &ENVIRONMENT_KERNEL,
                Mode::Stratified => &STRATIFIED_KERNEL,
                Mode::Engine => &ENGINE_KERNEL,
            };
            compute_pipeline(&self.device, &self.pipeline_layout, kernel, self.tracer)
        })
    }

    /// The prefilter kernel and its bind group layout, built on first use.
    pub fn prefilter(&self) -> &(wgpu::ComputePipeline, wgpu::BindGroupLayout) {
        self.prefilter.get_or_init(|| {
            let device = &self.device;
            let entries = bindings::layout_entries(PREFILTER_KERNEL.bindings);
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("prefilter bindings"),
                entries: &entries,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("prefilter"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline =
                compute_pipeline(device, &pipeline_layout, &PREFILTER_KERNEL, Tracer::Bvh);
            (pipeline, layout)
        })
    }
}

fn compute_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    kernel: &Kernel,
    tracer: Tracer,
) -> wgpu::ComputePipeline {
    let module = kernel.module(device, tracer);
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(kernel.name),
        layout: Some(layout),
        module: &module,
        entry_point: Some(kernel.entry_point),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: kernel.constants,
            ..Default::default()
        },
        cache: None,
    })
}
