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
        let stride = width + 1;
        let mut table = vec![0.0f64; stride * (height + 1)];
        for y in 0..height {
            let mut row_sum = 0.0f64;
            let (above, this) = table.split_at_mut((y + 1) * stride);
            let above = &above[y * stride..];
            let this = &mut this[..stride];
            for x in 0..width {
                row_sum += value(x, y);
                this[x + 1] = above[x + 1] + row_sum;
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

    /// Sum over the whole grid.
    pub fn total(&self) -> f64 {
        self.integral(0, 0, self.width as u32, self.height as u32)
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
