//! The environment map's sampling tables as the kernels read them
//! (envmap.wgsl), built here and nowhere else: alias tables over the rows
//! and within each row of the luminance x sin(theta) distribution of
//! `mediancut_core::envmap::EnvSampler`, and the cells' weights
//! ([`PackedEnvironment`]); the same distribution restricted to each
//! median cut region, for stratified mode ([`PackedStrata`]). The texels
//! go to a texture of their own.

use mediancut_core::distribution::{AliasTable, PiecewiseConstant2D};
use mediancut_core::envmap::{
    EnvMap, EnvSampler, TexelMoments, direction_to_uv_f64, uv_to_direction_f64,
};
use mediancut_core::lights::{DirectionalLight, LightSet};
use mediancut_core::partition::Region;

use super::lights::{carries_energy, pack_lights};
use crate::abi::{GpuEnvLayout, GpuLight};

/// The map's sampling tables as one f32 array (`env` in envmap.wgsl),
/// each where `layout` says, then those of the MIS-compensated
/// distribution where `mis_layout` says; the texels go to a texture of
/// their own.
pub struct PackedEnvironment {
    /// The sampling tables (the texels go to a texture: [`env_texels_rgba`]).
    pub data: Vec<f32>,
    pub layout: GpuEnvLayout,
    /// The tables environment mode draws from under MIS: the compensated
    /// distribution's (`EnvSampler::compensated`), or `layout` where there
    /// is none or it was not asked for.
    pub mis_layout: GpuEnvLayout,
    pub width: u32,
    pub height: u32,
    /// The side of the sampling cells, in texels.
    pub cell: u32,
    /// Integral of the sampling weights (luminance x sin theta) over [0,1]^2.
    pub integral: f32,
    /// The same for the tables at `mis_layout`.
    pub mis_integral: f32,
}

impl PackedEnvironment {
    /// The tables of `sampler`'s distribution, and of its compensated one
    /// when `compensated` asks for them and the map has one.
    pub fn new(map: &EnvMap, sampler: &EnvSampler, compensated: bool) -> Self {
        let k = sampler.cell() as usize;
        let (w, h) = (map.width() as usize / k, map.height() as usize / k);
        let mut data = Vec::with_capacity(2 * h + 3 * h * w);
        let dist = sampler.distribution();
        let layout = push_distribution(&mut data, dist);
        let (mis_layout, mis_integral) = match sampler.compensated().filter(|_| compensated) {
            Some(c) => (push_distribution(&mut data, c), c.integral()),
            None => (layout, dist.integral()),
        };
        PackedEnvironment {
            data,
            layout,
            mis_layout,
            width: map.width(),
            height: map.height(),
            cell: sampler.cell(),
            integral: dist.integral(),
            mis_integral,
        }
    }
}

/// Append the alias tables over the rows and within each row of `dist`,
/// and its cells' weights, to `data`; returns where they start.
fn push_distribution(data: &mut Vec<f32>, dist: &PiecewiseConstant2D) -> GpuEnvLayout {
    let offset = |data: &Vec<f32>| data.len() as u32;
    let marginal_alias = offset(data);
    push_alias(data, dist.marginal().func());
    let conditional_alias = offset(data);
    for c in dist.conditionals() {
        push_alias(data, c.func());
    }
    let conditional_func = offset(data);
    for c in dist.conditionals() {
        data.extend_from_slice(c.func());
    }
    GpuEnvLayout {
        marginal_alias,
        conditional_alias,
        conditional_func,
        _pad0: 0,
    }
}

/// Rows `rows` of the map's texels as RGBA f32, the texture's format.
pub fn env_texels_rgba(map: &EnvMap, rows: std::ops::Range<u32>) -> Vec<[f32; 4]> {
    let w = map.width() as usize;
    map.texels()[rows.start as usize * w..rows.end as usize * w]
        .iter()
        .map(|t| [t[0], t[1], t[2], 0.0])
        .collect()
}

/// The alias table of `weights` (uniform when they are all zero), two f32
/// an entry: the threshold, then the alias as a value (exact: a row or
/// column index, at most 16384), not as bits, which would be a subnormal
/// float that some drivers flush to zero.
fn push_alias(data: &mut Vec<f32>, weights: &[f32]) {
    let table = AliasTable::new(weights);
    for (&t, &a) in table.thresholds().iter().zip(table.aliases()) {
        data.extend_from_slice(&[t, a as f32]);
    }
}

/// The lights with their regions as strata of the map's sampling
/// distribution (stratified mode), and each region's alias tables.
pub struct PackedStrata {
    pub lights: Vec<GpuLight>,
    /// First, one f32 a sampling cell (row-major): the density of the
    /// strata's draws at the cell relative to the map's own, `1 / mass` of
    /// the light of the region that holds the cell (a copy's mass, so `m /
    /// share` for a region listed m times), 0 where no region with mass
    /// does. Stratified mode's MIS weighs a BRDF sample with it
    /// (stratified.wgsl). Then, per region, from its light's `tables`: the alias table over its rows
    /// (`rows` entries of two f32), then for each row the alias table over
    /// the region's columns (`columns` entries each). Alias tables keep each
    /// piece's own odds, where a CDF's running sums in f32 would lose a dim
    /// row beside a sun.
    pub tables: Vec<f32>,
}

impl PackedStrata {
    /// The regions of `set` over the distribution `sampler` draws from:
    /// a region's row is drawn in proportion to the sampling weight of its
    /// own columns in that row (not the whole row's), then the column from
    /// the row's global conditional restricted to the region's columns.
    ///
    /// A region brighter than its share (median cut's single texels of a
    /// small sun; the strata's regions, which carry unequal energy) is
    /// listed `m = round(sqrt(n x its share of the weight))` times, each
    /// copy drawn apart with a 1/m part of its irradiance and mass. Sums
    /// over the list (median cut's irradiance, stratified mode's estimate)
    /// are unchanged. The square root sits between one draw a region and
    /// draws in proportion to energy: what is left of a draw's noise is
    /// visibility's, which a bright compact region (a sun) holds no more
    /// of than any other, and the rays a copy costs go further elsewhere
    /// (docs/performance.md measures the three).
    ///
    /// With sampling cells of more than one texel, each region's bounds are
    /// rounded to the nearest cell boundary, the same rounding for the
    /// neighbours that share an edge, so the rounded regions still tile the
    /// map and the estimate stays unbiased; a region that rounds to nothing
    /// keeps its light (median cut still sums it) with zero mass, and
    /// stratified mode skips it.
    ///
    /// Each light's `moment` is its region's `integral of L(w) w dOmega`
    /// over the cells a draw can land in (those of positive weight), exact
    /// for the piecewise-constant map: the mean of a draw's `L w / pdf`.
    pub fn new(set: &LightSet, map: &EnvMap, sampler: &EnvSampler) -> Self {
        let dist = sampler.distribution();
        let k = sampler.cell();
        let to_cell = |texel: u32| (texel + k / 2) / k;
        let total: f64 = dist
            .conditionals()
            .iter()
            .flat_map(|c| c.func())
            .map(|&f| f as f64)
            .sum();
        let mut lights = Vec::new();
        let columns_all = dist.conditionals().first().map_or(0, |c| c.func().len());
        let mut tables = vec![0.0f32; dist.conditionals().len() * columns_all];
        let regions: Vec<&DirectionalLight> =
            set.lights.iter().filter(|l| carries_energy(l)).collect();
        let texel_moments = TexelMoments::new(map.width(), map.height());
        let n = regions.len() as f64;
        for (mut light, l) in pack_lights(set).into_iter().zip(regions) {
            let t = l.region;
            debug_assert!(t.x1 <= map.width() && t.y1 <= map.height());
            let r = Region {
                x0: to_cell(t.x0),
                y0: to_cell(t.y0),
                x1: to_cell(t.x1),
                y1: to_cell(t.y1),
            };
            light.region = [r.x0, r.y0, r.x1, r.y1];
            if r.x1 <= r.x0 || r.y1 <= r.y0 {
                light.mass = 0.0;
                lights.push(light);
                continue;
            }
            // The region's sampling weights, row by row.
            let rows: Vec<&[f32]> = (r.y0..r.y1)
                .map(|y| &dist.conditionals()[y as usize].func()[r.x0 as usize..r.x1 as usize])
                .collect();
            let row_weights: Vec<f64> = rows
                .iter()
                .map(|row| row.iter().map(|&f| f as f64).sum())
                .collect();
            let mass: f64 = row_weights.iter().sum();
            light.tables = tables.len() as u32;
            light.mass = if total > 0.0 {
                (mass / total) as f32
            } else {
                0.0
            };
            // The rows' weights as shares of the region's (summed in f64,
            // which f32 sums of a huge map could overflow); the columns'
            // are the distribution's own f32 values.
            let row_shares: Vec<f32> = row_weights
                .iter()
                .map(|&w| if mass > 0.0 { (w / mass) as f32 } else { 0.0 })
                .collect();
            push_alias(&mut tables, &row_shares);
            let moment = region_moment(map, &texel_moments, &r, k, &rows);
            for columns in rows {
                push_alias(&mut tables, columns);
            }
            light.cone = region_cone(
                l.uv,
                [
                    r.x0 * k,
                    r.y0 * k,
                    (r.x1 * k).min(map.width()),
                    (r.y1 * k).min(map.height()),
                ],
                map.width(),
                map.height(),
            );
            let copies = (n * light.mass as f64).sqrt().round().max(1.0) as u32;
            let part = 1.0 / copies as f32;
            light.mass *= part;
            light.irradiance = light.irradiance.map(|c| c * part);
            light.moment = moment.map(|m| {
                [
                    m[0] as f32 * part,
                    m[1] as f32 * part,
                    m[2] as f32 * part,
                    0.0,
                ]
            });
            if light.mass > 0.0 {
                for y in r.y0..r.y1 {
                    let row = y as usize * columns_all;
                    tables[row + r.x0 as usize..row + r.x1 as usize].fill(1.0 / light.mass);
                }
            }
            lights.extend(std::iter::repeat_n(light, copies as usize));
        }
        PackedStrata { lights, tables }
    }
}

/// A cone about the direction of `uv` (map space) that holds the texels
/// `[x0, y0, x1, y1)` of a `width` x `height` map: its axis and the sine
/// of its half-angle, 2 where it would be wider than a hemisphere (then no
/// normal has the region wholly below its horizon).
///
/// The angle from the axis has no maximum on the sphere but at the axis's
/// antipode, so over a region that does not hold the antipode it is
/// greatest on the region's border: the largest angle to points spaced
/// along the four edges, plus half the arc between neighbouring points
/// (the angle changes no faster than the arc), bounds it from above.
fn region_cone(uv: [f64; 2], texels: [u32; 4], width: u32, height: u32) -> [f32; 4] {
    use std::f64::consts::PI;
    const STEPS: u32 = 32;
    let axis = uv_to_direction_f64(uv[0], uv[1]);
    let [x0, y0, x1, y1] = texels.map(f64::from);
    let (w, h) = (width as f64, height as f64);
    let (u0, u1, v0, v1) = (x0 / w, x1 / w, y0 / h, y1 / h);
    let wider = [axis[0], axis[1], axis[2], 2.0f32 as f64].map(|c| c as f32);
    let anti = direction_to_uv_f64(axis.map(|c| -c));
    let slack = 1e-6;
    if (u0 - slack..=u1 + slack).contains(&anti[0]) && (v0 - slack..=v1 + slack).contains(&anti[1])
    {
        return wider;
    }
    let angle = |u: f64, v: f64| {
        let d = uv_to_direction_f64(u, v);
        let c = axis[0] * d[0] + axis[1] * d[1] + axis[2] * d[2];
        c.clamp(-1.0, 1.0).acos()
    };
    let mut widest = 0.0f64;
    for i in 0..=STEPS {
        let t = i as f64 / STEPS as f64;
        let (u, v) = (u0 + t * (u1 - u0), v0 + t * (v1 - v0));
        for a in [angle(u, v0), angle(u, v1), angle(u0, v), angle(u1, v)] {
            widest = widest.max(a);
        }
    }
    // Arcs between neighbouring points: along a parallel 2 pi du sin(theta)
    // at most, along a meridian pi dv.
    let arc = (2.0 * PI * (u1 - u0)).max(PI * (v1 - v0)) / STEPS as f64;
    let half_angle = widest + 0.5 * arc + 1e-4;
    // Near a hemisphere the margin, in angle, would shrink below f32's
    // rounding of the sine and of the shader's dot product: no skip there.
    if half_angle >= 0.5 * PI - 1e-2 {
        return wider;
    }
    [axis[0], axis[1], axis[2], half_angle.sin()].map(|c| c as f32)
}

/// `integral of L(w) w dOmega` (a row a channel) over region `r`'s cells
/// (of `k` texels a side) whose sampling weight in `rows` (the region's
/// rows of weights) is positive: what the region's draws can reach.
fn region_moment(
    map: &EnvMap,
    moments: &TexelMoments,
    r: &Region,
    k: u32,
    rows: &[&[f32]],
) -> [[f64; 3]; 3] {
    let mut sum = [[0.0f64; 3]; 3];
    for (cy, row) in (r.y0..r.y1).zip(rows) {
        for (cx, &weight) in (r.x0..r.x1).zip(row.iter()) {
            if weight <= 0.0 {
                continue;
            }
            for y in cy * k..((cy + 1) * k).min(map.height()) {
                for x in cx * k..((cx + 1) * k).min(map.width()) {
                    let l = map.texel(x, y);
                    let m = moments.moment(x, y);
                    for c in 0..3 {
                        for i in 0..3 {
                            sum[c][i] += l[c] as f64 * m[i];
                        }
                    }
                }
            }
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use mediancut_core::lights::{CutOptions, cut_lights};
    use mediancut_core::partition::Method;

    /// `map` cut by median cut into `lights` regions.
    fn cut(map: &EnvMap, lights: usize) -> LightSet {
        cut_lights(
            map,
            &Default::default(),
            &CutOptions {
                lights,
                ..Default::default()
            },
        )
        .unwrap()
    }

    #[test]
    fn environment_tables_sit_where_the_layout_says() {
        let texels = (0..6 * 3).map(|i| [i as f32, 0.5, 2.0]).collect();
        let map = EnvMap::from_texels("ramp", 6, 3, texels);
        let sampler = EnvSampler::new(&map);
        let packed = PackedEnvironment::new(&map, &sampler, true);
        let dist = sampler.distribution();
        let l = packed.layout;
        let at = |start: u32, len: usize| &packed.data[start as usize..start as usize + len];
        let alias = |start: u32, len: usize| {
            let words = at(start, 2 * len);
            let thresholds: Vec<f32> = words.iter().step_by(2).copied().collect();
            let aliases: Vec<u32> = words.iter().skip(1).step_by(2).map(|&a| a as u32).collect();
            (thresholds, aliases)
        };
        let expect = |weights: &[f32]| {
            let t = AliasTable::new(weights);
            (t.thresholds().to_vec(), t.aliases().to_vec())
        };
        assert_eq!(l.marginal_alias, 0);
        assert_eq!(alias(l.marginal_alias, 3), expect(dist.marginal().func()));
        for (row, c) in dist.conditionals().iter().enumerate() {
            assert_eq!(
                alias(l.conditional_alias + row as u32 * 12, 6),
                expect(c.func())
            );
            assert_eq!(at(l.conditional_func + row as u32 * 6, 6), c.func());
        }
        // The compensated tables follow, laid out alike.
        let compensated = sampler.compensated().unwrap();
        let m = packed.mis_layout;
        assert_eq!(m.marginal_alias, l.conditional_func + 6 * 3);
        assert_eq!(
            alias(m.marginal_alias, 3),
            expect(compensated.marginal().func())
        );
        for (row, c) in compensated.conditionals().iter().enumerate() {
            assert_eq!(
                alias(m.conditional_alias + row as u32 * 12, 6),
                expect(c.func())
            );
            assert_eq!(at(m.conditional_func + row as u32 * 6, 6), c.func());
        }
        assert_eq!(packed.mis_integral, compensated.integral());
        assert_eq!(packed.data.len(), m.conditional_func as usize + 6 * 3);
        // Not asked for, the MIS tables are the plain ones.
        let plain = PackedEnvironment::new(&map, &sampler, false);
        assert_eq!(plain.mis_layout, plain.layout);
        assert_eq!(plain.data.len(), l.conditional_func as usize + 6 * 3);
        assert_eq!(packed.cell, 1);
        assert_eq!(env_texels_rgba(&map, 1..2)[1], [7.0, 0.5, 2.0, 0.0]);
    }

    #[test]
    fn strata_keep_the_sums_and_share_samples_by_weight() {
        // A map whose one bright texel carries most of the weight, on a
        // ramp across the columns (so that each row's column table has
        // odds of its own to get right).
        let mut map = EnvMap::uniform(32, 16, [0.1; 3]);
        for y in 0..16 {
            for x in 0..32 {
                *map.texel_mut(x, y) = [0.1 + 0.02 * x as f32; 3];
            }
        }
        *map.texel_mut(20, 8) = [500.0; 3];
        let sampler = EnvSampler::new(&map);
        let set = cut(&map, 16);
        let strata = PackedStrata::new(&set, &map, &sampler);
        let mass: f32 = strata.lights.iter().map(|l| l.mass).sum();
        assert!((mass - 1.0).abs() < 1e-5, "masses sum to {mass}");
        let irradiance: f64 = strata.lights.iter().map(|l| l.irradiance[0] as f64).sum();
        let expected = set.total_irradiance()[0];
        assert!((irradiance / expected - 1.0).abs() < 1e-5);
        // The regions' first moments (copies' parts included) add up to
        // the map's, texel by texel.
        let moments = TexelMoments::new(32, 16);
        let mut whole = [0.0f64; 3];
        for y in 0..16 {
            for x in 0..32 {
                let m = moments.moment(x, y);
                for i in 0..3 {
                    whole[i] += map.texel(x, y)[0] as f64 * m[i];
                }
            }
        }
        for i in 0..3 {
            let sum: f64 = strata.lights.iter().map(|l| l.moment[0][i] as f64).sum();
            assert!(
                (sum - whole[i]).abs() < 1e-4 * (1.0 + whole[i].abs()),
                "axis {i}: {sum} vs {whole:?}"
            );
        }
        // The bright texel's region is listed about sqrt(16 x its share) times.
        let bright = |l: &&GpuLight| l.region == [20, 8, 21, 9];
        let copies = strata.lights.iter().filter(bright).count();
        let share = strata
            .lights
            .iter()
            .filter(bright)
            .map(|l| l.mass)
            .sum::<f32>();
        assert!(
            copies > 1 && (copies as f32 - (16.0 * share).sqrt()).abs() <= 0.5,
            "{copies} copies, share {share}"
        );
        // Each region's alias tables draw its texels with the odds of
        // their weights: the row from the row table, the column from that
        // row's table (the probabilities an alias table gives each piece).
        let dist = sampler.distribution();
        for l in strata.lights.iter().filter(|l| l.mass > 0.0) {
            let [x0, y0, x1, y1] = l.region.map(|c| c as usize);
            let (rows, columns) = (y1 - y0, x1 - x0);
            let odds = |at: usize, n: usize| {
                let mut p = vec![0.0f64; n];
                for i in 0..n {
                    let (t, a) = (strata.tables[at + 2 * i], strata.tables[at + 2 * i + 1]);
                    p[i] += t as f64 / n as f64;
                    p[a as usize] += (1.0 - t as f64) / n as f64;
                }
                p
            };
            let weight = |y: usize, x: usize| dist.conditionals()[y].func()[x] as f64;
            let region: f64 = (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (y, x)))
                .map(|(y, x)| weight(y, x))
                .sum();
            let row_odds = odds(l.tables as usize, rows);
            for (i, y) in (y0..y1).enumerate() {
                let column_odds = odds(l.tables as usize + 2 * (rows + i * columns), columns);
                for (j, x) in (x0..x1).enumerate() {
                    let drawn = row_odds[i] * column_odds[j];
                    let expected = weight(y, x) / region;
                    assert!(
                        (drawn - expected).abs() <= 1e-6 + 1e-5 * expected,
                        "texel ({x}, {y}) of {:?}: drawn with {drawn}, weight share {expected}",
                        l.region
                    );
                }
            }
        }
    }

    #[test]
    fn each_regions_moment_is_its_own_cells_first_moment() {
        // Channels apart and a bright texel, on 2x2-texel cells: each
        // region's moment (its copies' parts together) is the sum of
        // L x TexelMoments over the texels of its rounded cells.
        let mut map = EnvMap::uniform(64, 32, [0.0; 3]);
        for y in 0..32 {
            for x in 0..64 {
                *map.texel_mut(x, y) = [0.1 + 0.01 * x as f32, 0.2 + 0.02 * y as f32, 0.05];
            }
        }
        *map.texel_mut(41, 13) = [300.0, 200.0, 100.0];
        let sampler = EnvSampler::with_cell(&map, 2);
        let set = cut(&map, 32);
        let strata = PackedStrata::new(&set, &map, &sampler);
        let moments = TexelMoments::new(64, 32);
        let mut seen = std::collections::HashSet::new();
        for l in strata.lights.iter().filter(|l| l.mass > 0.0) {
            if !seen.insert(l.region) {
                continue;
            }
            let copies = strata
                .lights
                .iter()
                .filter(|c| c.region == l.region)
                .count() as f64;
            let [x0, y0, x1, y1] = l.region;
            let mut direct = [[0.0f64; 3]; 3];
            for y in 2 * y0..2 * y1 {
                for x in 2 * x0..2 * x1 {
                    let (t, m) = (map.texel(x, y), moments.moment(x, y));
                    for c in 0..3 {
                        for i in 0..3 {
                            direct[c][i] += t[c] as f64 * m[i];
                        }
                    }
                }
            }
            for c in 0..3 {
                for i in 0..3 {
                    let stored = l.moment[c][i] as f64 * copies;
                    let scale = direct[c].iter().map(|v| v.abs()).sum::<f64>();
                    assert!(
                        (stored - direct[c][i]).abs() <= 1e-5 * scale + 1e-9,
                        "region {:?} channel {c} axis {i}: {stored} vs {}",
                        l.region,
                        direct[c][i]
                    );
                }
            }
        }
        assert!(seen.len() > 16);
    }

    #[test]
    fn strata_on_coarse_cells_still_tile_the_map() {
        // A map sampled on 4x4-texel cells: regions rounded to cells.
        let mut map = EnvMap::uniform(64, 32, [0.2; 3]);
        *map.texel_mut(41, 13) = [900.0; 3];
        let sampler = EnvSampler::with_cell(&map, 4);
        let set = cut(&map, 64);
        let strata = PackedStrata::new(&set, &map, &sampler);
        // Every light kept (median cut sums them all), irradiance intact.
        let irradiance: f64 = strata.lights.iter().map(|l| l.irradiance[0] as f64).sum();
        assert!((irradiance / set.total_irradiance()[0] - 1.0).abs() < 1e-5);
        let mass: f32 = strata.lights.iter().map(|l| l.mass).sum();
        assert!((mass - 1.0).abs() < 1e-5, "masses sum to {mass}");
        // The regions with mass cover each of the 16x8 cells exactly once
        // (copies of one region count once).
        let mut cover = vec![0u32; 16 * 8];
        let mut seen = std::collections::HashSet::new();
        let mut empty = 0;
        for l in &strata.lights {
            let [x0, y0, x1, y1] = l.region;
            assert!(x1 <= 16 && y1 <= 8, "{:?} outside the cells", l.region);
            if l.mass == 0.0 {
                empty += 1;
                assert!(x1 <= x0 || y1 <= y0, "a region with cells but no mass");
                continue;
            }
            if !seen.insert(l.region) {
                continue;
            }
            for y in y0..y1 {
                for x in x0..x1 {
                    cover[(y * 16 + x) as usize] += 1;
                    // The cell's draw density over the map's: the
                    // region's copies over its share.
                    let copies = strata
                        .lights
                        .iter()
                        .filter(|c| c.region == l.region)
                        .count();
                    let share: f32 = copies as f32 * l.mass;
                    let density = strata.tables[(y * 16 + x) as usize];
                    assert!(
                        (density * share / copies as f32 - 1.0).abs() < 1e-6,
                        "cell ({x}, {y}): density {density}, {copies} copies of share {share}"
                    );
                }
            }
        }
        assert!(cover.iter().all(|&c| c == 1), "{cover:?}");
        // The regions' tables follow the cells' densities.
        assert!(
            strata
                .lights
                .iter()
                .all(|l| l.mass == 0.0 || l.tables >= 16 * 8)
        );
        // 64 regions on 128 cells: some round to nothing.
        assert!(empty > 0);
    }

    /// Every texel corner of every region lies inside its light's cone, so
    /// the horizon test (stratified.wgsl) never skips a region a draw
    /// could reach above the horizon; and the cones are tight: no wider
    /// than the farthest corner by more than region_cone's margin.
    #[test]
    fn each_region_lies_inside_its_cone() {
        let (w, h) = (64u32, 32u32);
        let mut map = EnvMap::from_texels("sky", w, h, vec![[0.0; 3]; (w * h) as usize]);
        for y in 0..h {
            for x in 0..w {
                *map.texel_mut(x, y) = [0.2 + 0.01 * x as f32 + 0.03 * y as f32; 3];
            }
        }
        *map.texel_mut(40, 6) = [900.0; 3];
        let mut narrow = 0;
        let cases = [1u32, 2].into_iter().flat_map(|cell| {
            [Method::MedianCut, Method::Visibility, Method::Strata]
                .into_iter()
                .flat_map(move |method| [1, 2, 7, 64, 200].map(|lights| (cell, method, lights)))
        });
        for (cell, method, lights) in cases {
            let sampler = EnvSampler::with_cell(&map, cell);
            let set = cut_lights(
                &map,
                &Default::default(),
                &CutOptions {
                    lights,
                    method,
                    ..Default::default()
                },
            )
            .unwrap();
            let strata = PackedStrata::new(&set, &map, &sampler);
            for l in strata.lights.iter().filter(|l| l.mass > 0.0) {
                let axis = [l.cone[0] as f64, l.cone[1] as f64, l.cone[2] as f64];
                let sine = l.cone[3] as f64;
                assert!((axis.iter().map(|c| c * c).sum::<f64>() - 1.0).abs() < 1e-5);
                if lights == 1 {
                    // The whole map holds the axis's antipode.
                    assert_eq!(sine, 2.0);
                }
                if sine > 1.0 {
                    continue;
                }
                narrow += 1;
                let half_angle = sine.asin();
                // The region in texels (it is in sampling cells).
                let [x0, y0, x1, y1] = l.region.map(|c| c * cell);
                let mut farthest = 0.0f64;
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let d = uv_to_direction_f64(x as f64 / w as f64, y as f64 / h as f64);
                        let c: f64 = (0..3).map(|i| d[i] * axis[i]).sum();
                        let angle = c.clamp(-1.0, 1.0).acos();
                        assert!(
                            angle <= half_angle + 1e-6,
                            "{method}, {lights} lights, cells of {cell}, region {:?}: corner ({x}, {y}) at {angle} rad, cone {half_angle}",
                            l.region
                        );
                        farthest = farthest.max(angle);
                    }
                }
                let (du, dv) = ((x1 - x0) as f64 / w as f64, (y1 - y0) as f64 / h as f64);
                let margin =
                    0.5 * (2.0 * std::f64::consts::PI * du).max(std::f64::consts::PI * dv) / 32.0;
                assert!(
                    half_angle <= farthest + margin + 2e-4,
                    "{method}, cells of {cell}, region {:?}: cone {half_angle} rad, farthest corner {farthest}",
                    l.region
                );
            }
        }
        assert!(narrow > 1000, "{narrow} cones narrower than a hemisphere");
    }
}
