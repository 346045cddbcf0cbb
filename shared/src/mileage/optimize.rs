//! The gradient method of eq 11 over the rectangular stiffness domain E:
//! s_i = s_{i−1} + Δs·grad M / |grad M|, projected onto E, with central finite
//! differences for grad M; a step that does not improve M is halved, and the search
//! stops when Δs falls below a tolerance (or grad M vanishes, or the step is pinned to
//! a corner of E). Stiffnesses are in MN/m per axle box, (s_x, s_y).

use serde::{Deserialize, Serialize};

/// The domain E, MN/m. Default: physics.md §7's sensible sweep domain
/// (s_x 5–60, s_y 1–20 MN/m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rectangle {
    pub sx_min_mn_per_m: f64,
    pub sx_max_mn_per_m: f64,
    pub sy_min_mn_per_m: f64,
    pub sy_max_mn_per_m: f64,
}

impl Default for Rectangle {
    fn default() -> Self {
        Self {
            sx_min_mn_per_m: 5.0,
            sx_max_mn_per_m: 60.0,
            sy_min_mn_per_m: 1.0,
            sy_max_mn_per_m: 20.0,
        }
    }
}

impl Rectangle {
    /// The nearest point of E (coordinate-wise clamp = Euclidean projection on a box).
    pub fn project(&self, s: [f64; 2]) -> [f64; 2] {
        [
            s[0].clamp(self.sx_min_mn_per_m, self.sx_max_mn_per_m),
            s[1].clamp(self.sy_min_mn_per_m, self.sy_max_mn_per_m),
        ]
    }

    /// Lower corner (s_x, s_y), MN/m.
    pub fn lo(&self) -> [f64; 2] {
        [self.sx_min_mn_per_m, self.sy_min_mn_per_m]
    }

    /// Upper corner (s_x, s_y), MN/m.
    pub fn hi(&self) -> [f64; 2] {
        [self.sx_max_mn_per_m, self.sy_max_mn_per_m]
    }
}

/// The central-difference stencil of grad M at `s` with half-width `h`, per axis k:
/// (s + h e_k, s − h e_k, their distance), both clipped to E, so the difference is
/// one-sided at an edge of E and the width 0 when E is flat along k.
pub fn difference_stencil(
    domain: &Rectangle,
    s: [f64; 2],
    h: f64,
) -> [([f64; 2], [f64; 2], f64); 2] {
    let (lo, hi) = (domain.lo(), domain.hi());
    std::array::from_fn(|k| {
        let mut up = s;
        let mut dn = s;
        up[k] = (s[k] + h).min(hi[k]);
        dn[k] = (s[k] - h).max(lo[k]);
        (up, dn, up[k] - dn[k])
    })
}

/// One step of eq 11: s + Δs·grad M/|grad M|, projected onto E; `None` when the
/// gradient is zero or not finite (no direction to go).
pub fn ascent_step(domain: &Rectangle, s: [f64; 2], grad: [f64; 2], step: f64) -> Option<[f64; 2]> {
    let norm = grad[0].hypot(grad[1]);
    (norm.is_finite() && norm > 0.0)
        .then(|| domain.project([s[0] + step * grad[0] / norm, s[1] + step * grad[1] / norm]))
}

/// A coarse `n[0]` × `n[1]` grid over E, edges included, s_x varying fastest (a
/// count of 1 takes E's middle along that axis). Eq 11 is a local method: where M is
/// flat within its sampling noise around a single start (the built-in line's M moves by
/// ≈ 0.1 % per MN/m of s_x near the vehicle's 31 MN/m but by 20 % across E), the
/// gradient leads nowhere, so the search starts from the grid's best point instead.
pub fn coarse_grid(domain: &Rectangle, n: [usize; 2]) -> Vec<[f64; 2]> {
    let axis = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        match n {
            0 => Vec::new(),
            1 => vec![0.5 * (lo + hi)],
            _ => (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect(),
        }
    };
    let xs = axis(domain.sx_min_mn_per_m, domain.sx_max_mn_per_m, n[0]);
    let ys = axis(domain.sy_min_mn_per_m, domain.sy_max_mn_per_m, n[1]);
    ys.iter()
        .flat_map(|&y| xs.iter().map(move |&x| [x, y]))
        .collect()
}

/// Knobs of the gradient search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimizeSettings {
    /// Initial step length Δs, MN/m (default 5: about a tenth of E's s_x side).
    pub step_mn_per_m: f64,
    /// Half-width of the central differences, MN/m (default 1; smaller follows noise of
    /// M, larger blurs the optimum). Clipped to E at its edges (one-sided there).
    pub difference_mn_per_m: f64,
    /// Stop once Δs has been halved below this, MN/m (default 0.5).
    pub min_step_mn_per_m: f64,
    /// Most evaluations of M (default 60), a guard against a flat or noisy M.
    pub max_evaluations: usize,
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        Self {
            step_mn_per_m: 5.0,
            difference_mn_per_m: 1.0,
            min_step_mn_per_m: 0.5,
            max_evaluations: 60,
        }
    }
}

/// One accepted point of the search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// (s_x, s_y), MN/m.
    pub stiffness_mn_per_m: [f64; 2],
    pub mileage_km: f64,
    /// grad M at this point, km per (MN/m) (NaN for the last point if not evaluated).
    pub gradient_km_per_mn_per_m: [f64; 2],
    /// Δs in force when the point was left, MN/m.
    pub step_mn_per_m: f64,
}

/// Why the search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Δs was halved below `min_step_mn_per_m`.
    StepBelowTolerance,
    /// grad M = 0 (M flat around the point, e.g. capped everywhere).
    ZeroGradient,
    /// The projected step does not move (gradient points out of a corner of E).
    PinnedAtBoundary,
    /// `max_evaluations` reached.
    EvaluationBudget,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimizeResult {
    pub path: Vec<PathPoint>,
    pub best_mn_per_m: [f64; 2],
    pub best_mileage_km: f64,
    pub evaluations: usize,
    pub stop: StopReason,
}

/// Maximises `mileage_km(s)` over E from `start` by eq 11.
pub fn maximize<E>(
    domain: &Rectangle,
    start_mn_per_m: [f64; 2],
    settings: &OptimizeSettings,
    mut mileage_km: impl FnMut([f64; 2]) -> Result<f64, E>,
) -> Result<OptimizeResult, E> {
    let mut evaluations = 0;
    let mut eval = |s: [f64; 2], n: &mut usize| {
        *n += 1;
        mileage_km(s)
    };
    let mut s = domain.project(start_mn_per_m);
    let mut m = eval(s, &mut evaluations)?;
    let mut step = settings.step_mn_per_m;
    let mut path = Vec::new();
    let stop = loop {
        if evaluations + 5 > settings.max_evaluations {
            path.push(point(s, m, [f64::NAN; 2], step));
            break StopReason::EvaluationBudget;
        }
        let mut grad = [0.0; 2];
        for (g, (up, dn, width)) in
            grad.iter_mut()
                .zip(difference_stencil(domain, s, settings.difference_mn_per_m))
        {
            if width > 0.0 {
                let mu = if up == s {
                    m
                } else {
                    eval(up, &mut evaluations)?
                };
                let md = if dn == s {
                    m
                } else {
                    eval(dn, &mut evaluations)?
                };
                *g = (mu - md) / width;
            }
        }
        path.push(point(s, m, grad, step));
        if ascent_step(domain, s, grad, step).is_none() {
            break StopReason::ZeroGradient;
        }
        let mut improved = false;
        while step >= settings.min_step_mn_per_m {
            let Some(cand) = ascent_step(domain, s, grad, step) else {
                break;
            };
            if cand == s || evaluations >= settings.max_evaluations {
                break;
            }
            let mc = eval(cand, &mut evaluations)?;
            if mc > m {
                s = cand;
                m = mc;
                improved = true;
                break;
            }
            step *= 0.5;
        }
        if !improved {
            let last = path.len() - 1;
            path[last].step_mn_per_m = step;
            break if step < settings.min_step_mn_per_m {
                StopReason::StepBelowTolerance
            } else if ascent_step(domain, s, grad, step) == Some(s) {
                StopReason::PinnedAtBoundary
            } else {
                StopReason::EvaluationBudget
            };
        }
    };
    Ok(OptimizeResult {
        path,
        best_mn_per_m: s,
        best_mileage_km: m,
        evaluations,
        stop,
    })
}

fn point(s: [f64; 2], m: f64, g: [f64; 2], step: f64) -> PathPoint {
    PathPoint {
        stiffness_mn_per_m: s,
        mileage_km: m,
        gradient_km_per_mn_per_m: g,
        step_mn_per_m: step,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_coarse_grid_spans_e_edges_included() {
        let e = Rectangle::default();
        let g = coarse_grid(&e, [3, 2]);
        assert_eq!(
            g,
            vec![
                [5.0, 1.0],
                [32.5, 1.0],
                [60.0, 1.0],
                [5.0, 20.0],
                [32.5, 20.0],
                [60.0, 20.0]
            ]
        );
        assert_eq!(coarse_grid(&e, [1, 1]), vec![[32.5, 10.5]]);
        assert!(coarse_grid(&e, [0, 3]).is_empty());
        assert!(
            g.iter().all(|&p| e.project(p) == p),
            "every point lies in E"
        );
    }

    #[test]
    fn gradient_ascent_finds_the_peak_of_a_concave_mileage_surface() {
        // M = 300 000 − 40(s_x − 20)² − 300(s_y − 6)² km: optimum (20, 6) inside E.
        let m = |s: [f64; 2]| -> Result<f64, ()> {
            Ok(300_000.0 - 40.0 * (s[0] - 20.0).powi(2) - 300.0 * (s[1] - 6.0).powi(2))
        };
        let r = maximize(
            &Rectangle::default(),
            [31.4, 3.9],
            &OptimizeSettings::default(),
            m,
        )
        .unwrap();
        assert_eq!(r.stop, StopReason::StepBelowTolerance);
        assert!(
            (r.best_mn_per_m[0] - 20.0).abs() < 1.0,
            "{:?}",
            r.best_mn_per_m
        );
        assert!(
            (r.best_mn_per_m[1] - 6.0).abs() < 1.0,
            "{:?}",
            r.best_mn_per_m
        );
        // Every accepted step improved M.
        for w in r.path.windows(2) {
            assert!(w[1].mileage_km > w[0].mileage_km);
        }
        // Central differences of a quadratic are exact.
        let g = r.path[0].gradient_km_per_mn_per_m;
        assert!((g[0] - (-80.0 * (31.4 - 20.0))).abs() < 1e-6);
        assert!((g[1] - (-600.0 * (3.9 - 6.0))).abs() < 1e-6);
    }

    #[test]
    fn an_optimum_outside_the_domain_is_found_on_its_edge() {
        // M grows as s_x falls (softer guidance steers better): optimum at s_x = 5.
        let m = |s: [f64; 2]| -> Result<f64, ()> {
            Ok(100_000.0 - 1000.0 * s[0] - 100.0 * (s[1] - 4.0).powi(2))
        };
        let r = maximize(
            &Rectangle::default(),
            [31.4, 10.0],
            &OptimizeSettings::default(),
            m,
        )
        .unwrap();
        assert!((r.best_mn_per_m[0] - 5.0).abs() < 1e-9, "{:?}", r);
        assert!((r.best_mn_per_m[1] - 4.0).abs() < 1.0, "{:?}", r);
        assert!(r.path.iter().all(|p| {
            let s = p.stiffness_mn_per_m;
            (5.0..=60.0).contains(&s[0]) && (1.0..=20.0).contains(&s[1])
        }));
    }

    #[test]
    fn a_flat_mileage_stops_at_once_and_errors_pass_through() {
        let r = maximize(
            &Rectangle::default(),
            [10.0, 5.0],
            &OptimizeSettings::default(),
            |_| Ok::<f64, ()>(2.0e6),
        )
        .unwrap();
        assert_eq!(r.stop, StopReason::ZeroGradient);
        assert_eq!(r.path.len(), 1);
        let e = maximize(
            &Rectangle::default(),
            [10.0, 5.0],
            &OptimizeSettings::default(),
            |_| Err::<f64, &str>("boom"),
        );
        assert_eq!(e.unwrap_err(), "boom");
    }
}
