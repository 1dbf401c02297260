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
}
