//! Partitions of an equirectangular map into rectangles of pixels: the
//! framework both light-extraction methods share ([`Region`], the recursive
//! loop, the light-count rule) and one file per method.
//!
//! **Light counts.** For `n = 2^k` every region is split `k` times, level by
//! level: exactly the papers' partition. For other `n`, the map is first cut
//! into `2^floor(log2 n)` regions, then the remaining regions needed are made
//! by splitting, one at a time, the region of greatest priority (median cut:
//! energy; variance minimization: variance; ties: the earliest region). A
//! one-pixel region cannot be split: at a level it is carried over whole, and
//! the shortfall is made up afterwards by splitting the regions of greatest
//! priority that can still be split. So the result always has exactly `n`
//! regions; `n` above the map's pixel count is an error.

pub mod median_cut;
pub mod variance;

use crate::envmap::EnvMap;

pub use median_cut::EnergyTable;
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
}

impl Method {
    pub const ALL: [Method; 2] = [Method::MedianCut, Method::Variance];

    pub fn name(self) -> &'static str {
        match self {
            Method::MedianCut => "median-cut",
            Method::Variance => "variance",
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
            other => Err(format!(
                "unknown method '{other}' (expected median-cut or variance)"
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
}

/// Partition a map into exactly `n` regions with the given method.
pub fn partition_map(
    map: &EnvMap,
    method: Method,
    n: usize,
) -> Result<Vec<Region>, PartitionError> {
    match method {
        Method::MedianCut => partition(&EnergyTable::new(map), n),
        Method::Variance => partition(&MomentTables::new(map), n),
    }
}

/// The recursive partition both methods share (see the module docs for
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
    let levels = usize::BITS - 1 - n.leading_zeros();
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
    while regions.len() < n {
        let (index, _) = regions
            .iter()
            .enumerate()
            .filter(|(_, r)| r.pixels() > 1)
            .map(|(i, r)| (i, splitter.priority(r)))
            .fold((usize::MAX, f64::NEG_INFINITY), |best, cur| {
                if cur.1 > best.1 { cur } else { best }
            });
        // n <= pixel count guarantees a splittable region exists.
        let (a, b) = splitter
            .split(&regions[index])
            .expect("region has more than one pixel");
        regions[index] = a;
        regions.insert(index + 1, b);
    }
    Ok(regions)
}
