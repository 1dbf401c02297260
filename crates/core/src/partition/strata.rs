//! Regions for the stratified estimator: strata of the map chosen for the
//! error of a sum of one sample a region, not for where a light stands.
//!
//! **Why.** Stratified mode draws a direction in each region from the
//! map's own density inside it and adds `E_j g(w_j)` over the regions,
//! with `E_j` the region's energy and `g = f cos vis` the rest of the
//! integrand (BRDF, cosine, visibility). With one draw a region, the
//! variance of that term is `E_j^2 Var(g)`, and where `g` changes smoothly
//! with direction (a diffuse surface, a shadow's interior) with Lipschitz
//! constant `K`, `Var(g) <= K^2 sigma_j^2`, `sigma_j^2` the region's
//! energy-weighted variance of direction. So the sum's variance is at
//! most about `K^2 sum E_j^2 sigma_j^2 = K^2 sum E_j V_j`, with `V_j =
//! E_j sigma_j^2` the unnormalised variance of [`MomentTables::variance`]
//! ("about": its longitude distances are scaled at the region's middle
//! row). Median cut gives every region the same energy, so under a sun
//! many regions are slivers of the sun (whose `V` is almost nothing) while
//! the sky, which holds the noise, gets few.
//!
//! **The rule.** Starting from the whole map, the region of greatest
//! `E V` is split next (no whole levels: the count of regions can be any
//! `n`), each time at the cut that minimises the halves' `E_a V_a + E_b
//! V_b`, the bound's own objective. A sun of a few texels is cut out of its
//! surroundings in a few splits and then kept in few regions (a wide one
//! is split further as `n` grows); the rest go to the sky and the ground.
//! Placement and energy are median cut's (see [`crate::lights`]), so the
//! regions also serve as lights, whose energies then differ.
//!
//! The bound is for one draw a region. The renderer draws a region
//! brighter than its share several times (`mediancut_gpu`'s
//! `PackedStrata`: copies in proportion to energy), which these unequal
//! regions call for often: more shadow rays, and a lower variance than
//! the bound's (docs/performance.md measures both).

use super::{MomentTables, Region, Splitter};
use crate::envmap::EnvMap;

/// The splitter of the stratified estimator's regions.
pub struct StrataTables {
    moments: MomentTables,
}

impl StrataTables {
    pub fn new(map: &EnvMap) -> Self {
        StrataTables {
            moments: MomentTables::new(map),
        }
    }

    /// The region's term in the error bound: energy times its
    /// unnormalised variance of direction.
    pub fn bound(&self, r: &Region) -> f64 {
        self.moments.energy(r) * self.moments.variance(r)
    }
}

impl Splitter for StrataTables {
    fn size(&self) -> (u32, u32) {
        self.moments.size()
    }

    /// The split of `r` that minimises the sum of its halves' bounds.
    fn split(&self, r: &Region) -> Option<(Region, Region)> {
        self.moments
            .best_cut(r, |a, b| self.bound(a) + self.bound(b))
    }

    fn priority(&self, r: &Region) -> f64 {
        self.bound(r)
    }

    fn whole_levels(&self) -> bool {
        false
    }
}
