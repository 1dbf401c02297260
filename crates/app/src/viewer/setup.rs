//! How the viewer starts: its options, the wgpu setup it asks eframe for
//! (the adapter chosen by `mediancut_gpu::device`), and the window.

use std::path::PathBuf;
use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu;
use mediancut_gpu::wgpu;

use super::ViewerApp;
use crate::inputs::MAX_TEXTURE_SIDE;

/// How the viewer starts.
#[derive(Debug, Clone, Default)]
pub struct ViewerOptions {
    pub scene: Option<PathBuf>,
    pub env: Option<PathBuf>,
    pub adapter: Option<String>,
    pub tracer: crate::inputs::TracerArg,
    /// Prefer a CPU adapter (tests).
    pub prefer_cpu: bool,
    /// Render resolution.
    pub size: Option<(u32, u32)>,
    /// What a scene opened may take (`--max-memory`).
    pub budgets: mediancut_core::scene::Budgets,
    /// Compile every lighting's kernel on a thread of its own
    /// (`Renderer::precompile`), the lanes waiting for theirs there
    /// rather than compiling on the UI thread; the tests leave it off.
    pub precompile: bool,
}

/// The wgpu setup the app asks eframe for: Vulkan (or `WGPU_BACKEND`), the
/// adapter named by `--adapter` or else the best kind, with the renderer's
/// limits and ray queries where the adapter has them.
pub fn wgpu_setup(adapter: Option<String>, prefer_cpu: bool) -> egui_wgpu::WgpuSetup {
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.instance_descriptor.backends = mediancut_gpu::device::backends();
    let wanted = mediancut_gpu::device::wanted_adapter(adapter.as_deref());
    setup.native_adapter_selector = Some(Arc::new(move |adapters: &[wgpu::Adapter], _surface| {
        mediancut_gpu::device::choose_adapter(adapters, wanted.as_deref(), prefer_cpu)
            .map_err(|e| e.to_string())
    }));
    setup.device_descriptor = Arc::new(|adapter| {
        let mut descriptor =
            mediancut_gpu::device::device_descriptor(adapter, "mediancut viewer", true);
        // The adapter's own limit (the map is a texture), at least what
        // the viewer's images need.
        let side = &mut descriptor.required_limits.max_texture_dimension_2d;
        *side = (*side).max(MAX_TEXTURE_SIDE);
        descriptor
    });
    egui_wgpu::WgpuSetup::CreateNew(setup)
}

/// Run the app until its window closes.
pub fn run(options: ViewerOptions) -> crate::error::Result<()> {
    // The viewer opens an X11 window (directly, or through XWayland).
    if cfg!(all(unix, not(target_os = "macos")))
        && std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty())
    {
        return Err(crate::error::AppError::Viewer(
            "no display (DISPLAY is not set): the viewer needs a desktop session; run `mediancut render` for headless use".into(),
        ));
    }
    let native_options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("mediancut")
            .with_inner_size([1200.0, 760.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: egui_wgpu::WgpuConfiguration {
            wgpu_setup: wgpu_setup(options.adapter.clone(), options.prefer_cpu),
            ..Default::default()
        },
        ..Default::default()
    };
    eframe::run_native(
        "mediancut",
        native_options,
        Box::new(move |cc| {
            ViewerApp::new(cc, &options)
                .map(|app| Box::new(app) as Box<dyn eframe::App>)
                .map_err(|e| e.into())
        }),
    )
    .map_err(|e| crate::error::AppError::Viewer(e.to_string()))
}
