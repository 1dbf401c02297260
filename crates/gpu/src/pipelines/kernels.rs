//! The long-lived part of rendering: the bind group layout and the compute
//! pipelines of the three lightings, built once per device.

use super::shaders::{ENVIRONMENT_KERNEL, Kernel, MEDIAN_CUT_KERNEL, STRATIFIED_KERNEL};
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
        }
    }
}

pub struct RenderKernels {
    pub tracer: Tracer,
    pub layout: wgpu::BindGroupLayout,
    median_cut: wgpu::ComputePipeline,
    environment: wgpu::ComputePipeline,
    stratified: wgpu::ComputePipeline,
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
        let pipeline = |kernel: &Kernel| {
            let module = kernel.module(device, tracer);
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(kernel.name),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(kernel.entry_point),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: kernel.constants,
                    ..Default::default()
                },
                cache: None,
            })
        };
        RenderKernels {
            tracer,
            median_cut: pipeline(&MEDIAN_CUT_KERNEL),
            environment: pipeline(&ENVIRONMENT_KERNEL),
            stratified: pipeline(&STRATIFIED_KERNEL),
            layout,
        }
    }

    pub fn pipeline(&self, mode: Mode) -> &wgpu::ComputePipeline {
        match mode {
            Mode::MedianCut => &self.median_cut,
            Mode::Environment => &self.environment,
            Mode::Stratified => &self.stratified,
        }
    }
}
