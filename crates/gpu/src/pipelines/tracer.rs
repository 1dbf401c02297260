//! The two ways the kernels trace rays: our own BVH in a storage texture
//! (bvh.wgsl, any adapter), or the driver's acceleration structure through
//! ray queries (ray_query.wgsl, `VK_KHR_ray_query`: the RT cores of a GPU
//! that has them, lavapipe's own traversal on the CPU).
//!
//! Both expose the same `trace_closest` and `occluded` to the shading code
//! and report the same hit: index into the BVH's triangle order and the
//! barycentrics of its second and third vertices.

use std::fmt;

use mediancut_core::bvh::TrianglePositions;

use crate::renderer::RenderError;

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
    /// (on lavapipe our BVH is faster: README, Performance), else the BVH.
    #[default]
    Auto,
    Bvh,
    RayQuery,
}

/// Whether `device` was created with ray queries (see
/// [`crate::context::device_descriptor`], which asks for them wherever the
/// adapter has them).
pub fn has_ray_queries(device: &wgpu::Device) -> bool {
    device
        .features()
        .contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY)
}

/// Whether `device` can run `tracer`: ray queries need a device created
/// with them (the adapter's name is not known here; `TracerChoice::resolve`
/// gives the error with it).
pub fn check_device(device: &wgpu::Device, tracer: Tracer) -> Result<(), RenderError> {
    match tracer == Tracer::RayQuery && !has_ray_queries(device) {
        true => Err(RenderError::NoRayQueries {
            adapter: "this device".into(),
            driver: "created without ray queries".into(),
        }),
        false => Ok(()),
    }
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

/// A scene's acceleration structure: one BLAS of its triangles, in the
/// BVH's triangle order (so that a hit's primitive index is the index the
/// shading data uses), under a TLAS of one identity instance. An empty
/// scene is a TLAS with no instance, which every ray misses.
pub struct SceneAccel {
    pub tlas: wgpu::Tlas,
    _blas: Option<wgpu::Blas>,
    _vertices: Option<wgpu::Buffer>,
}

const IDENTITY: [f32; 12] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];

impl SceneAccel {
    /// Build it on the GPU (the build is submitted here). With
    /// `surface_tests` the triangles are not opaque: each candidate hit is
    /// shown to accept_hit (alpha modes, single-sided materials) before it
    /// is committed.
    pub fn build(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        triangles: &[TrianglePositions],
        surface_tests: bool,
    ) -> Result<Self, RenderError> {
        let limit = device.limits().max_blas_primitive_count as usize;
        if triangles.len() > limit {
            return Err(RenderError::TooManyTriangles {
                triangles: triangles.len(),
                limit,
            });
        }
        let mut tlas = device.create_tlas(&wgpu::CreateTlasDescriptor {
            label: Some("scene TLAS"),
            max_instances: 1,
            flags: wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE,
            update_mode: wgpu::AccelerationStructureUpdateMode::Build,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        let (blas, vertices) = if triangles.is_empty() {
            encoder.build_acceleration_structures([], [&tlas]);
            (None, None)
        } else {
            use wgpu::util::DeviceExt;
            let positions: Vec<[f32; 3]> = triangles
                .iter()
                .flat_map(|t| t.map(|p| p.to_array()))
                .collect();
            let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("scene vertices"),
                contents: bytemuck::cast_slice(&positions),
                usage: wgpu::BufferUsages::BLAS_INPUT,
            });
            let size = wgpu::BlasTriangleGeometrySizeDescriptor {
                vertex_format: wgpu::VertexFormat::Float32x3,
                vertex_count: positions.len() as u32,
                index_format: None,
                index_count: None,
                // Opaque: every candidate commits without a look.
                flags: match surface_tests {
                    true => wgpu::AccelerationStructureGeometryFlags::empty(),
                    false => wgpu::AccelerationStructureGeometryFlags::OPAQUE,
                },
            };
            let blas = device.create_blas(
                &wgpu::CreateBlasDescriptor {
                    label: Some("scene BLAS"),
                    flags: wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE,
                    update_mode: wgpu::AccelerationStructureUpdateMode::Build,
                },
                wgpu::BlasGeometrySizeDescriptors::Triangles {
                    descriptors: vec![size.clone()],
                },
            );
            tlas[0] = Some(wgpu::TlasInstance::new(&blas, IDENTITY, 0, 0xff));
            encoder.build_acceleration_structures(
                [&wgpu::BlasBuildEntry {
                    blas: &blas,
                    geometry: wgpu::BlasGeometries::TriangleGeometries(vec![
                        wgpu::BlasTriangleGeometry {
                            size: &size,
                            vertex_buffer: &vertices,
                            first_vertex: 0,
                            vertex_stride: size_of::<[f32; 3]>() as u64,
                            index_buffer: None,
                            first_index: None,
                            transform_buffer: None,
                            transform_buffer_offset: None,
                        },
                    ]),
                }],
                [&tlas],
            );
            (Some(blas), Some(vertices))
        };
        queue.submit([encoder.finish()]);
        Ok(SceneAccel {
            tlas,
            _blas: blas,
            _vertices: vertices,
        })
    }
}
