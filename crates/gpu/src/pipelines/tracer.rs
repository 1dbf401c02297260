//! The two ways the kernels trace rays: our own BVH in a storage texture
//! (bvh.wgsl, any adapter), or the driver's acceleration structure through
//! ray queries (ray_query.wgsl, `VK_KHR_ray_query`: the RT cores of a GPU
//! that has them, lavapipe's own traversal on the CPU).
//!
//! Both expose the same `trace_closest` and `occluded` to the shading code
//! and report the same `Hit` (geometry.wgsl): index into the BVH's triangle
//! order and the barycentrics of its second and third vertices. The
//! acceleration structure itself is [`crate::accel`].

use std::fmt;

use crate::device::has_ray_queries;
use crate::error::RenderError;

/// The tracer a renderer was built with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Tracer {
    /// Our BVH, traversed in WGSL.
    Bvh,
    /// The driver's acceleration structure, through ray queries.
    RayQuery,
}

impl Tracer {
    /// The name `--tracer` and `--stats` use.
    pub fn name(self) -> &'static str {
        match self {
            Tracer::Bvh => "bvh",
            Tracer::RayQuery => "ray-query",
        }
    }
}

impl fmt::Display for Tracer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TracerChoice {
    /// Ray queries on an adapter that has them and is not a CPU driver
    /// (on lavapipe our BVH is faster: docs/performance.md), else the BVH.
    #[default]
    Auto,
    Bvh,
    RayQuery,
}

impl TracerChoice {
    /// The tracer to build on `device` of `adapter`: an error only when
    /// ray queries were asked for and the device has none.
    pub fn resolve(
        self,
        device: &wgpu::Device,
        adapter: &wgpu::AdapterInfo,
    ) -> Result<Tracer, RenderError> {
        let available = has_ray_queries(device);
        match self {
            TracerChoice::Bvh => Ok(Tracer::Bvh),
            TracerChoice::RayQuery if available => Ok(Tracer::RayQuery),
            TracerChoice::RayQuery => Err(RenderError::NoRayQueries {
                adapter: adapter.name.clone(),
                driver: format!("{} {}", adapter.driver, adapter.driver_info)
                    .trim()
                    .to_string(),
            }),
            TracerChoice::Auto if available && adapter.device_type != wgpu::DeviceType::Cpu => {
                Ok(Tracer::RayQuery)
            }
            TracerChoice::Auto => Ok(Tracer::Bvh),
        }
    }
}
