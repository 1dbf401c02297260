//! Variance minimization light probe sampling (Viriyothai & Debevec,
//! SIGGRAPH 2009 poster): like median cut, the map is split recursively
//! into rectangles, but each split chooses the axis and the cut that
//! minimise the larger of the two halves' energy-weighted variance of
//! direction, so that each light sits close to all of its region's energy.
//!
//! **Variance of a region.** With `e` = luminance x solid angle per pixel,
//! `theta` the colatitude and `phi` the longitude of the pixel centre,
//!
//! `V = sum e (theta - theta_bar)^2 + sin^2(theta_mid) sum e (phi - phi_bar)^2`
//!
//! the energy-weighted sum of squared angular distances to the region's
//! centroid, with longitude distances scaled by the sine of colatitude at
//! the region's middle row (the same latitude correction median cut uses).
//! Each sum comes from summed-area tables of `e`, `e theta`, `e theta^2`,
//! `e phi` and `e phi^2`, so a candidate cut costs O(1) and a split
//! O(width + height).
//!
//! **Light counts** follow median cut's rule: whole levels for the largest
//! power of two below `n`, then the region of greatest variance is split,
//! one at a time, until there are `n`. A one-pixel region is never split.
//! Placement and energy are exactly median cut's (see [`crate::lights`]).

use std::f64::consts::PI;

use super::{Region, Splitter};
use crate::color::luminance;
use crate::envmap::EnvMap;
use crate::sat::SummedAreaTable;

/// The moment tables variance minimization needs.
pub struct MomentTables {
    energy: SummedAreaTable,
    theta: SummedAreaTable,
    theta2: SummedAreaTable,
    phi: SummedAreaTable,
    phi2: SummedAreaTable,
}

impl MomentTables {
    pub fn new(map: &EnvMap) -> Self {
        let (w, h) = (map.width() as usize, map.height() as usize);
        let texels = map.texels();
        let energy_rows: Vec<Vec<f64>> = (0..h)
            .map(|y| {
                let omega = map.row_solid_angle(y as u32);
                texels[y * w..(y + 1) * w]
                    .iter()
                    .map(|t| luminance(*t) as f64 * omega)
                    .collect()
            })
            .collect();
        let theta_of = |y: usize| PI * (y as f64 + 0.5) / h as f64;
        let phi_of = |x: usize| 2.0 * PI * (x as f64 + 0.5) / w as f64;
        let table = |f: &dyn Fn(usize, usize, f64) -> f64| {
            SummedAreaTable::from_rows(w, h, |y, row| {
                for (x, v) in row.iter_mut().enumerate() {
                    *v = f(x, y, energy_rows[y][x]);
                }
            })
        };
        MomentTables {
            energy: table(&|_, _, e| e),
            theta: table(&|_, y, e| e * theta_of(y)),
            theta2: table(&|_, y, e| e * theta_of(y).powi(2)),
            phi: table(&|x, _, e| e * phi_of(x)),
            phi2: table(&|x, _, e| e * phi_of(x).powi(2)),
        }
    }

    /// The region's energy.
    pub fn energy(&self, r: &Region) -> f64 {
        self.energy.integral(r.x0, r.y0, r.x1, r.y1)
    }

    /// The region's energy-weighted variance of direction (see the module docs).
    pub fn variance(&self, r: &Region) -> f64 {
        let q = |t: &SummedAreaTable| t.integral(r.x0, r.y0, r.x1, r.y1);
        let e = q(&self.energy);
        if e <= 0.0 {
            return 0.0;
        }
        let (t, t2, p, p2) = (q(&self.theta), q(&self.theta2), q(&self.phi), q(&self.phi2));
        let var_theta = (t2 - t * t / e).max(0.0);
        let var_phi = (p2 - p * p / e).max(0.0);
        let theta_mid = PI * 0.5 * (r.y0 + r.y1) as f64 / self.energy.height() as f64;
        var_theta + theta_mid.sin().powi(2) * var_phi
    }

    /// The cut of `r` across x or y whose halves `a`, `b` have the least
    /// `cost(a, b)`; `None` for a single pixel. Ties go to the cut nearest
    /// the middle of its axis.
    pub fn best_cut(
        &self,
        r: &Region,
        cost: impl Fn(&Region, &Region) -> f64,
    ) -> Option<(Region, Region)> {
        if r.pixels() <= 1 {
            return None;
        }
        let mut best: Option<(f64, f64, Region, Region)> = None;
        let mut consider = |a: Region, b: Region, off_centre: f64| {
            let c = cost(&a, &b);
            let better = match &best {
                None => true,
                Some((bc, o, _, _)) => c < *bc || (c == *bc && off_centre < *o),
            };
            if better {
                best = Some((c, off_centre, a, b));
            }
        };
        // Every cut across x, then across y: the halves either side of `c`.
        type Halves<'a> = &'a dyn Fn(u32) -> (Region, Region);
        let axes: [(u32, u32, Halves); 2] = [
            (r.x0, r.x1, &|c| {
                (Region { x1: c, ..*r }, Region { x0: c, ..*r })
            }),
            (r.y0, r.y1, &|c| {
                (Region { y1: c, ..*r }, Region { y0: c, ..*r })
            }),
        ];
        for (lo, hi, halves) in axes {
            let mid = 0.5 * (lo + hi) as f64;
            for c in lo + 1..hi {
                let (a, b) = halves(c);
                consider(a, b, (c as f64 - mid).abs() / (hi - lo) as f64);
            }
        }
        best.map(|(_, _, a, b)| (a, b))
    }
}

impl Splitter for MomentTables {
    fn size(&self) -> (u32, u32) {
        (self.energy.width() as u32, self.energy.height() as u32)
    }

    /// The split of `r` that minimises the larger half's variance; `None`
    /// for a single pixel. Ties go to the cut nearest the middle.
    fn split(&self, r: &Region) -> Option<(Region, Region)> {
        self.best_cut(r, |a, b| self.variance(a).max(self.variance(b)))
    }

    fn priority(&self, r: &Region) -> f64 {
        self.variance(r)
    }
}
