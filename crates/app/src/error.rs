//! The one error type of the front ends: every library error they can meet,
//! plus bad arguments and files they cannot write. Each message names what
//! went wrong (the file, the flag) and, where there is one, what to do.

use std::path::{Path, PathBuf};

use mediancut_core::envmap::EnvMapError;
use mediancut_core::image::ImageError;
use mediancut_core::lights::LightsError;
use mediancut_core::partition::PartitionError;
use mediancut_core::scene::{CameraError, SceneError};
use mediancut_gpu::{ContextError, RenderError};

#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// A command-line value that cannot be used.
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Map(#[from] EnvMapError),
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Camera(#[from] CameraError),
    #[error("{map}: {error}")]
    Cut { map: String, error: PartitionError },
    #[error("{map}: {error}")]
    Sun {
        map: String,
        error: mediancut_core::lights::SunError,
    },
    #[error(transparent)]
    Lights(#[from] LightsError),
    #[error(transparent)]
    Image(#[from] ImageError),
    #[error(transparent)]
    Context(#[from] ContextError),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error("{path}: {what}: {error}")]
    Io {
        path: PathBuf,
        what: &'static str,
        error: std::io::Error,
    },
    #[error("the viewer cannot run: {0}")]
    Viewer(String),
}

pub type Result<T, E = AppError> = std::result::Result<T, E>;

/// A bad argument, as an error.
pub fn usage(message: impl Into<String>) -> AppError {
    AppError::Usage(message.into())
}

/// An I/O error on `path`, doing `what` ("cannot write").
pub fn io(path: &Path, what: &'static str) -> impl FnOnce(std::io::Error) -> AppError {
    let path = path.to_owned();
    move |error| AppError::Io { path, what, error }
}
