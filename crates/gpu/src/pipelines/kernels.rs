//! The long-lived part of rendering: the bind group layout and the compute
//! pipelines of the four lightings, built once per device (engine mode's,
//! and its prefilter kernel's, on first use).

use super::shaders::{
    ENGINE_KERNEL, ENVIRONMENT_KERNEL, Kernel, MEDIAN_CUT_KERNEL, PREFILTER_KERNEL,
    STRATIFIED_KERNEL,
};
use super::tracer::Tracer;
use crate::abi::bindings;

/// Which lighting a frame uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The median cut lights, one shadow ray per light.
    MedianCut,
    /// The full map, importance-sampled (the ground truth).
    Environment,
    /// The median cut regions as strata of the map: one importance sample
    /// inside each region, unbiased like `Environment`, with far less noise.
    Stratified,
    /// What a real-time engine draws from the engine rig: the sun with its
    /// soft shadow, SH9 diffuse ambient and prefiltered glossy ambient
    /// (`Renderer::upload_engine`).
    Engine,
}

impl Mode {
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
    median_cut: wgpu::ComputePipeline,
    environment: wgpu::ComputePipeline,
    stratified: wgpu::ComputePipeline,
    /// Built on first use: only engine mode needs them.
    engine: std::sync::OnceLock<wgpu::ComputePipeline>,
    prefilter: std::sync::OnceLock<(wgpu::ComputePipeline, wgpu::BindGroupLayout)>,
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
            median_cut: compute_pipeline(device, &pipeline_layout, &MEDIAN_CUT_KERNEL, tracer),
            environment: compute_pipeline(device, &pipeline_layout, &ENVIRONMENT_KERNEL, tracer),
            stratified: compute_pipeline(device, &pipeline_layout, &STRATIFIED_KERNEL, tracer),
            engine: Default::default(),
            prefilter: Default::default(),
            device: device.clone(),
            pipeline_layout,
            layout,
        }
    }

    pub fn pipeline(&self, mode: Mode) -> &wgpu::ComputePipeline {
        match mode {
            Mode::MedianCut => &self.median_cut,
            Mode::Environment => &self.environment,
            Mode::Stratified => &self.stratified,
            Mode::Engine => self.engine.get_or_init(|| {
                compute_pipeline(
                    &self.device,
                    &self.pipeline_layout,
                    &ENGINE_KERNEL,
                    self.tracer,
                )
            }),
        }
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
