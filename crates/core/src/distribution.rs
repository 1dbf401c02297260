//! Piecewise-constant distributions in one and two dimensions, shaped like
//! pbrt-v4's `PiecewiseConstant1D/2D`. They know nothing about images: a
//! caller supplies the (non-negative) function values and converts the pdf
//! at the place where coordinates change (see
//! [`crate::envmap::sampler::EnvSampler`]).

use glam::Vec2;

/// A piecewise-constant function over [0, 1] with `n` equal pieces, and its CDF.
#[derive(Debug, Clone)]
pub struct PiecewiseConstant1D {
    func: Vec<f32>,
    /// `n + 1` entries, `cdf[0] = 0`, `cdf[n] = 1`.
    cdf: Vec<f32>,
    integral: f32,
}

impl PiecewiseConstant1D {
    /// Build from function values (absolute values are used). A function
    /// that is zero everywhere gives the uniform distribution, so sampling
    /// never divides by zero.
    ///
    /// # Panics
    /// If `func` is empty.
    pub fn new(func: &[f32]) -> Self {
        assert!(!func.is_empty(), "a distribution needs at least one piece");
        let n = func.len();
        let func: Vec<f32> = func.iter().map(|f| f.abs()).collect();
        // Accumulate in f64 so that long rows keep their precision.
        let mut cdf64 = vec![0.0f64; n + 1];
        for i in 0..n {
            cdf64[i + 1] = cdf64[i] + func[i] as f64 / n as f64;
        }
        let integral = cdf64[n];
        let cdf = if integral > 0.0 {
            cdf64.iter().map(|c| (c / integral) as f32).collect()
        } else {
            (0..=n).map(|i| i as f32 / n as f32).collect()
        };
        let mut cdf: Vec<f32> = cdf;
        cdf[n] = 1.0;
        PiecewiseConstant1D {
            func,
            cdf,
            integral: integral as f32,
        }
    }

    pub fn len(&self) -> usize {
        self.func.len()
    }
    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }
    /// The integral of the function over [0, 1].
    pub fn integral(&self) -> f32 {
        self.integral
    }
    pub fn func(&self) -> &[f32] {
        &self.func
    }
    pub fn cdf(&self) -> &[f32] {
        &self.cdf
    }

    /// Sample with `u` in [0, 1): returns `(x, pdf, piece)`.
    pub fn sample(&self, u: f32) -> (f32, f32, usize) {
        let n = self.func.len();
        // The last piece whose CDF start is <= u.
        let piece = self.cdf[..n].partition_point(|&c| c <= u).saturating_sub(1);
        let width = self.cdf[piece + 1] - self.cdf[piece];
        let mut du = u - self.cdf[piece];
        if width > 0.0 {
            du /= width;
        }
        let x = ((piece as f32 + du.clamp(0.0, 1.0)) / n as f32).min(1.0 - f32::EPSILON / 2.0);
        (x, self.pdf_of_piece(piece), piece)
    }

    /// The pdf at `x` in [0, 1].
    pub fn pdf(&self, x: f32) -> f32 {
        let n = self.func.len();
        let piece = ((x * n as f32) as usize).min(n - 1);
        self.pdf_of_piece(piece)
    }

    fn pdf_of_piece(&self, piece: usize) -> f32 {
        if self.integral > 0.0 {
            self.func[piece] / self.integral
        } else {
            1.0
        }
    }

    /// The `u` that [`sample`](Self::sample) maps to `x` (where the pdf is non-zero).
    pub fn invert(&self, x: f32) -> f32 {
        let n = self.func.len();
        let scaled = x.clamp(0.0, 1.0) * n as f32;
        let piece = (scaled as usize).min(n - 1);
        let delta = scaled - piece as f32;
        self.cdf[piece] + delta * (self.cdf[piece + 1] - self.cdf[piece])
    }
}

/// A piecewise-constant function over [0, 1]^2: a marginal over v, and one
/// conditional over u per row.
#[derive(Debug, Clone)]
pub struct PiecewiseConstant2D {
    conditional: Vec<PiecewiseConstant1D>,
    marginal: PiecewiseConstant1D,
}

impl PiecewiseConstant2D {
    /// `func` holds `nv` rows of `nu` values, row-major.
    pub fn new(func: &[f32], nu: usize, nv: usize) -> Self {
        assert_eq!(func.len(), nu * nv);
        let conditional: Vec<PiecewiseConstant1D> = func
            .chunks_exact(nu)
            .map(PiecewiseConstant1D::new)
            .collect();
        let row_integrals: Vec<f32> = conditional.iter().map(|c| c.integral()).collect();
        let marginal = PiecewiseConstant1D::new(&row_integrals);
        PiecewiseConstant2D {
            conditional,
            marginal,
        }
    }

    pub fn integral(&self) -> f32 {
        self.marginal.integral()
    }
    pub fn marginal(&self) -> &PiecewiseConstant1D {
        &self.marginal
    }
    pub fn conditionals(&self) -> &[PiecewiseConstant1D] {
        &self.conditional
    }

    /// Sample with `u` in [0, 1)^2: returns `((u, v), pdf)` with the pdf over [0, 1]^2.
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (v, pdf_v, row) = self.marginal.sample(u.y);
        let (x, pdf_u, _) = self.conditional[row].sample(u.x);
        (Vec2::new(x, v), pdf_u * pdf_v)
    }

    /// The pdf over [0, 1]^2 at `p`.
    pub fn pdf(&self, p: Vec2) -> f32 {
        let nv = self.conditional.len();
        let row = ((p.y * nv as f32) as usize).min(nv - 1);
        let conditional = &self.conditional[row];
        let nu = conditional.len();
        let col = ((p.x * nu as f32) as usize).min(nu - 1);
        if self.marginal.integral() > 0.0 {
            conditional.func()[col] / self.marginal.integral()
        } else {
            1.0
        }
    }

    /// The `u` in [0, 1)^2 that [`sample`](Self::sample) maps to `p`.
    pub fn invert(&self, p: Vec2) -> Vec2 {
        let nv = self.conditional.len();
        let row = ((p.y * nv as f32) as usize).min(nv - 1);
        Vec2::new(self.conditional[row].invert(p.x), self.marginal.invert(p.y))
    }
}

/// Walker's alias method (Vose's construction): draws one of `n` pieces
/// with probability proportional to its weight in O(1), from one uniform
/// number for the piece and one for the test against its threshold, where
/// inverting a CDF takes log n dependent reads. On the GPU that search was
/// a good part of a map sample's cost (envmap.wgsl, sample_environment).
#[derive(Debug, Clone)]
pub struct AliasTable {
    /// For piece i: keep i when the test number is below threshold[i],
    /// else take alias[i].
    threshold: Vec<f32>,
    alias: Vec<u32>,
}

impl AliasTable {
    /// Build from non-negative weights (absolute values are used). Weights
    /// that are all zero give the uniform distribution, as
    /// [`PiecewiseConstant1D`] does.
    ///
    /// # Panics
    /// If `weights` is empty.
    pub fn new(weights: &[f32]) -> Self {
        assert!(
            !weights.is_empty(),
            "a distribution needs at least one piece"
        );
        let n = weights.len();
        let total: f64 = weights.iter().map(|w| w.abs() as f64).sum();
        // Each piece's weight in units of the mean, so that 1 fills a column.
        let mut scaled: Vec<f64> = match total > 0.0 {
            true => weights
                .iter()
                .map(|w| w.abs() as f64 * n as f64 / total)
                .collect(),
            false => vec![1.0; n],
        };
        let mut threshold = vec![1.0f32; n];
        let mut alias: Vec<u32> = (0..n as u32).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            threshold[s] = scaled[s] as f32;
            alias[s] = l as u32;
            // The large piece gives the small one's column what it lacks.
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What is left fills whole columns, up to rounding.
        for i in small.into_iter().chain(large) {
            threshold[i] = 1.0;
            alias[i] = i as u32;
        }
        AliasTable { threshold, alias }
    }

    pub fn len(&self) -> usize {
        self.threshold.len()
    }

    pub fn is_empty(&self) -> bool {
        self.threshold.is_empty()
    }

    pub fn thresholds(&self) -> &[f32] {
        &self.threshold
    }

    pub fn aliases(&self) -> &[u32] {
        &self.alias
    }

    /// The piece drawn by `u_piece` (which column) and `u_test` (whether to
    /// keep it or take its alias), both uniform in [0, 1).
    pub fn sample(&self, u_piece: f32, u_test: f32) -> usize {
        let i = ((u_piece * self.len() as f32) as usize).min(self.len() - 1);
        match u_test < self.threshold[i] {
            true => i,
            false => self.alias[i] as usize,
        }
    }

    /// The probability of each piece that the table holds: its own column's
    /// kept share plus what the columns aliased to it give.
    pub fn probabilities(&self) -> Vec<f64> {
        let n = self.len() as f64;
        let mut p: Vec<f64> = self.threshold.iter().map(|&t| t as f64 / n).collect();
        for (i, &a) in self.alias.iter().enumerate() {
            p[a as usize] += (1.0 - self.threshold[i] as f64) / n;
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_then_invert_is_identity() {
        let d = PiecewiseConstant1D::new(&[1.0, 0.0, 3.0, 2.0, 0.5]);
        for i in 0..1000 {
            let u = (i as f32 + 0.5) / 1000.0;
            let (x, pdf, _) = d.sample(u);
            assert!(pdf > 0.0);
            assert!((d.invert(x) - u).abs() < 1e-5, "u {u} x {x}");
        }
    }

    #[test]
    fn black_function_is_uniform() {
        let d = PiecewiseConstant1D::new(&[0.0; 8]);
        let (x, pdf, _) = d.sample(0.3);
        assert!((x - 0.3).abs() < 1e-6);
        assert_eq!(pdf, 1.0);
        let d2 = PiecewiseConstant2D::new(&[0.0; 12], 4, 3);
        let (p, pdf) = d2.sample(Vec2::new(0.2, 0.7));
        assert!(p.is_finite() && pdf == 1.0);
    }

    #[test]
    fn pdf_integrates_to_one() {
        let func: Vec<f32> = (0..24 * 12).map(|i| ((i * 7919) % 13) as f32).collect();
        let d = PiecewiseConstant2D::new(&func, 24, 12);
        let mut sum = 0.0f64;
        for y in 0..12 {
            for x in 0..24 {
                let p = Vec2::new((x as f32 + 0.5) / 24.0, (y as f32 + 0.5) / 12.0);
                sum += d.pdf(p) as f64 / (24.0 * 12.0);
            }
        }
        assert!((sum - 1.0).abs() < 1e-5, "{sum}");
    }

    #[test]
    fn alias_table_holds_the_weights() {
        let weights = [0.0f32, 3.0, 1.0, 0.5, 7.25, 0.0, 2.0, 1e-6, 4.0];
        let table = AliasTable::new(&weights);
        let total: f64 = weights.iter().map(|&w| w as f64).sum();
        for (p, &w) in table.probabilities().iter().zip(&weights) {
            assert!(
                (p - w as f64 / total).abs() < 1e-7,
                "{p} against {}",
                w as f64 / total
            );
        }
        // Zero weights are never drawn, whatever the numbers.
        for k in 0..1000 {
            let i = table.sample(k as f32 / 1000.0, ((k * 7919) % 1000) as f32 / 1000.0);
            assert!(weights[i] > 0.0, "drew piece {i}");
        }
        let uniform = AliasTable::new(&[0.0; 4]);
        assert_eq!(uniform.probabilities(), vec![0.25; 4]);
    }

    #[test]
    fn alias_table_draws_by_weight() {
        let weights: Vec<f32> = (0..37).map(|i| ((i * 13) % 11) as f32 + 0.25).collect();
        let table = AliasTable::new(&weights);
        let n = 400_000;
        let mut counts = vec![0usize; weights.len()];
        let mut state = 0x2545f491u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state >> 8) as f32 / 16777216.0
        };
        for _ in 0..n {
            counts[table.sample(next(), next())] += 1;
        }
        let total: f32 = weights.iter().sum();
        for (c, w) in counts.iter().zip(&weights) {
            let expected = n as f64 * (*w / total) as f64;
            assert!(
                (*c as f64 - expected).abs() < 5.0 * expected.sqrt() + 1.0,
                "{c} against {expected}"
            );
        }
    }
}
