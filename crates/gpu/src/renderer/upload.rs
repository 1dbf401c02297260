//! Uploads: a scene and its BVH, a map and its sampling tables, the lights
//! (with or without their strata). Every check comes before anything is
//! replaced, so that a refused upload leaves the previous one whole.

use mediancut_core::bvh::Bvh;
use mediancut_core::envmap::{EnvMap, EnvSampler};
use mediancut_core::lights::LightSet;
use mediancut_core::scene::Scene;

use super::{Renderer, UploadedEnvironment};
use crate::abi::{
    GpuLight, MATERIAL_ROW, NODE_ROW_TEXELS, SHADING_ROW, TRIANGLE_ROW, material_texels,
    node_texels, shading_texels, triangle_texels,
};
use crate::accel::SceneAccel;
use crate::error::{RenderError, validated};
use crate::pack::{PackedEnvironment, PackedStrata, PreparedScene, light_cdf, pack_lights};
use crate::pipelines::Tracer;
use crate::resources::{env_texels_texture, storage_buffer, texel_texture};

impl Renderer {
    /// Send a scene (and its BVH) to the GPU; with ray queries, build its
    /// acceleration structure from the BVH's triangle order.
    pub fn upload_scene(&mut self, scene: &Scene, bvh: &Bvh) -> Result<(), RenderError> {
        self.check_lost()?;
        // The kernels' traversal ends because the BVH is a tree
        // (shaders::Kernel::module): a BVH built elsewhere is checked here.
        bvh.validate_tree()?;
        let prepared = PreparedScene::new(scene, bvh);
        let side = self.device.limits().max_texture_dimension_2d as usize;
        for (what, count, per_row) in [
            ("BVH nodes", prepared.nodes.len(), NODE_ROW_TEXELS / 2),
            // Shading records, one per triangle, take the most texels.
            ("triangles", prepared.shading.len(), SHADING_ROW),
            ("triangles", prepared.triangles.len(), TRIANGLE_ROW),
            ("materials", prepared.materials.len(), MATERIAL_ROW),
        ] {
            let limit = side * per_row as usize;
            if count > limit {
                return Err(RenderError::SceneTooLarge {
                    what,
                    count,
                    limit,
                    per_row,
                });
            }
        }
        let texture_set = storage_buffer(
            &self.device,
            &self.queue,
            "texture set",
            bytemuck::cast_slice(&prepared.textures),
        )?;
        let accel = match self.tracer() {
            Tracer::RayQuery => Some(validated(&self.device, || {
                SceneAccel::build(
                    &self.device,
                    &self.queue,
                    &bvh.triangles,
                    prepared.surface_tests != 0,
                )
            })?),
            Tracer::Bvh => None,
        };
        let textures = validated(&self.device, || {
            let texture = |label, rows| texel_texture(&self.device, &self.queue, label, rows);
            Ok([
                texture("BVH nodes", node_texels(&prepared.nodes)),
                texture("triangles", triangle_texels(&prepared.triangles)),
                texture("shading", shading_texels(&prepared.shading)),
                texture("materials", material_texels(&prepared.materials)),
            ])
        })?;
        let b = &mut self.buffers;
        [b.nodes, b.triangles, b.shading, b.materials] = textures;
        b.textures = texture_set;
        if accel.is_some() {
            b.accel = accel;
        }
        self.raster
            .upload_scene(&self.device, &self.queue, bvh, &prepared);
        self.uploaded.ray_epsilon = prepared.ray_epsilon;
        self.uploaded.surface_tests = prepared.surface_tests;
        self.uploaded.scene = true;
        self.buffers_changed();
        Ok(())
    }

    /// Send an environment map and its sampling tables to the GPU.
    pub fn upload_environment(
        &mut self,
        map: &EnvMap,
        sampler: &EnvSampler,
    ) -> Result<(), RenderError> {
        self.check_lost()?;
        // The compensated distribution's tables beside the plain ones,
        // unless the two together pass the binding limit (a map near the
        // largest sampling grid): MIS then draws from the plain ones.
        let limit = self.device.limits().max_storage_buffer_binding_size;
        let mut packed = PackedEnvironment::new(map, sampler, true);
        if (packed.data.len() * 4) as u64 > limit {
            packed = PackedEnvironment::new(map, sampler, false);
        }
        let side = self.device.limits().max_texture_dimension_2d;
        if packed.width > side || packed.height > side {
            return Err(RenderError::MapTooLarge {
                width: packed.width,
                height: packed.height,
                limit: side,
            });
        }
        self.buffers.env = storage_buffer(
            &self.device,
            &self.queue,
            "environment map's sampling tables",
            bytemuck::cast_slice(&packed.data),
        )?;
        self.buffers.env_texels = validated(&self.device, || {
            Ok(env_texels_texture(&self.device, &self.queue, map))
        })?;
        // Finish the copies now, so that they count as the upload's time
        // (an 8K map's 512 MiB), not the first frame's.
        self.queue.submit([]);
        self.wait()?;
        self.uploaded.env = Some(UploadedEnvironment {
            width: packed.width,
            height: packed.height,
            cell: packed.cell,
            integral: packed.integral,
            layout: packed.layout,
            mis_integral: packed.mis_integral,
            mis_layout: packed.mis_layout,
        });
        self.buffers_changed();
        Ok(())
    }

    /// Send the median cut lights (those that carry energy) to the GPU.
    pub fn upload_lights(&mut self, set: &LightSet) -> Result<(), RenderError> {
        self.check_lost()?;
        self.send_lights(&pack_lights(set), &[], false)
    }

    /// Send the lights with their regions as strata of `map`'s sampling
    /// distribution: what median cut and stratified mode need.
    pub fn upload_strata(
        &mut self,
        set: &LightSet,
        map: &EnvMap,
        sampler: &EnvSampler,
    ) -> Result<(), RenderError> {
        self.check_lost()?;
        let strata = PackedStrata::new(set, map, sampler);
        self.send_lights(&strata.lights, &strata.tables, true)
    }

    fn send_lights(
        &mut self,
        lights: &[GpuLight],
        tables: &[f32],
        has_strata: bool,
    ) -> Result<(), RenderError> {
        let light_list = storage_buffer(
            &self.device,
            &self.queue,
            "light list",
            bytemuck::cast_slice(lights),
        )?;
        let strata = storage_buffer(
            &self.device,
            &self.queue,
            "strata",
            bytemuck::cast_slice(tables),
        )?;
        let cdf = storage_buffer(
            &self.device,
            &self.queue,
            "light cdf",
            bytemuck::cast_slice(&light_cdf(lights)),
        )?;
        self.buffers.lights = light_list;
        self.buffers.strata = strata;
        self.buffers.light_cdf = cdf;
        self.uploaded.light_count = lights.len() as u32;
        self.uploaded.has_strata = has_strata;
        self.buffers_changed();
        Ok(())
    }
}
