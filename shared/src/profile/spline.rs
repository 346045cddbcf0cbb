//! Cubic splines for profiles: the C2 natural cubic spline on an equidistant grid that
//! every profile holds for its geometry, and a natural spline through irregular points
//! used once, to resample measured profiles onto that grid.

/// Natural cubic spline through values on an equidistant grid `x0 + i·h`.
///
/// Natural end conditions (zero second derivative) are used because a profile's ends
/// (flange back, field-side chamfer, rail head sides) are never in contact.
#[derive(Clone, Debug, PartialEq)]
pub struct GridSpline {
    x0: f64,
    h: f64,
    /// 1/h, h²/6 and h/6: an evaluation multiplies instead of dividing (the table
    /// builds' searches evaluate splines millions of times per realization).
    inv_h: f64,
    h2_6: f64,
    h_6: f64,
    y: Vec<f64>,
    /// Second derivatives at the nodes.
    m: Vec<f64>,
}

impl GridSpline {
    /// Spline through `y[i]` at `x0 + i·h`; needs at least two nodes and `h > 0`.
    pub fn new(x0: f64, h: f64, y: Vec<f64>) -> Self {
        let m = natural_second_derivatives_uniform(h, &y);
        Self {
            x0,
            h,
            inv_h: 1.0 / h,
            h2_6: h * h / 6.0,
            h_6: h / 6.0,
            y,
            m,
        }
    }

    pub fn x0(&self) -> f64 {
        self.x0
    }

    pub fn step(&self) -> f64 {
        self.h
    }

    pub fn values(&self) -> &[f64] {
        &self.y
    }

    pub fn x_end(&self) -> f64 {
        self.x0 + self.h * (self.y.len() - 1) as f64
    }

    /// Interval index and local coordinate t ∈ [0, 1]; outside the grid the end
    /// interval's cubic is extrapolated.
    #[inline]
    fn locate(&self, x: f64) -> (usize, f64) {
        let u = (x - self.x0) * self.inv_h;
        let last = self.y.len() - 2;
        let k = if u > 0.0 { (u as usize).min(last) } else { 0 };
        (k, u - k as f64)
    }

    /// Value, first and second derivative at `x`.
    // Always inlined: the table build's searches use one or two of the three, which
    // leaves the rest dead only once inlined (as a call it was 11 % of a realization).
    #[inline(always)]
    pub fn eval3(&self, x: f64) -> (f64, f64, f64) {
        let (k, t) = self.locate(x);
        let (y0, y1) = (self.y[k], self.y[k + 1]);
        let (m0, m1) = (self.m[k], self.m[k + 1]);
        let s = 1.0 - t;
        let v = s * y0 + t * y1 + self.h2_6 * ((s * s * s - s) * m0 + (t * t * t - t) * m1);
        let d = (y1 - y0) * self.inv_h
            + self.h_6 * ((1.0 - 3.0 * s * s) * m0 + (3.0 * t * t - 1.0) * m1);
        let dd = s * m0 + t * m1;
        (v, d, dd)
    }

    /// Value and first derivative at `x`.
    #[inline(always)]
    pub fn eval2(&self, x: f64) -> (f64, f64) {
        let (v, d, _) = self.eval3(x);
        (v, d)
    }

    #[inline(always)]
    pub fn value(&self, x: f64) -> f64 {
        self.eval3(x).0
    }
}

/// Second derivatives of the natural cubic spline through equidistant values.
fn natural_second_derivatives_uniform(h: f64, y: &[f64]) -> Vec<f64> {
    let n = y.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Tridiagonal system h/6·m[i-1] + 2h/3·m[i] + h/6·m[i+1] = Δ²y/h, solved by Thomas.
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let rhs = 6.0 * (y[i + 1] - 2.0 * y[i] + y[i - 1]) / (h * h);
        let denom = 4.0 - c[i - 1];
        c[i] = 1.0 / denom;
        d[i] = (rhs - d[i - 1]) / denom;
    }
    for i in (1..n - 1).rev() {
        m[i] = d[i] - c[i] * m[i + 1];
    }
    m
}

/// Natural cubic spline through points with strictly increasing, irregular abscissae.
#[derive(Clone, Debug)]
pub struct PointSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

impl PointSpline {
    /// `x` strictly increasing, same length as `y`, at least two points.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        let n = x.len();
        let mut m = vec![0.0; n];
        if n >= 3 {
            let mut c = vec![0.0; n];
            let mut d = vec![0.0; n];
            for i in 1..n - 1 {
                let h0 = x[i] - x[i - 1];
                let h1 = x[i + 1] - x[i];
                let rhs = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
                let a = h0;
                let b = 2.0 * (h0 + h1);
                let denom = b - a * c[i - 1];
                c[i] = h1 / denom;
                d[i] = (rhs - a * d[i - 1]) / denom;
            }
            for i in (1..n - 1).rev() {
                m[i] = d[i] - c[i] * m[i + 1];
            }
        }
        Self { x, y, m }
    }

    pub fn value(&self, x: f64) -> f64 {
        let n = self.x.len();
        let k = match self.x.partition_point(|&xi| xi <= x) {
            0 => 0,
            p if p >= n => n - 2,
            p => p - 1,
        };
        let h = self.x[k + 1] - self.x[k];
        let t = (x - self.x[k]) / h;
        let s = 1.0 - t;
        s * self.y[k]
            + t * self.y[k + 1]
            + h * h / 6.0 * ((s * s * s - s) * self.m[k] + (t * t * t - t) * self.m[k + 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spline_reproduces_a_cubic_in_the_interior() {
        // A natural spline is exact for a quadratic only with matching end curvature;
        // far from the ends the end condition's influence decays like (2-√3)^k.
        let f = |x: f64| 0.5 * x * x - 2.0 * x + 1.0;
        let xs: Vec<f64> = (0..41).map(|i| -20.0 + i as f64).collect();
        let s = GridSpline::new(-20.0, 1.0, xs.iter().map(|&x| f(x)).collect());
        for x in [-3.3, 0.0, 2.7, 5.5] {
            let (v, d, dd) = s.eval3(x);
            assert!((v - f(x)).abs() < 1e-6, "value at {x}: {v}");
            assert!((d - (x - 2.0)).abs() < 1e-6, "slope at {x}: {d}");
            assert!((dd - 1.0).abs() < 1e-5, "curvature at {x}: {dd}");
        }
    }

    #[test]
    fn irregular_spline_interpolates_its_points_and_a_smooth_curve() {
        let xs: Vec<f64> = (0..60).map(|i| (i as f64 * 0.37).powf(1.1)).collect();
        let ys: Vec<f64> = xs.iter().map(|x| x.sin()).collect();
        let s = PointSpline::new(xs.clone(), ys.clone());
        for (x, y) in xs.iter().zip(&ys) {
            assert!((s.value(*x) - y).abs() < 1e-12);
        }
        // Cubic spline error bound ≈ h⁴·max|f⁗|/384 with h ≤ 0.5: 2e-4.
        assert!((s.value(5.0) - 5.0f64.sin()).abs() < 2e-4);
    }
}
