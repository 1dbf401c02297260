//! Adapter and device selection: a real GPU when there is one, else
//! lavapipe (Mesa's CPU Vulkan driver); `--adapter NAME` to choose. The
//! limits and features the renderer asks of a device, and what a device it
//! is handed can do.

use std::sync::{Arc, Mutex};

use crate::abi::bindings;
use crate::error::RenderError;

#[derive(Debug, thiserror::Error)]
pub enum ContextError {
    #[error(
        "no Vulkan adapter found. Install a Vulkan driver; on a machine without a GPU install lavapipe, Mesa's CPU driver (Debian/Ubuntu: `sudo apt-get install mesa-vulkan-drivers`)"
    )]
    NoAdapter,
    #[error("no adapter's name contains '{wanted}'; available: {available}")]
    NoSuchAdapter { wanted: String, available: String },
    #[error("the adapter '{adapter}' refused to create a device: {message}")]
    Device { adapter: String, message: String },
}

/// Validation errors reported by wgpu outside any error scope, kept so that
/// callers can turn them into errors instead of panics.
#[derive(Debug, Clone, Default)]
pub struct ErrorLog(Arc<Mutex<Vec<String>>>);

impl ErrorLog {
    /// Route the device's uncaptured errors into this log.
    pub fn install(device: &wgpu::Device) -> Self {
        let log = ErrorLog::default();
        let sink = log.0.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().expect("error log lock").push(e.to_string());
        }));
        log
    }

    /// Take the errors recorded so far.
    pub fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.0.lock().expect("error log lock"))
    }
}

/// Why a device was lost, once wgpu says so (a driver reset, a GPU
/// removed, `Device::destroy`). Install it once, where the device is made,
/// and hand it to every renderer on that device: wgpu keeps one lost
/// callback a device, and a device cannot be told from another made by a
/// second instance (wgpu compares them by an id each instance counts
/// afresh), so the watch is passed along rather than looked up.
#[derive(Debug, Clone, Default)]
pub struct LostWatch(Arc<Mutex<Option<String>>>);

impl LostWatch {
    /// Watch `device` for its loss (replacing any earlier watch on it).
    pub fn install(device: &wgpu::Device) -> Self {
        let watch = LostWatch::default();
        let slot = watch.0.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut slot) = slot.lock() {
                *slot = Some(match message.is_empty() {
                    true => format!("{reason:?}"),
                    false => format!("{reason:?}: {message}"),
                });
            }
        });
        watch
    }

    /// Why the device was lost; `None` while it is not.
    pub fn reason(&self) -> Option<String> {
        self.0.lock().ok().and_then(|r| r.clone())
    }
}

/// An instance, adapter, device and queue made for headless work, with the
/// device's watches.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub errors: ErrorLog,
    pub lost: LostWatch,
}

impl GpuContext {
    /// Pick an adapter: the first whose name contains `wanted`
    /// (case-insensitive) when given (or `WGPU_ADAPTER_NAME` is set), else
    /// the best kind available: discrete, integrated, virtual, other, CPU.
    pub fn new(wanted: Option<&str>) -> Result<Self, ContextError> {
        let (instance, adapters) = instance_and_adapters();
        let wanted = wanted_adapter(wanted);
        let adapter = choose_adapter(&adapters, wanted.as_deref(), false)?;
        Self::on_adapter(instance, adapter)
    }

    fn on_adapter(instance: wgpu::Instance, adapter: wgpu::Adapter) -> Result<Self, ContextError> {
        let (device, queue) = request_device(&adapter)?;
        let errors = ErrorLog::install(&device);
        let lost = LostWatch::install(&device);
        Ok(GpuContext {
            instance,
            adapter,
            device,
            queue,
            errors,
            lost,
        })
    }

    /// For tests: lavapipe (or another CPU adapter) when present, so that
    /// results do not depend on the machine's GPU; else whatever `new` picks.
    pub fn new_preferring_cpu() -> Result<Self, ContextError> {
        let (instance, adapters) = instance_and_adapters();
        let wanted = match adapters.iter().any(is_cpu) {
            true => None,
            false => wanted_adapter(None),
        };
        let adapter = choose_adapter(&adapters, wanted.as_deref(), true)?;
        Self::on_adapter(instance, adapter)
    }

    pub fn adapter_name(&self) -> String {
        self.adapter.get_info().name
    }
}

fn is_cpu(a: &wgpu::Adapter) -> bool {
    a.get_info().device_type == wgpu::DeviceType::Cpu
}

/// The adapter asked for: `wanted` when given, else `WGPU_ADAPTER_NAME`.
pub fn wanted_adapter(wanted: Option<&str>) -> Option<String> {
    wanted
        .map(str::to_string)
        .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
}

/// The one adapter ranking: the first adapter whose name contains `wanted`
/// (case-insensitive) when given; else the best kind available, discrete,
/// integrated, virtual, other, then CPU (or CPU first when `prefer_cpu`,
/// as tests ask, so that results do not depend on the machine's GPU).
pub fn choose_adapter(
    adapters: &[wgpu::Adapter],
    wanted: Option<&str>,
    prefer_cpu: bool,
) -> Result<wgpu::Adapter, ContextError> {
    if adapters.is_empty() {
        return Err(ContextError::NoAdapter);
    }
    if let Some(name) = wanted {
        let lower = name.to_lowercase();
        return adapters
            .iter()
            .find(|a| a.get_info().name.to_lowercase().contains(&lower))
            .cloned()
            .ok_or_else(|| ContextError::NoSuchAdapter {
                wanted: name.to_string(),
                available: adapters
                    .iter()
                    .map(|a| {
                        let i = a.get_info();
                        format!("{} ({:?}, {:?})", i.name, i.device_type, i.backend)
                    })
                    .collect::<Vec<_>>()
                    .join(", "),
            });
    }
    let rank = |a: &&wgpu::Adapter| match a.get_info().device_type {
        wgpu::DeviceType::Cpu if prefer_cpu => 0,
        wgpu::DeviceType::DiscreteGpu => 1,
        wgpu::DeviceType::IntegratedGpu => 2,
        wgpu::DeviceType::VirtualGpu => 3,
        wgpu::DeviceType::Other => 4,
        wgpu::DeviceType::Cpu => 5,
    };
    Ok(adapters
        .iter()
        .min_by_key(rank)
        .cloned()
        .expect("not empty"))
}

/// The backends we use: those `WGPU_BACKEND` names, else Vulkan (also when
/// it is set but empty).
pub fn backends() -> wgpu::Backends {
    wgpu::Backends::from_env()
        .filter(|b| !b.is_empty())
        .unwrap_or(wgpu::Backends::VULKAN)
}

/// An instance for Vulkan (or the backends `WGPU_BACKEND` names) and its adapters.
fn instance_and_adapters() -> (wgpu::Instance, Vec<wgpu::Adapter>) {
    let backends = backends();
    let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle().with_env();
    descriptor.backends = backends;
    let instance = wgpu::Instance::new(descriptor);
    let adapters = pollster::block_on(instance.enumerate_adapters(backends));
    (instance, adapters)
}

/// The limits the renderer asks for: WebGPU's defaults, with the adapter's
/// own buffer size and texture side limits so that large scenes and maps
/// fit where the hardware allows (the BVH, the triangles, their shading
/// attributes, the materials and the map are textures), and at least the
/// storage buffers and storage textures the kernels bind.
pub fn required_limits(adapter: &wgpu::Adapter) -> wgpu::Limits {
    let available = adapter.limits();
    let defaults = wgpu::Limits::default();
    let (storage_buffers, storage_textures) = bindings::storage_counts(bindings::LIGHTING);
    wgpu::Limits {
        max_storage_buffer_binding_size: available.max_storage_buffer_binding_size,
        max_buffer_size: available.max_buffer_size,
        // The map is a texture: 16K maps where the adapter allows them.
        max_texture_dimension_2d: available.max_texture_dimension_2d,
        max_storage_buffers_per_shader_stage: storage_buffers
            .min(available.max_storage_buffers_per_shader_stage)
            .max(defaults.max_storage_buffers_per_shader_stage),
        max_storage_textures_per_shader_stage: storage_textures
            .min(available.max_storage_textures_per_shader_stage)
            .max(defaults.max_storage_textures_per_shader_stage),
        ..defaults
    }
}

/// Whether the adapter offers ray queries (`VK_KHR_ray_query`).
pub fn adapter_has_ray_queries(adapter: &wgpu::Adapter) -> bool {
    adapter
        .features()
        .contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY)
}

/// The device the renderer asks for: [`required_limits`], plus ray queries
/// and the adapter's acceleration-structure limits when `ray_queries`
/// (only where [`adapter_has_ray_queries`]), so that either tracer can run.
pub fn device_descriptor(
    adapter: &wgpu::Adapter,
    label: &'static str,
    ray_queries: bool,
) -> wgpu::DeviceDescriptor<'static> {
    let limits = required_limits(adapter);
    let (required_features, experimental_features, required_limits) =
        match ray_queries && adapter_has_ray_queries(adapter) {
            true => (
                wgpu::Features::EXPERIMENTAL_RAY_QUERY,
                // SAFETY: wgpu marks ray queries experimental (its
                // implementation may still have bugs); we use them only
                // through the safe API: one triangle BLAS built once per
                // scene, queried from compute shaders (opaque, or with
                // candidates committed by the shader's own test).
                unsafe { wgpu::ExperimentalFeatures::enabled() },
                limits.using_acceleration_structure_values(adapter.limits()),
            ),
            false => (
                wgpu::Features::empty(),
                wgpu::ExperimentalFeatures::disabled(),
                limits,
            ),
        };
    wgpu::DeviceDescriptor {
        label: Some(label),
        required_features,
        required_limits,
        experimental_features,
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }
}

/// A device and queue from an adapter, with ray queries where it has them
/// (and without, should the driver refuse the device with them).
pub fn request_device(
    adapter: &wgpu::Adapter,
) -> Result<(wgpu::Device, wgpu::Queue), ContextError> {
    let with_rays = device_descriptor(adapter, "mediancut", true);
    let attempt = pollster::block_on(adapter.request_device(&with_rays));
    let attempt = match attempt {
        Err(_) if adapter_has_ray_queries(adapter) => pollster::block_on(
            adapter.request_device(&device_descriptor(adapter, "mediancut", false)),
        ),
        other => other,
    };
    attempt.map_err(|e| ContextError::Device {
        adapter: adapter.get_info().name,
        message: e.to_string(),
    })
}

/// Whether `device` was created with ray queries (see
/// [`crate::device::device_descriptor`], which asks for them wherever the
/// adapter has them).
pub fn has_ray_queries(device: &wgpu::Device) -> bool {
    device
        .features()
        .contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY)
}

/// Whether `device` can run a tracer (`ray_queries`: the ray-query one): they need a device created
/// with them (the adapter's name is not known here; `TracerChoice::resolve`
/// gives the error with it).
pub fn check_device(device: &wgpu::Device, ray_queries: bool) -> Result<(), RenderError> {
    match ray_queries && !has_ray_queries(device) {
        true => Err(RenderError::NoRayQueries {
            adapter: "this device".into(),
            driver: "created without ray queries".into(),
        }),
        false => Ok(()),
    }
}

/// For test suites: whether to test the ray-query tracer on `ctx`'s device.
/// Where it has no ray queries (Debian 12's own Mesa 22.3, say), prints one
/// line saying that `what` is skipped and why, and returns false; unless
/// `MEDIANCUT_REQUIRE_RAY_QUERIES=1` (as CI sets), which fails instead.
pub fn ray_queries_for_tests(ctx: &GpuContext, what: &str) -> bool {
    if has_ray_queries(&ctx.device) {
        return true;
    }
    let required = std::env::var("MEDIANCUT_REQUIRE_RAY_QUERIES").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "MEDIANCUT_REQUIRE_RAY_QUERIES=1, but the adapter '{}' has no ray queries (VK_KHR_ray_query): install lavapipe from Mesa 24 or later",
        ctx.adapter_name()
    );
    eprintln!(
        "SKIPPED: {what}: the adapter '{}' has no ray queries (VK_KHR_ray_query); set MEDIANCUT_REQUIRE_RAY_QUERIES=1 to fail instead",
        ctx.adapter_name()
    );
    false
}
