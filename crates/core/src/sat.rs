//! Summed-area tables, accumulated in f64: region sums in O(1).

/// A summed-area table over a `width x height` grid of f64 values.
///
/// `integral(x0, y0, x1, y1)` is the sum over the half-open rectangle
/// `[x0, x1) x [y0, y1)`, read from four entries of a `(width+1) x (height+1)`
/// table whose first row and column are zero.
#[derive(Debug, Clone)]
pub struct SummedAreaTable {
    width: usize,
    height: usize,
    table: Vec<f64>,
}

impl SummedAreaTable {
    /// Build from `height` rows of `width` values produced by `value(x, y)`.
    pub fn new(width: usize, height: usize, mut value: impl FnMut(usize, usize) -> f64) -> Self {
        Self::from_rows(width, height, |y, out| {
            for (x, v) in out.iter_mut().enumerate() {
                *v = value(x, y);
            }
        })
    }

    /// Build from rows: `fill_row(y, row)` writes the `width` values of row `y`.
    pub fn from_rows(
        width: usize,
        height: usize,
        mut fill_row: impl FnMut(usize, &mut [f64]),
    ) -> Self {
        let stride = width + 1;
        let mut table = vec![0.0f64; stride * (height + 1)];
        let mut values = vec![0.0f64; width];
        // The row prefix sum is a serial chain of additions; cutting the row
        // into lanes that are summed side by side keeps the FPU busy.
        const LANES: usize = 4;
        let lane = width.div_ceil(LANES).max(1);
        for y in 0..height {
            fill_row(y, &mut values);
            let (above, this) = table.split_at_mut((y + 1) * stride);
            let above = &above[y * stride + 1..y * stride + stride];
            let this = &mut this[1..stride];
            let mut acc = [0.0f64; LANES];
            for i in 0..lane {
                for (k, a) in acc.iter_mut().enumerate() {
                    let x = k * lane + i;
                    if x < width {
                        *a += values[x];
                        this[x] = *a;
                    }
                }
            }
            let mut offset = 0.0f64;
            for (k, a) in acc.iter().enumerate() {
                let start = (k * lane).min(width);
                let end = ((k + 1) * lane).min(width);
                for x in start..end {
                    this[x] += offset + above[x];
                }
                offset += a;
            }
        }
        SummedAreaTable {
            width,
            height,
            table,
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }

    /// Sum over `[x0, x1) x [y0, y1)`.
    #[inline]
    pub fn integral(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> f64 {
        let stride = self.width + 1;
        let at = |x: u32, y: u32| self.table[y as usize * stride + x as usize];
        at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn region_sums_match_brute_force() {
        let (w, h) = (13usize, 7usize);
        let value = |x: usize, y: usize| ((x * 31 + y * 17) % 11) as f64 + 0.25;
        let sat = SummedAreaTable::new(w, h, value);
        for (x0, y0, x1, y1) in [(0, 0, 13, 7), (2, 1, 5, 6), (12, 6, 13, 7), (4, 4, 4, 6)] {
            let mut brute = 0.0;
            for y in y0..y1 {
                for x in x0..x1 {
                    brute += value(x, y);
                }
            }
            let got = sat.integral(x0 as u32, y0 as u32, x1 as u32, y1 as u32);
            assert!((got - brute).abs() < 1e-9, "{got} vs {brute}");
        }
    }
}
