//! Dispatch planning, a pure function of the frame's shape: which rows,
//! samples and lights each dispatch covers. Dispatches stay small enough
//! to keep under GPU watchdogs and to report progress, and no invocation
//! sums more lights than lavapipe (Mesa 22.3) finishes reliably.

use crate::pipelines::Mode;

/// Rays per dispatch we aim for: a fifth to half a second on lavapipe
/// with 2 cores, a few milliseconds on a desktop GPU. Each dispatch ends
/// when lavapipe's slowest thread does, and four times fewer of them than
/// at 2^20 made renders 2-10 % faster on lavapipe (docs/performance.md).
pub const RAYS_PER_DISPATCH: u64 = 1 << 22;
/// Most lights one sample of one dispatch sums (see lighting.wgsl).
pub const LIGHTS_PER_DISPATCH: u32 = 128;
/// Most samples per pixel one environment dispatch takes, which bounds the
/// work of one invocation the same way.
pub const SAMPLES_PER_DISPATCH: u32 = 64;

/// The row permutation of a dispatch of `rows` rows: invocation row r shades
/// row (r x stride) mod rows of the dispatch's band (pixel_index in
/// frame.wgsl). lavapipe hands each of its threads one contiguous range of
/// a dispatch's workgroups; with rows in order one thread got the sky and
/// the other the ground, and a core stood idle a quarter of the time on the
/// built-in scene. The stride nearest rows / phi that is coprime with rows
/// (so the map is a permutation) spreads every contiguous range over the
/// whole band.
pub fn row_stride(rows: u32) -> u32 {
    let rows = rows.max(1);
    let gcd = |mut a: u32, mut b: u32| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    // The coprime stride nearest rows / phi (1 is coprime with anything).
    let ideal = (rows as f64 * 0.618_034).round() as u32;
    (0..rows)
        .flat_map(|d| [ideal.saturating_sub(d), ideal + d])
        .find(|&s| s >= 1 && gcd(s, rows) == 1)
        .unwrap_or(1)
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
    /// Rays per pixel sample at most: the camera ray, one shadow ray per
    /// light a sample evaluates, and the frame's map samples (environment
    /// mode's, MIS's BRDF sample, median cut's specular sample).
    pub rays_per_sample: u32,
}

impl Dispatch {
    /// Rays the dispatch traces at most, for a frame `width` pixels wide.
    pub fn rays(&self, width: u32) -> u64 {
        self.rows as u64 * width as u64 * self.samples as u64 * self.rays_per_sample as u64
    }
}

/// The interleave for a frame of `spp` samples per pixel and `lights`
/// lights: the largest divisor of `spp` that is at most `lights`. Then
/// every light is evaluated `spp / interleave` times per pixel (once when
/// `spp <= lights`), the same number of times for all, so that the pixel
/// sums every light exactly; and as `spp` grows past `lights`, each light
/// gets more sub-pixel positions and the result converges to evaluating
/// all lights at every sample.
pub fn interleave_for(spp: u32, lights: u32) -> u32 {
    let limit = lights.max(1);
    (1..=spp.max(1))
        .rev()
        .find(|d| spp.is_multiple_of(*d) && *d <= limit)
        .unwrap_or(1)
}

/// The chunks of lights a frame's samples are split into (each retraces
/// the camera ray): at most LIGHTS_PER_DISPATCH lights a sample each; 1
/// when the frame does not use the lights.
pub fn light_chunks(shape: &FrameShape) -> u32 {
    match shape.uses_lights {
        true => lights_per_sample(shape.light_count, shape.light_interleave)
            .div_ceil(LIGHTS_PER_DISPATCH)
            .max(1),
        false => 1,
    }
}

/// Lights one pixel sample evaluates at most, out of `lights`, when every
/// `interleave`-th is taken.
pub fn lights_per_sample(lights: u32, interleave: u32) -> u32 {
    lights.div_ceil(interleave.max(1))
}

/// What a plan depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameShape {
    pub mode: Mode,
    pub width: u32,
    pub height: u32,
    /// Lights with energy uploaded (median cut).
    pub light_count: u32,
    /// Whether the frame goes through the lights: median cut and
    /// stratified always, environment when delta lights are added to it.
    pub uses_lights: bool,
    /// Environment and stratified mode: a BRDF sample (and shadow ray)
    /// beside each map sample (each sample's regions).
    pub mis: bool,
    /// Median cut with the specular lobe from the map: one more shadow ray
    /// a sample (in the first chunk of lights).
    pub specular_map: bool,
    /// Median cut: each pixel sample evaluates every `light_interleave`-th
    /// light (1: all of them; see median_cut.wgsl).
    pub light_interleave: u32,
    /// Rays one dispatch aims for.
    pub dispatch_rays: u64,
    /// Camera rays by rasterization: the samples of a block (one pass of
    /// the rasterizer each), which no dispatch straddles; 0 for none.
    pub sample_block: u32,
}

/// The dispatches that add `samples` samples per pixel, starting at sample
/// `first_sample`: samples in the outer loop, bands of rows inside, and
/// every chunk of lights of a band next to each other.
pub fn plan(shape: &FrameShape, first_sample: u32, samples: u32) -> Vec<Dispatch> {
    let (w, h) = (shape.width, shape.height);
    // A chunk holds as many lights as one sample evaluates LIGHTS_PER_DISPATCH of.
    let stride = shape.light_interleave.max(1);
    let chunk = LIGHTS_PER_DISPATCH.saturating_mul(stride);
    let chunks: Vec<(u32, u32)> = (0..light_chunks(shape))
        .map(|c| match shape.uses_lights && shape.light_count > 0 {
            true => (
                c * chunk,
                (c * chunk).saturating_add(chunk).min(shape.light_count),
            ),
            false => (0, 0),
        })
        .collect();
    let lights = match shape.uses_lights {
        true => lights_per_sample(chunk.min(shape.light_count), stride) as u64,
        false => 0,
    };
    let rays_per_sample = 1 + match shape.mode {
        Mode::MedianCut => lights.max(1) + shape.specular_map as u64,
        Mode::Stratified => lights.max(1) + shape.mis as u64,
        Mode::Environment => 1 + shape.mis as u64 + lights,
        // The sun's shadow ray.
        Mode::Engine => 1,
    };
    let pixel_samples = (shape.dispatch_rays / rays_per_sample).max(1);
    let rows = ((pixel_samples / w as u64) as u32).clamp(1, h);
    let max_per_dispatch = match shape.mode {
        Mode::MedianCut | Mode::Stratified => {
            (SAMPLES_PER_DISPATCH as u64 / rays_per_sample).max(1) as u32
        }
        Mode::Environment | Mode::Engine => SAMPLES_PER_DISPATCH,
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
        let mut n = per_dispatch.min(samples - s);
        if shape.sample_block > 0 {
            n = n.min(shape.sample_block - (first_sample + s) % shape.sample_block);
        }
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
                    rays_per_sample: rays_per_sample as u32,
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
            uses_lights: mode.uses_lights(),
            mis: false,
            specular_map: false,
            light_interleave: 1,
            dispatch_rays: RAYS_PER_DISPATCH,
            sample_block: 0,
        }
    }

    /// Every (pixel row, sample, light) is covered exactly once.
    fn assert_covers(shape: &FrameShape, first: u32, samples: u32) {
        let plan = plan(shape, first, samples);
        let chunked = shape.uses_lights && shape.light_count > 0;
        let lights = if chunked {
            shape.light_count as usize
        } else {
            1
        };
        let mut seen = vec![0u8; shape.height as usize * samples as usize * lights];
        for d in &plan {
            assert!(d.rows >= 1 && d.samples >= 1);
            let per_sample =
                lights_per_sample(d.light_end - d.light_offset, shape.light_interleave);
            assert!(per_sample <= LIGHTS_PER_DISPATCH);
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
    fn no_dispatch_straddles_a_block_of_rasterized_samples() {
        for block in [1, 4, 16, 64] {
            for (w, h) in [(8, 8), (320, 240), (2000, 1500)] {
                let s = FrameShape {
                    sample_block: block,
                    ..shape(Mode::Environment, w, h, 0)
                };
                for (first, samples) in [(0, 100), (3, 61), (63, 2)] {
                    let p = plan(&s, first, samples);
                    for d in &p {
                        let last = d.first_sample + d.samples - 1;
                        assert_eq!(d.first_sample / block, last / block, "{d:?}");
                    }
                    assert_covers(&s, first, samples);
                }
            }
        }
        // Small frames still take whole blocks in one dispatch.
        let s = FrameShape {
            sample_block: 16,
            ..shape(Mode::Environment, 8, 8, 0)
        };
        assert_eq!(plan(&s, 0, 64).len(), 4);
    }

    #[test]
    fn interleave_divides_the_samples_and_never_exceeds_the_lights() {
        assert_eq!(interleave_for(16, 256), 16);
        assert_eq!(interleave_for(16, 10), 8);
        assert_eq!(interleave_for(12, 5), 4);
        assert_eq!(interleave_for(7, 3), 1);
        assert_eq!(interleave_for(1, 64), 1);
        assert_eq!(interleave_for(64, 0), 1);
        for spp in 1..50 {
            for lights in 0..20 {
                let i = interleave_for(spp, lights);
                assert!(spp.is_multiple_of(i) && i <= lights.max(1));
            }
        }
    }

    #[test]
    fn interleaved_lights_need_fewer_chunks_and_rays() {
        let all = shape(Mode::MedianCut, 320, 240, 256);
        let interleaved = FrameShape {
            light_interleave: 16,
            ..all
        };
        // 256 lights over 16 samples: 16 a sample, one chunk, no retrace.
        let p = plan(&interleaved, 0, 16);
        assert!(p.iter().all(|d| (d.light_offset, d.light_end) == (0, 256)));
        assert_eq!(p[0].rays_per_sample, 17);
        let p_all = plan(&all, 0, 16);
        assert!(p_all.iter().any(|d| d.light_offset == 128));
        assert_eq!(p_all[0].rays_per_sample, 129);
        assert_covers(&interleaved, 0, 16);
    }

    #[test]
    fn the_specular_sample_counts_in_the_dispatch_size() {
        // One light a sample: 2 rays a pixel sample, 3 with the specular
        // lobe's own shadow ray, so dispatches get two thirds of the pixels.
        let base = FrameShape {
            light_interleave: 64,
            dispatch_rays: 1 << 20,
            ..shape(Mode::MedianCut, 1024, 1024, 64)
        };
        let with = FrameShape {
            specular_map: true,
            ..base
        };
        let rows = |s: &FrameShape| plan(s, 0, 1)[0].rows as u64;
        let (plain, specular) = (rows(&base), rows(&with));
        // And in the rays the viewer's per-frame budget counts.
        assert_eq!(
            (
                plan(&base, 0, 1)[0].rays_per_sample,
                plan(&with, 0, 1)[0].rays_per_sample
            ),
            (2, 3)
        );
        assert!(plain * 1024 * 2 <= 1 << 20 && specular * 1024 * 3 <= 1 << 20);
        assert!(
            specular < plain,
            "{specular} rows with the specular ray, {plain} without"
        );
        assert_covers(&with, 0, 4);
    }

    #[test]
    fn plans_cover_every_row_sample_and_light_once() {
        for mode in [Mode::MedianCut, Mode::Environment, Mode::Stratified] {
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

    #[test]
    fn row_strides_permute_the_rows_and_spread_each_range_over_the_band() {
        for rows in 1..=600u32 {
            let stride = row_stride(rows);
            let mut seen = vec![false; rows as usize];
            for r in 0..rows {
                let y = (r * stride % rows) as usize;
                assert!(
                    !seen[y],
                    "rows {rows}: stride {stride} shades row {y} twice"
                );
                seen[y] = true;
            }
            // Each half and each quarter of the invocation rows (one
            // lavapipe thread's share on two or four cores) reaches into
            // both halves of the band about evenly.
            if rows >= 16 {
                let q = rows / 4;
                for part in [
                    0..rows / 2,
                    rows / 2..rows,
                    0..q,
                    q..2 * q,
                    2 * q..3 * q,
                    3 * q..rows,
                ] {
                    let upper = part
                        .clone()
                        .filter(|r| r * stride % rows < rows / 2)
                        .count();
                    let n = part.len() as f64;
                    let share = upper as f64 / n;
                    let slack = 0.1 + 1.0 / n;
                    assert!(
                        (share - 0.5).abs() <= slack,
                        "rows {rows}: {share} of {part:?} in the upper half"
                    );
                }
            }
        }
        assert_eq!(row_stride(1), 1);
    }
}
