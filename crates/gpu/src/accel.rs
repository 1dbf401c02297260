//! The ray-query tracer's acceleration structure: the driver's BVH over the
//! scene's triangles (ray_query.wgsl traverses it).

use mediancut_core::bvh::TrianglePositions;

use crate::error::RenderError;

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
            let positions: Vec<[f32; 3]> = triangles
                .iter()
                .flat_map(|t| t.map(|p| p.to_array()))
                .collect();
            let vertices = crate::resources::filled_buffer(
                device,
                queue,
                "scene vertices",
                bytemuck::cast_slice(&positions),
                wgpu::BufferUsages::BLAS_INPUT,
            );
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
