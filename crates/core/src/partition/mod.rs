//! Partitions of an equirectangular map into rectangles of pixels: the
//! framework the methods share ([`Region`], the recursive loop, the
//! light-count rule) and one file per method.
//!
//! **Light counts.** For median cut and variance minimization, for `n = 2^k`
//! every region is split `k` times, level by
//! level: exactly the papers' partition. For other `n`, the map is first cut
//! into `2^floor(log2 n)` regions, then the remaining regions needed are made
//! by splitting, one at a time, the region of greatest priority (median cut:
//! energy; variance minimization: variance; ties: the earliest region). A
//! one-pixel region cannot be split: at a level it is carried over whole, and
//! the shortfall is made up afterwards by splitting the regions of greatest
//! priority that can still be split. So the result always has exactly `n`
//! regions; `n` above the map's pixel count is an error. The stratified
//! estimator's regions ([`strata`]) skip the whole levels: every split goes
//! by priority from the whole map on.

pub mod median_cut;
pub mod strata;
pub mod variance;

use crate::envmap::EnvMap;

pub use median_cut::EnergyTable;
pub use strata::{Integrand, StrataTables};
pub use variance::MomentTables;

/// How the map is partitioned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Debevec 2005: split at the energy median across the longest side.
    #[default]
    MedianCut,
    /// Viriyothai & Debevec 2009: split where the larger half's variance of direction is least.
    Variance,
    /// Strata for the stratified estimator (`strata`): the region of
    /// greatest error bound split first, for an integrand smooth across
    /// each region.
    Strata,
    /// Strata for the stratified estimator where what is left is
    /// visibility's edges (`strata`, [`Integrand::Edges`]): the region of
    /// greatest energy squared times angular spread split first.
    Visibility,
}

impl Method {
    /// Stratified mode's partition where none is asked for: the strata
    /// for visibility's edges, which beat median cut's regions at equal
    /// time on sunny maps and match them elsewhere (docs/performance.md).
    /// Median cut's lights keep the default, median cut.
    pub const STRATIFIED_DEFAULT: Method = Method::Visibility;

    pub const ALL: [Method; 4] = [
        Method::MedianCut,
        Method::Variance,
        Method::Strata,
        Method::Visibility,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Method::MedianCut => "median-cut",
            Method::Variance => "variance",
            Method::Strata => "strata",
            Method::Visibility => "visibility",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "median-cut" | "median_cut" | "mediancut" => Ok(Method::MedianCut),
            "variance" | "variance-minimization" => Ok(Method::Variance),
            "strata" => Ok(Method::Strata),
            "visibility" => Ok(Method::Visibility),
            other => Err(format!(
                "unknown method '{other}' (expected median-cut, variance, strata or visibility)"
            )),
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PartitionError {
    #[error("the light count must be at least 1")]
    NoLights,
    #[error(
        "{lights} lights were asked of a {width}x{height} map, which has only {} pixels; ask for fewer lights",
        *width as u64 * *height as u64
    )]
    TooManyLights {
        lights: usize,
        width: u32,
        height: u32,
    },
}

/// A rectangle of pixels `[x0, x1) x [y0, y1)`, never empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Region {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Region {
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
    pub fn pixels(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }
    pub fn contains_uv(&self, u: f64, v: f64, map_width: u32, map_height: u32) -> bool {
        let (x, y) = (u * map_width as f64, v * map_height as f64);
        x >= self.x0 as f64 && x <= self.x1 as f64 && y >= self.y0 as f64 && y <= self.y1 as f64
    }
}

/// One partition method: how a region is split and which region is split
/// next when the light count is not a power of two.
pub trait Splitter {
    /// The map's size in pixels.
    fn size(&self) -> (u32, u32);
    /// Split a region in two; `None` for a single pixel.
    fn split(&self, r: &Region) -> Option<(Region, Region)>;
    /// Among the regions that can be split, the one of greatest priority is split next.
    fn priority(&self, r: &Region) -> f64;
    /// Whether the partition begins with whole levels (every region split
    /// at once, as the papers do) before splitting by priority; if not,
    /// every split goes by priority from the whole map on.
    fn whole_levels(&self) -> bool {
        true
    }
}

/// The most texels the methods of moments (variance, strata, visibility)
/// build their tables over: five f64 summed-area tables and the energy's
/// rows, 48 bytes a texel, 192 MiB here, where a 16384 x 8192 map would
/// take 6 GiB.
const MOMENT_TEXELS: u64 = 1 << 22;

/// Partition a map into exactly `n` regions with the given method.
///
/// The methods of moments cut a map of more than `MOMENT_TEXELS` texels at
/// a coarser resolution: blocks of f x f texels (f a power of two, the
/// least that fits, but never fewer blocks than regions) averaged into one,
/// the regions scaled back by f. They tile the map as any partition does
/// (each region still holds whole texels, so stratified mode stays
/// unbiased); their borders lie on block edges. Median cut, whose table is
/// one f64 a texel, always cuts the map itself.
pub fn partition_map(
    map: &EnvMap,
    method: Method,
    n: usize,
) -> Result<Vec<Region>, PartitionError> {
    partition_within(map, method, n, MOMENT_TEXELS)
}

fn partition_within(
    map: &EnvMap,
    method: Method,
    n: usize,
    moment_texels: u64,
) -> Result<Vec<Region>, PartitionError> {
    let direct = |map: &EnvMap| match method {
        Method::MedianCut => partition(&EnergyTable::new(map), n),
        Method::Variance => partition(&MomentTables::new(map), n),
        Method::Strata => partition(&StrataTables::new(map, Integrand::Smooth), n),
        Method::Visibility => partition(&StrataTables::new(map, Integrand::Edges), n),
    };
    let (w, h) = (map.width(), map.height());
    let blocks = |f: u32| w.div_ceil(f) as u64 * h.div_ceil(f) as u64;
    let mut f = 1u32;
    while method != Method::MedianCut && blocks(f) > moment_texels && blocks(2 * f) >= n as u64 {
        f *= 2;
    }
    if f == 1 {
        return direct(map);
    }
    let coarse = coarsened(map, f);
    let regions = direct(&coarse)?;
    Ok(regions
        .into_iter()
        .map(|r| Region {
            x0: r.x0 * f,
            y0: r.y0 * f,
            x1: (r.x1 * f).min(w),
            y1: (r.y1 * f).min(h),
        })
        .collect())
}

/// `map` with each block of `f` x `f` texels (fewer at the right and
/// bottom edges) averaged into one.
fn coarsened(map: &EnvMap, f: u32) -> EnvMap {
    let (w, h) = (map.width(), map.height());
    let (cw, ch) = (w.div_ceil(f), h.div_ceil(f));
    let mut texels = vec![[0.0f32; 3]; cw as usize * ch as usize];
    for cy in 0..ch {
        for cx in 0..cw {
            let mut sum = [0.0f64; 3];
            let mut count = 0u32;
            for y in cy * f..((cy + 1) * f).min(h) {
                for x in cx * f..((cx + 1) * f).min(w) {
                    let t = map.texel(x, y);
                    for c in 0..3 {
                        sum[c] += t[c] as f64;
                    }
                    count += 1;
                }
            }
            texels[(cy * cw + cx) as usize] = sum.map(|s| (s / count as f64) as f32);
        }
    }
    EnvMap::from_texels(&map.name, cw, ch, texels)
}

/// The recursive partition every method shares (see the module docs for
/// the rule).
pub fn partition(splitter: &impl Splitter, n: usize) -> Result<Vec<Region>, PartitionError> {
    let (w, h) = splitter.size();
    if n == 0 {
        return Err(PartitionError::NoLights);
    }
    if n as u64 > w as u64 * h as u64 {
        return Err(PartitionError::TooManyLights {
            lights: n,
            width: w,
            height: h,
        });
    }
    let mut regions = vec![Region {
        x0: 0,
        y0: 0,
        x1: w,
        y1: h,
    }];
    let levels = if splitter.whole_levels() {
        usize::BITS - 1 - n.leading_zeros()
    } else {
        0
    };
    for _ in 0..levels {
        let mut next = Vec::with_capacity(regions.len() * 2);
        for r in &regions {
            match splitter.split(r) {
                Some((a, b)) => {
                    next.push(a);
                    next.push(b);
                }
                None => next.push(*r),
            }
        }
        regions = next;
    }
    // Each region's priority, NEG_INFINITY for one that cannot be split.
    let priority = |r: &Region| {
        if r.pixels() > 1 {
            splitter.priority(r)
        } else {
            f64::NEG_INFINITY
        }
    };
    let mut priorities: Vec<f64> = regions.iter().map(priority).collect();
    while regions.len() < n {
        let (index, _) =
            priorities
                .iter()
                .enumerate()
                .fold((usize::MAX, f64::NEG_INFINITY), |best, (i, &p)| {
                    if p > best.1 { (i, p) } else { best }
                });
        // n <= pixel count guarantees a splittable region exists.
        let (a, b) = splitter
            .split(&regions[index])
            .expect("region has more than one pixel");
        regions[index] = a;
        priorities[index] = priority(&a);
        regions.insert(index + 1, b);
        priorities.insert(index + 1, priority(&b));
    }
    Ok(regions)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A map of `w` x `h` with a gradient and a bright spot.
    fn sunny(w: u32, h: u32) -> EnvMap {
        let texels = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let sun = if (x, y) == (w / 3, h / 4) { 400.0 } else { 0.0 };
                [0.2 + 0.01 * x as f32 + sun, 0.3 + 0.02 * y as f32, 0.5]
            })
            .collect();
        EnvMap::from_texels("sunny", w, h, texels)
    }

    fn tiles(regions: &[Region], w: u32, h: u32) -> bool {
        let mut owner = vec![0u8; (w * h) as usize];
        for r in regions {
            for y in r.y0..r.y1 {
                for x in r.x0..r.x1 {
                    owner[(y * w + x) as usize] += 1;
                }
            }
        }
        owner.iter().all(|&o| o == 1)
    }

    #[test]
    fn a_large_map_is_cut_by_moments_at_a_coarser_resolution() {
        for (w, h) in [(64u32, 32u32), (66, 33)] {
            let map = sunny(w, h);
            for method in [Method::Variance, Method::Strata, Method::Visibility] {
                // 256 texels at most: blocks of 4 x 4 (17 x 9 of them for 66 x 33).
                let regions = partition_within(&map, method, 40, 256).unwrap();
                assert_eq!(regions.len(), 40, "{method}");
                assert!(tiles(&regions, w, h), "{method} {w}x{h}");
                let on_blocks = |v: u32, side: u32| v.is_multiple_of(4) || v == side;
                assert!(
                    regions.iter().all(|r| on_blocks(r.x0, w)
                        && on_blocks(r.x1, w)
                        && on_blocks(r.y0, h)
                        && on_blocks(r.y1, h)),
                    "{method}: a border off the 4-texel blocks"
                );
                // Within the limit, the map itself is cut.
                assert_eq!(
                    partition_within(&map, method, 40, u64::MAX).unwrap(),
                    partition_map(&map, method, 40).unwrap()
                );
            }
            // Never fewer blocks than regions: 200 regions keep blocks of 2.
            let regions = partition_within(&map, Method::Visibility, 200, 64).unwrap();
            assert_eq!(regions.len(), 200);
            assert!(tiles(&regions, w, h));
            // Median cut always cuts the map itself.
            assert_eq!(
                partition_within(&map, Method::MedianCut, 40, 16).unwrap(),
                partition_map(&map, Method::MedianCut, 40).unwrap()
            );
        }
    }
}
