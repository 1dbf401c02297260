//! Dispatch planning, a pure function of the frame's shape: which rows,
//! samples and lights each dispatch covers. Dispatches stay small enough
//! to keep under GPU watchdogs and to report progress, and no invocation
//! sums more lights than lavapipe (Mesa 22.3) finishes reliably.

/// Rays per dispatch we aim for: about a quarter of a second on lavapipe,
/// a millisecond on a desktop GPU.
pub const RAYS_PER_DISPATCH: u64 = 1 << 20;
/// Most lights one median cut dispatch sums (see median_cut.wgsl).
pub const LIGHTS_PER_DISPATCH: u32 = 128;
/// Most samples per pixel one environment dispatch takes, which bounds the
/// work of one invocation the same way.
pub const SAMPLES_PER_DISPATCH: u32 = 64;

/// Which lighting a frame uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The median cut lights, one shadow ray per light.
    MedianCut,
    /// The full map, importance-sampled (the ground truth).
    Environment,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::MedianCut => "median-cut",
            Mode::Environment => "environment",
        }
    }
}

/// One dispatch of a frame: rows `row .. row + rows`, samples
/// `first_sample .. first_sample + samples`, lights `light_offset .. light_end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dispatch {
    pub row: u32,
    pub rows: u32,
    pub first_sample: u32,
    pub samples: u32,
    pub light_offset: u32,
    pub light_end: u32,
}

impl Dispatch {
    /// Rays per pixel sample at most: the camera ray and one shadow ray per
    /// light of the chunk (or the one map sample).
    pub fn rays_per_pixel_sample(&self) -> u64 {
        1 + (self.light_end - self.light_offset).max(1) as u64
    }

    /// Rays the dispatch traces at most, for a frame `width` pixels wide.
    pub fn rays(&self, width: u32) -> u64 {
        self.rows as u64 * width as u64 * self.samples as u64 * self.rays_per_pixel_sample()
    }
}

/// What a plan depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameShape {
    pub mode: Mode,
    pub width: u32,
    pub height: u32,
    /// Lights with energy uploaded (median cut).
    pub light_count: u32,
    /// Rays one dispatch aims for.
    pub dispatch_rays: u64,
}

/// The dispatches that add `samples` samples per pixel, starting at sample
/// `first_sample`: samples in the outer loop, bands of rows inside, and
/// every chunk of lights of a band next to each other.
pub fn plan(shape: &FrameShape, first_sample: u32, samples: u32) -> Vec<Dispatch> {
    let (w, h) = (shape.width, shape.height);
    let chunks: Vec<(u32, u32)> = match shape.mode {
        Mode::MedianCut if shape.light_count > 0 => (0..shape.light_count)
            .step_by(LIGHTS_PER_DISPATCH as usize)
            .map(|k| (k, (k + LIGHTS_PER_DISPATCH).min(shape.light_count)))
            .collect(),
        _ => vec![(0, 0)],
    };
    let rays_per_sample = 1 + match shape.mode {
        Mode::MedianCut => LIGHTS_PER_DISPATCH.min(shape.light_count).max(1) as u64,
        Mode::Environment => 1,
    };
    let pixel_samples = (shape.dispatch_rays / rays_per_sample).max(1);
    let rows = ((pixel_samples / w as u64) as u32).clamp(1, h);
    let max_per_dispatch = match shape.mode {
        Mode::MedianCut => (SAMPLES_PER_DISPATCH as u64 / rays_per_sample).max(1) as u32,
        Mode::Environment => SAMPLES_PER_DISPATCH,
    };
    let per_dispatch = if rows >= h {
        ((pixel_samples / (w as u64 * h as u64)) as u32)
            .clamp(1, max_per_dispatch.min(samples.max(1)))
    } else {
        1
    };
    let mut plan = Vec::new();
    let mut s = 0;
    while s < samples {
        let n = per_dispatch.min(samples - s);
        let mut row = 0;
        while row < h {
            for &(light_offset, light_end) in &chunks {
                plan.push(Dispatch {
                    row,
                    rows: rows.min(h - row),
                    first_sample: first_sample + s,
                    samples: n,
                    light_offset,
                    light_end,
                });
            }
            row += rows;
        }
        s += n;
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(mode: Mode, width: u32, height: u32, light_count: u32) -> FrameShape {
        FrameShape {
            mode,
            width,
            height,
            light_count,
            dispatch_rays: RAYS_PER_DISPATCH,
        }
    }

    /// Every (pixel row, sample, light) is covered exactly once.
    fn assert_covers(shape: &FrameShape, first: u32, samples: u32) {
        let plan = plan(shape, first, samples);
        let chunked = shape.mode == Mode::MedianCut && shape.light_count > 0;
        let lights = if chunked {
            shape.light_count as usize
        } else {
            1
        };
        let mut seen = vec![0u8; shape.height as usize * samples as usize * lights];
        for d in &plan {
            assert!(d.rows >= 1 && d.samples >= 1);
            assert!(d.light_end - d.light_offset <= LIGHTS_PER_DISPATCH);
            for row in d.row..d.row + d.rows {
                for s in d.first_sample..d.first_sample + d.samples {
                    let lights_of = if chunked {
                        d.light_offset..d.light_end
                    } else {
                        0..1
                    };
                    for k in lights_of {
                        let i = ((row as usize * samples as usize) + (s - first) as usize) * lights
                            + k as usize;
                        seen[i] += 1;
                    }
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1), "{shape:?}");
    }

    #[test]
    fn plans_cover_every_row_sample_and_light_once() {
        for mode in [Mode::MedianCut, Mode::Environment] {
            for (w, h) in [(1, 1), (7, 3), (800, 600), (4096, 17)] {
                for lights in [0, 1, 64, 128, 129, 300] {
                    assert_covers(&shape(mode, w, h, lights), 0, 3);
                    assert_covers(&shape(mode, w, h, lights), 5, 1);
                }
            }
        }
    }

    #[test]
    fn dispatches_stay_near_the_ray_budget() {
        for mode in [Mode::MedianCut, Mode::Environment] {
            let s = shape(mode, 800, 600, 256);
            for d in plan(&s, 0, 16) {
                // One band of rows is the smallest unit, so a dispatch may
                // exceed the budget only when a single row does.
                let one_row = Dispatch { rows: 1, ..d }.rays(s.width);
                assert!(d.rays(s.width) <= RAYS_PER_DISPATCH.max(one_row), "{d:?}");
            }
        }
    }

    #[test]
    fn median_cut_chunks_lights_and_small_frames_take_many_samples() {
        let s = shape(Mode::MedianCut, 8, 8, 300);
        let p = plan(&s, 0, 1);
        let chunks: Vec<(u32, u32)> = p.iter().map(|d| (d.light_offset, d.light_end)).collect();
        assert_eq!(chunks, vec![(0, 128), (128, 256), (256, 300)]);
        let p = plan(&shape(Mode::Environment, 8, 8, 0), 0, 100);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].samples, SAMPLES_PER_DISPATCH);
    }
}
