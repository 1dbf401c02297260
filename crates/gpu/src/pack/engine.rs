//! The engine rig as engine mode reads it (`engine` in engine.wgsl): the
//! sun, the SH irradiance coefficients, the prefiltered cube map's layout
//! and the split sum's DFG table. The cube itself is computed on the GPU
//! (prefilter.wgsl, `Renderer::upload_engine`).

use mediancut_core::brdf::{ALPHA_MIN, split_sum};
use mediancut_core::envmap::EnvMap;

use crate::abi::{ENGINE_HEADER_TEXELS, ENGINE_SH};

/// The sun of an engine rig: the direction toward it (world), its
/// irradiance (scale applied) and angular diameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineSun {
    pub direction: [f64; 3],
    pub irradiance: [f64; 3],
    pub angle_deg: f64,
}

/// What engine mode lights a scene with.
pub struct EngineRig<'a> {
    pub sun: Option<EngineSun>,
    /// `E_i` of the residual in docs/design.md's basis, world frame, scale
    /// applied.
    pub sh9_irradiance: [[f64; 3]; 9],
    /// The map without the sun, in its own frame and units (the frame's
    /// transform turns and scales it, as it does the map).
    pub residual: &'a EnvMap,
    /// The cube map's face side at roughness 0 (a power of two, 4 to 1024).
    pub cube_size: u32,
}

/// The default face side of the prefiltered cube map.
pub const CUBE_SIZE: u32 = 64;

/// The DFG table's side (n . v by roughness).
pub const DFG_SIZE: u32 = 32;

/// GGX samples for each DFG entry.
const DFG_SAMPLES: u32 = 1024;

/// The prefiltered cube map's mips: faces of `size`, `size / 2`, ... down
/// to 2 texels, mip `m` for roughness `m / (mips - 1)` (glTF-IBL-Sampler's
/// spacing), GGX alpha its square.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CubeLayout {
    pub size: u32,
    pub mips: u32,
}

impl CubeLayout {
    /// The layout for faces of `size`, or why it cannot be.
    pub fn new(size: u32) -> Result<Self, String> {
        if !(4..=1024).contains(&size) || !size.is_power_of_two() {
            return Err(format!(
                "the cube map's size must be a power of two from 4 to 1024, not {size}"
            ));
        }
        Ok(CubeLayout {
            size,
            mips: size.trailing_zeros(),
        })
    }

    pub fn side(&self, mip: u32) -> u32 {
        self.size >> mip
    }

    /// Where mip `mip` starts among the cube's texels: the sum over the
    /// mips before it of 6 sides squared, `8 (size^2 - side^2)` for a
    /// power-of-two size, as engine.wgsl computes it.
    pub fn offset(&self, mip: u32) -> u64 {
        let (size, side) = (self.size as u64, self.side(mip) as u64);
        8 * (size * size - side * side)
    }

    /// All the cube's texels.
    pub fn texels(&self) -> u64 {
        self.offset(self.mips)
    }

    /// The perceptual roughness of mip `mip`.
    pub fn roughness(&self, mip: u32) -> f32 {
        mip as f32 / (self.mips - 1) as f32
    }

    /// The GGX alpha of mip `mip` (0 for the mirror mip).
    pub fn alpha(&self, mip: u32) -> f32 {
        match mip {
            0 => 0.0,
            _ => (self.roughness(mip).powi(2)).max(ALPHA_MIN as f32),
        }
    }

    /// GGX samples a texel of mip `mip`: more where the lobe is wide.
    pub fn samples(&self, mip: u32) -> u32 {
        (4096u32 << mip).min(65536)
    }
}

/// The engine buffer's texels: the header, where the cube's mips go, then
/// the DFG table. Returns the header and table, and where each starts.
pub struct PackedEngine {
    pub header: Vec<[f32; 4]>,
    pub cube_offset: u64,
    pub dfg_offset: u64,
    pub dfg: Vec<[f32; 4]>,
    pub texels: u64,
}

impl PackedEngine {
    pub fn new(rig: &EngineRig, layout: &CubeLayout) -> Self {
        let cube_offset = ENGINE_HEADER_TEXELS as u64;
        let dfg_offset = cube_offset + layout.texels();
        let (direction, irradiance, cos_half) = match rig.sun {
            Some(s) => (
                s.direction,
                s.irradiance,
                (0.5 * s.angle_deg).to_radians().cos(),
            ),
            None => ([0.0, 1.0, 0.0], [0.0; 3], 1.0),
        };
        let f = |v: [f64; 3], w: f64| [v[0] as f32, v[1] as f32, v[2] as f32, w as f32];
        let mut header = vec![
            f(direction, cos_half),
            f(irradiance, layout.size as f64),
            [
                layout.mips as f32,
                DFG_SIZE as f32,
                cube_offset as f32,
                dfg_offset as f32,
            ],
        ];
        debug_assert_eq!(header.len(), ENGINE_SH as usize);
        header.extend(rig.sh9_irradiance.iter().map(|&c| f(c, 0.0)));
        PackedEngine {
            header,
            cube_offset,
            dfg_offset,
            dfg: dfg_table().to_vec(),
            texels: dfg_offset + (DFG_SIZE * DFG_SIZE) as u64,
        }
    }
}

/// The split sum's (A, B) at the centres of a DFG_SIZE x DFG_SIZE grid:
/// rows by perceptual roughness, columns by n . v. Computed once (about
/// 10 ms): the viewer re-uploads the rig on every rotation.
pub fn dfg_table() -> &'static [[f32; 4]] {
    static TABLE: std::sync::OnceLock<Vec<[f32; 4]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(compute_dfg_table)
}

fn compute_dfg_table() -> Vec<[f32; 4]> {
    let n = DFG_SIZE;
    let mut table = Vec::with_capacity((n * n) as usize);
    for row in 0..n {
        let roughness = (row as f64 + 0.5) / n as f64;
        let alpha = (roughness * roughness).max(ALPHA_MIN);
        for column in 0..n {
            let n_dot_v = (column as f64 + 0.5) / n as f64;
            let [a, b] = split_sum(n_dot_v, alpha, DFG_SAMPLES);
            table.push([a as f32, b as f32, 0.0, 0.0]);
        }
    }
    table
}

#[cfg(test)]
mod tests {
    use super::CubeLayout;

    #[test]
    fn mip_offsets_are_the_sum_of_the_faces_before_them() {
        for size in [4u32, 8, 64, 256, 1024] {
            let layout = CubeLayout::new(size).unwrap();
            let mut summed = 0u64;
            for mip in 0..=layout.mips {
                assert_eq!(layout.offset(mip), summed, "size {size}, mip {mip}");
                if mip < layout.mips {
                    summed += 6 * (layout.side(mip) as u64).pow(2);
                }
            }
        }
    }
}
