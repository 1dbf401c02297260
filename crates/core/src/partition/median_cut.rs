//! Debevec's median cut (SIGGRAPH 2005 poster): regions of equal energy.
//!
//! 1. A summed-area table of luminance x solid angle gives any region's
//!    energy in O(1).
//! 2. A region is split across its longest dimension, where its width is
//!    measured in angle at the latitude of its middle row (the paper's
//!    cos-latitude correction): width `(x1 - x0) (2pi / W) sin(theta_mid)`,
//!    height `(y1 - y0) (pi / H)`. A region one pixel wide (or tall) is split
//!    along the other axis.
//! 3. The cut is the pixel boundary that divides the region's energy most
//!    nearly in half (a binary search on the table; ties go to the lower
//!    boundary). A region with no energy is cut at its middle. Both halves
//!    always keep at least one pixel.
//!
//! When the light count is not a power of two, the most energetic region
//! is split next.

use std::f64::consts::PI;

use super::{Region, Splitter};
use crate::color::luminance;
use crate::envmap::EnvMap;
use crate::sat::SummedAreaTable;

/// The summed-area table median cut works on: luminance x solid angle per pixel.
pub struct EnergyTable(SummedAreaTable);

impl EnergyTable {
    pub fn new(map: &EnvMap) -> Self {
        let (w, h) = (map.width() as usize, map.height() as usize);
        let texels = map.texels();
        let mut luminance_row = vec![0.0f32; w];
        EnergyTable(SummedAreaTable::from_rows(w, h, |y, row| {
            let omega = map.row_solid_angle(y as u32);
            for (l, t) in luminance_row.iter_mut().zip(&texels[y * w..(y + 1) * w]) {
                *l = luminance(*t);
            }
            for (e, l) in row.iter_mut().zip(&luminance_row) {
                *e = *l as f64 * omega;
            }
        }))
    }

    /// The region's energy: the sum of luminance x solid angle.
    pub fn energy(&self, r: &Region) -> f64 {
        self.0.integral(r.x0, r.y0, r.x1, r.y1)
    }
}

impl Splitter for EnergyTable {
    fn size(&self) -> (u32, u32) {
        (self.0.width() as u32, self.0.height() as u32)
    }

    /// Split across the longest angular dimension, at the energy median.
    fn split(&self, r: &Region) -> Option<(Region, Region)> {
        let table = &self.0;
        let (w, h) = (table.width() as f64, table.height() as f64);
        let (pw, ph) = (r.width(), r.height());
        if pw <= 1 && ph <= 1 {
            return None;
        }
        let theta_mid = PI * 0.5 * (r.y0 + r.y1) as f64 / h;
        let angular_width = pw as f64 * (2.0 * PI / w) * theta_mid.sin();
        let angular_height = ph as f64 * (PI / h);
        let across_x = if pw == 1 {
            false
        } else if ph == 1 {
            true
        } else {
            angular_width >= angular_height
        };
        if across_x {
            let cut = median(r.x0, r.x1, |c| table.integral(r.x0, r.y0, c, r.y1));
            Some((Region { x1: cut, ..*r }, Region { x0: cut, ..*r }))
        } else {
            let cut = median(r.y0, r.y1, |c| table.integral(r.x0, r.y0, r.x1, c));
            Some((Region { y1: cut, ..*r }, Region { y0: cut, ..*r }))
        }
    }

    fn priority(&self, r: &Region) -> f64 {
        self.energy(r)
    }
}

/// The boundary `c` in `lo+1 ..= hi-1` where the monotone prefix energy
/// `below(c)` is nearest half of `below(hi)`.
fn median(lo: u32, hi: u32, below: impl Fn(u32) -> f64) -> u32 {
    debug_assert!(hi - lo >= 2);
    let total = below(hi);
    if total <= 0.0 {
        return lo + (hi - lo) / 2;
    }
    let half = 0.5 * total;
    // First boundary whose prefix reaches half the energy.
    let (mut a, mut b) = (lo + 1, hi - 1);
    while a < b {
        let mid = a + (b - a) / 2;
        if below(mid) >= half {
            b = mid;
        } else {
            a = mid + 1;
        }
    }
    let c = a;
    if c > lo + 1 && (half - below(c - 1)) <= (below(c) - half) {
        c - 1
    } else {
        c
    }
}

#[cfg(test)]
mod tests {
    use super::super::partition;
    use super::*;

    fn gradient_map(w: u32, h: u32) -> EnvMap {
        let texels = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let v = 0.1 + (x as f32 / w as f32) * 3.0 + (y as f32 / h as f32);
                [v, 0.5 * v, 0.25]
            })
            .collect();
        EnvMap::from_texels("gradient", w, h, texels)
    }

    #[test]
    fn counts_are_exact_for_any_n() {
        let map = gradient_map(64, 32);
        let table = EnergyTable::new(&map);
        for n in [1, 2, 3, 5, 7, 16, 17, 100, 2048] {
            let regions = partition(&table, n).unwrap();
            assert_eq!(regions.len(), n);
            let pixels: u64 = regions.iter().map(Region::pixels).sum();
            assert_eq!(pixels, 64 * 32);
        }
        assert_eq!(
            partition(&table, 0),
            Err(super::super::PartitionError::NoLights)
        );
        assert!(partition(&table, 64 * 32 + 1).is_err());
    }

    #[test]
    fn power_of_two_is_the_level_by_level_partition() {
        let map = gradient_map(64, 32);
        let table = EnergyTable::new(&map);
        let mut level = vec![Region {
            x0: 0,
            y0: 0,
            x1: 64,
            y1: 32,
        }];
        for k in 1..=6 {
            level = level
                .iter()
                .flat_map(|r| {
                    let (a, b) = table.split(r).unwrap();
                    [a, b]
                })
                .collect();
            assert_eq!(partition(&table, 1 << k).unwrap(), level);
        }
    }

    #[test]
    fn one_pixel_regions_are_carried_and_made_up() {
        // A 2x1 map cut into 2 lights, then a 4x2 map into all its 8 pixels.
        let map = gradient_map(4, 2);
        let table = EnergyTable::new(&map);
        let regions = partition(&table, 8).unwrap();
        assert!(regions.iter().all(|r| r.pixels() == 1));
        let map = EnvMap::from_texels("bright corner", 4, 2, {
            let mut t = vec![[0.0; 3]; 8];
            t[0] = [100.0; 3];
            t
        });
        let table = EnergyTable::new(&map);
        for n in 1..=8 {
            let regions = partition(&table, n).unwrap();
            assert_eq!(regions.len(), n);
            assert!(regions.iter().all(|r| r.pixels() >= 1));
        }
    }
}
