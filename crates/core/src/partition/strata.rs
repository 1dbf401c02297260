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
//! **Visibility's edges** ([`Integrand::Edges`], `Method::Visibility`).
//! With the control variate (stratified.wgsl) a region's smooth part
//! costs little, and what is left is where a shadow's edge crosses a
//! region: its term then varies by O(1) (`V` is 0 on one side, 1 on the
//! other) whatever the region's size, and the chance that an edge crosses
//! it grows as its angular spread `sigma_j` (the energy-weighted standard
//! deviation of direction). So the term's variance is
//! about `E_j^2 sigma_j`, and the regions are split by that bound
//! instead: between median cut (which ignores size) and the smooth
//! bound's `E_j^2 sigma_j^2` (which leaves a small bright region whole,
//! though an edge crosses it as often as any). Measured in
//! docs/performance.md.
//!
//! The bound is for one draw a region. The renderer draws a region
//! brighter than its share several times (`mediancut_gpu`'s
//! `PackedStrata`: `round(sqrt(n x share))` copies), which these unequal
//! regions call for often: more shadow rays, and a lower variance than
//! the bound's (docs/performance.md measures both).

use super::{MomentTables, Region, Splitter};
use crate::envmap::EnvMap;

/// What the error bound takes the rest of the integrand (BRDF, cosine,
/// visibility) to be across a region.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrand {
    /// Smooth: a term's variance `E^2 sigma^2` (`Method::Strata`).
    Smooth,
    /// Cut by visibility's edges: `E^2 sigma` (`Method::Visibility`).
    Edges,
}

/// The splitter of the stratified estimator's regions.
pub struct StrataTables {
    moments: MomentTables,
    integrand: Integrand,
}

impl StrataTables {
    pub fn new(map: &EnvMap, integrand: Integrand) -> Self {
        StrataTables {
            moments: MomentTables::new(map),
            integrand,
        }
    }

    /// The region's term in the error bound: energy times its
    /// unnormalised variance of direction `E sigma^2` (smooth), or
    /// energy squared times its angular size `sigma` (edges).
    pub fn bound(&self, r: &Region) -> f64 {
        let energy = self.moments.energy(r);
        let variance = self.moments.variance(r);
        match self.integrand {
            Integrand::Smooth => energy * variance,
            Integrand::Edges if energy > 0.0 => energy * (energy * variance.max(0.0)).sqrt(),
            Integrand::Edges => 0.0,
        }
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
