//! Smoothing of a worn wheel profile (the paper's section 2.4 and Fig. 3).
//!
//! A wear step removes the radius decrements of eq 9 element by element; the result
//! can hold dips that no rail could have produced: a wheel surface more concave than the
//! tightest rail head it touched there. The paper's remedy, as implemented here:
//!
//! 1. *Circle-arc chain*: at every worn element the limit curvature is the tightest
//!    rail curvature contacted in the step (never below the curvature the profile already
//!    had there, so unworn geometry such as the flange root stays as designed).
//! 2. *C2 spline smoothing*: the wear depth is replaced by a cubic smoothing spline
//!    (Reinsch 1967) with a documented length scale, which removes the grid noise of
//!    the slice distribution (eq 5).
//! 3. *Pushing the chain into the profile*: wherever the worn profile is more concave
//!    than its arc, the profile point is lifted onto the arc through its neighbours and
//!    the material this leaves on the wheel is removed from the neighbours instead
//!    (Gauss–Seidel sweeps until no element violates, or the push stalls:
//!    `SmoothingSettings::push_stall_sweeps`), so the step's mass stays what
//!    the wear law removed while a too-narrow band spreads. The push comes after the
//!    spline (the paper lists it first; it repeats both) so that a round ends on the
//!    physical constraint, which the spline alone can break again.
//! 4. *Compatibility check* of the result; repeat from 2 until compatible or the bound
//!    on rounds is hit, which is reported (not hidden).
//!
//! Profiles here are height arrays `z_mm` on the wheel's equidistant grid: z is the
//! radius increase above the measuring circle (physics.md §1), wear lowers it; the
//! depth array `d_mm` is the radius decrement (≥ 0). Curvature is the true plane-curve
//! curvature of z(y), positive where the profile is concave seen from the rail
//! (z'' > 0, a valley), which is the sense in which a convex rail head of curvature κ
//! fits: compatible where the valley curvature ≤ κ.

use serde::{Deserialize, Serialize};

/// Numerical knobs of the smoothing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmoothingSettings {
    /// Length scale L of the C2 smoothing spline, mm (default 4 mm). The spline's
    /// penalty weight is λ = L⁴/Δy; larger L flattens the wear distribution more, 0
    /// turns the spline off. The paper has the smoothing "balance the errors caused by
    /// the discretization" (section 2.4) without a length; 4 mm is the shortest that does
    /// so at its 1500 km steps: at 2 mm a step's flank wear band stays as narrow as the
    /// contact that wore it, deepens in one go where short steps would let the contact
    /// move on, and halving the step moved μ by 6–9 % (single runs scattering ±8 % as the
    /// flange contact flipped between regimes); at 3 mm still by +23 % on the paper
    /// study's regional line; at 4 mm by +1.5 % on the curvy test line, and 1500 km steps
    /// land within 1.5 % of 0.1 mm updates (issue 4). The cut-off wavelength 2πL ≈ 25 mm
    /// is about twice a tread contact's width.
    pub spline_length_mm: f64,
    /// Most smoothing rounds (arc push + spline + check) per wheel and step (default 8).
    /// More rounds rarely change anything; the result reports when the bound was hit.
    pub max_rounds: usize,
    /// Most Gauss–Seidel sweeps when pushing the arc chain in (default 500; a sweep
    /// costs one pass over the elements, and spreading a narrow band takes many).
    pub max_push_sweeps: usize,
    /// The push also ends when its largest excess curvature has fallen by less than 1 %
    /// over this many sweeps (default 50; 0: only `max_push_sweeps` ends it). A push
    /// that stalls so is circling a fixed point, an element lifted onto a neighbour
    /// that lifts it back: in the paper study's seed 1, 405 of the 462 pushes that
    /// ran past 450 sweeps had not lowered their excess by 1 % in the last 200, and
    /// those sweeps were two thirds of all (model revision 11).
    pub push_stall_sweeps: usize,
    /// Curvature tolerance of the compatibility check, 1/mm (default 1e-3, i.e. a valley
    /// of radius 1000 mm more than the rail allows is accepted; the grid's second
    /// differences of a smooth profile are not more accurate than this).
    pub curvature_tolerance_per_mm: f64,
}

impl Default for SmoothingSettings {
    fn default() -> Self {
        Self {
            spline_length_mm: 4.0,
            max_rounds: 8,
            max_push_sweeps: 500,
            push_stall_sweeps: 50,
            curvature_tolerance_per_mm: 1e-3,
        }
    }
}

/// A smoothing setting out of its range.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("smoothing setting {field} = {value} must be {expect}")]
pub struct SmoothingSettingError {
    pub field: &'static str,
    pub value: f64,
    pub expect: &'static str,
}

impl SmoothingSettings {
    /// Rejects settings that would turn a part of the smoothing off by accident or feed
    /// it a non-number (a zero spline length is allowed: it is the documented "off").
    pub fn check(&self) -> Result<(), SmoothingSettingError> {
        let bad = |field, value, expect| {
            Err(SmoothingSettingError {
                field,
                value,
                expect,
            })
        };
        if !(self.spline_length_mm.is_finite() && self.spline_length_mm >= 0.0) {
            return bad(
                "spline_length_mm",
                self.spline_length_mm,
                "finite and ≥ 0 (0: no spline)",
            );
        }
        if self.max_rounds == 0 {
            return bad("max_rounds", 0.0, "≥ 1");
        }
        if self.max_push_sweeps == 0 {
            return bad("max_push_sweeps", 0.0, "≥ 1");
        }
        let tol = self.curvature_tolerance_per_mm;
        if !(tol.is_finite() && tol >= 0.0) {
            return bad("curvature_tolerance_per_mm", tol, "finite and ≥ 0");
        }
        Ok(())
    }
}

/// What smoothing did to one wheel's wear depth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SmoothingReport {
    /// Rounds run (1 ..= max_rounds).
    pub rounds: usize,
    /// The result is curvature-compatible with the rail curvatures contacted.
    pub compatible: bool,
    /// True when `max_rounds` was reached without compatibility.
    pub round_bound_hit: bool,
    /// Largest curvature excess left, 1/mm (≤ tolerance when compatible).
    pub max_excess_curvature_per_mm: f64,
    /// (mass after − mass before) / mass before of the wear depth (ρ·Σ2πrΔrΔy).
    pub mass_change_rel: f64,
    /// Largest curvature excess the pre-step profile already had at the elements checked
    /// at the end (those worn in this step, their neighbours, and those the arc push
    /// spread the band onto), 1/mm: what a step's wear cannot undo (it only removes
    /// material). Compare `max_excess_curvature_per_mm` with it.
    pub pre_step_excess_curvature_per_mm: f64,
    /// Sweeps of the arc push over all rounds, and the rounds whose push ended because it
    /// had stalled (`SmoothingSettings::push_stall_sweeps`).
    pub push_sweeps: usize,
    pub pushes_stalled: usize,
}

/// Why smoothing refused its input.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SmoothingError {
    #[error(
        "smoothing needs equal-length arrays ≥ 3 elements: z {z}, depth {depth}, rail curvature {kappa}, radius {radius}"
    )]
    Lengths {
        z: usize,
        depth: usize,
        kappa: usize,
        radius: usize,
    },
    #[error("element {element}: {what} is {value} (must be finite{extra})")]
    BadValue {
        element: usize,
        what: &'static str,
        value: f64,
        extra: &'static str,
    },
    #[error("grid step must be positive and finite, got {0} mm")]
    BadStep(f64),
}

/// Valley curvature of the profile z at element i, 1/mm (0 at the ends).
fn valley_curvature(z: &[f64], i: usize, dy: f64) -> f64 {
    if i == 0 || i + 1 >= z.len() {
        return 0.0;
    }
    let d2 = (z[i - 1] - 2.0 * z[i] + z[i + 1]) / (dy * dy);
    let d1 = (z[i + 1] - z[i - 1]) / (2.0 * dy);
    d2 / arc_stretch(d1)
}

/// (1 + z'²)^(3/2), the arc-length factor of a curvature: as q·√q, a fraction of
/// `powf`'s cost (the curvature checks evaluate it at every element and sweep).
#[inline]
fn arc_stretch(slope: f64) -> f64 {
    let q = 1.0 + slope * slope;
    q * q.sqrt()
}

/// Valley curvature of every element of a profile, 1/mm (see module docs).
pub fn valley_curvatures_per_mm(z_mm: &[f64], dy_mm: f64) -> Vec<f64> {
    (0..z_mm.len())
        .map(|i| valley_curvature(z_mm, i, dy_mm))
        .collect()
}

/// The limit curvature per element: where the element or a neighbour was worn, the
/// tightest rail curvature contacted around it, but never below the curvature of the
/// as-designed profile there (the new wheel's own root radius is accepted; taking the
/// pre-step profile instead would let the tolerance ratchet up step by step);
/// `None` where nothing was worn (no constraint).
fn limits(design: &[f64], depth: &[f64], kappa_rail: &[f64]) -> Vec<Option<f64>> {
    let n = design.len();
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(1);
            let hi = (i + 1).min(n - 1);
            let worn = (lo..=hi).any(|k| depth[k] > 0.0);
            if !worn || i == 0 || i + 1 == n {
                return None;
            }
            let rail = (lo..=hi).map(|k| kappa_rail[k]).fold(0.0, f64::max);
            Some(rail.max(design[i]))
        })
        .collect()
}

fn max_excess(z_before: &[f64], depth: &[f64], lim: &[Option<f64>], dy: f64) -> f64 {
    let z: Vec<f64> = z_before.iter().zip(depth).map(|(a, d)| a - d).collect();
    lim.iter()
        .enumerate()
        .filter_map(|(i, l)| l.map(|l| valley_curvature(&z, i, dy) - l))
        .fold(0.0, f64::max)
}

fn rescale(radius: &[f64], d: &mut [f64], target: f64) {
    let m = mass(radius, d);
    if m > 0.0 {
        let s = target / m;
        for x in d.iter_mut() {
            *x *= s;
        }
    }
}

fn mass(radius: &[f64], depth: &[f64]) -> f64 {
    radius.iter().zip(depth).map(|(r, d)| r * d).sum()
}

/// Smooths one wheel's wear depth of a step. Inputs on the wheel's grid: `z_before_mm`
/// the profile before the step, `depth_mm` the raw radius decrements of eq 9,
/// `rail_curvature_per_mm` the tightest rail curvature contacted per element in the
/// step, `design_curvature_per_mm` the valley curvature of the as-new profile
/// ([`valley_curvatures_per_mm`]), `radius_mm` the rolling radius per element before
/// the step (weights of the mass, eq 9). Returns the smoothed depth (≥ 0, same mass) and the report.
pub fn smooth_wear_depth(
    z_before_mm: &[f64],
    depth_mm: &[f64],
    rail_curvature_per_mm: &[f64],
    design_curvature_per_mm: &[f64],
    radius_mm: &[f64],
    dy_mm: f64,
    settings: &SmoothingSettings,
) -> Result<(Vec<f64>, SmoothingReport), SmoothingError> {
    let n = z_before_mm.len();
    if n < 3
        || depth_mm.len() != n
        || rail_curvature_per_mm.len() != n
        || design_curvature_per_mm.len() != n
        || radius_mm.len() != n
    {
        return Err(SmoothingError::Lengths {
            z: n,
            depth: depth_mm.len(),
            kappa: rail_curvature_per_mm.len(),
            radius: radius_mm.len(),
        });
    }
    if !(dy_mm.is_finite() && dy_mm > 0.0) {
        return Err(SmoothingError::BadStep(dy_mm));
    }
    for i in 0..n {
        let checks: [(&'static str, f64, bool, &'static str); 4] = [
            ("profile height", z_before_mm[i], true, ""),
            ("wear depth", depth_mm[i], depth_mm[i] >= 0.0, " and ≥ 0"),
            (
                "rail curvature",
                rail_curvature_per_mm[i],
                rail_curvature_per_mm[i] >= 0.0,
                " and ≥ 0",
            ),
            ("radius", radius_mm[i], radius_mm[i] > 0.0, " and > 0"),
        ];
        for (what, value, ok, extra) in checks {
            if !(value.is_finite() && ok) {
                return Err(SmoothingError::BadValue {
                    element: i,
                    what,
                    value,
                    extra,
                });
            }
        }
    }
    let target = mass(radius_mm, depth_mm);
    let mut d = depth_mm.to_vec();
    if target == 0.0 {
        return Ok((
            d,
            SmoothingReport {
                rounds: 0,
                compatible: true,
                round_bound_hit: false,
                max_excess_curvature_per_mm: 0.0,
                mass_change_rel: 0.0,
                pre_step_excess_curvature_per_mm: 0.0,
                push_sweeps: 0,
                pushes_stalled: 0,
            },
        ));
    }
    let mut lim = limits(design_curvature_per_mm, depth_mm, rail_curvature_per_mm);
    let tol = settings.curvature_tolerance_per_mm;
    let lambda = settings.spline_length_mm.powi(4) / dy_mm;
    let mut rounds = 0;
    let (mut push_sweeps, mut pushes_stalled) = (0, 0);
    let mut excess = max_excess(z_before_mm, &d, &lim, dy_mm);
    while rounds < settings.max_rounds.max(1) {
        rounds += 1;
        if lambda > 0.0 {
            d = smoothing_spline(&d, dy_mm, lambda);
            for x in &mut d {
                *x = x.max(0.0);
            }
            rescale(radius_mm, &mut d, target);
        }
        let ground = PushGround {
            z_before: z_before_mm,
            radius: radius_mm,
            design: design_curvature_per_mm,
            dy: dy_mm,
        };
        let push = push_arc_chain(
            &ground,
            &mut d,
            &mut lim,
            0.5 * tol,
            (settings.max_push_sweeps, settings.push_stall_sweeps),
        );
        push_sweeps += push.sweeps;
        pushes_stalled += usize::from(push.stalled);
        rescale(radius_mm, &mut d, target);
        excess = max_excess(z_before_mm, &d, &lim, dy_mm);
        if excess <= tol {
            break;
        }
    }
    let compatible = excess <= tol;
    // Over the elements checked at the end: the push adds those it spreads the band onto,
    // and one of them may carry an older kink that a step's wear cannot undo (the push
    // lifts an element by no more than this step's depth there).
    let pre_step_excess = max_excess(z_before_mm, &vec![0.0; n], &lim, dy_mm);
    Ok((
        d.clone(),
        SmoothingReport {
            rounds,
            compatible,
            round_bound_hit: !compatible,
            max_excess_curvature_per_mm: excess,
            mass_change_rel: mass(radius_mm, &d) / target - 1.0,
            pre_step_excess_curvature_per_mm: pre_step_excess,
            push_sweeps,
            pushes_stalled,
        },
    ))
}

/// Pushes the rail's arc into every element that is more concave than its limit: the
/// element is lifted onto the arc of limit curvature through its neighbours and the
/// material left there is taken from the two neighbours instead (half each, radius-
/// weighted so the mass of eq 9 is kept), which spreads a too-narrow wear band the way a
/// wider rail head would have worn it. Sweeps until no element violates by more than
/// `tol` or `sweeps` is reached. Lifting never goes above the pre-step profile.
/// Successive over-relaxation factor of the push sweeps (1 = plain Gauss–Seidel; up to
/// ~1.9 converges faster on the long diffusion a wide band needs).
const OVER_RELAXATION: f64 = 1.6;

/// The fixed data of one wheel the push works against.
struct PushGround<'a> {
    z_before: &'a [f64],
    radius: &'a [f64],
    design: &'a [f64],
    dy: f64,
}

/// Share by which a push's largest excess must fall over `push_stall_sweeps` sweeps for
/// it to go on.
const STALL_DROP: f64 = 0.01;

/// How an arc push ended.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PushEnd {
    sweeps: usize,
    /// Ended because the largest excess had stalled (not compatible, not at the cap).
    stalled: bool,
}

/// `sweeps`: the most sweeps and the stall window (`SmoothingSettings`).
fn push_arc_chain(
    g: &PushGround<'_>,
    d: &mut [f64],
    lim: &mut [Option<f64>],
    tol: f64,
    (sweeps, stall): (usize, usize),
) -> PushEnd {
    let PushGround {
        z_before,
        radius,
        design,
        dy,
    } = *g;
    let n = d.len();
    // An element's excess depends only on its own and its neighbours' depths and its
    // limit: one found compatible stays so until a push moves one of those, so a sweep
    // evaluates only the elements a push has touched since (the same sweeps, the same
    // pushes in the same order, at a fraction of the evaluations once the violations
    // are local).
    let mut pending: Vec<bool> = lim.iter().map(Option::is_some).collect();
    let (mut lo, mut hi) = (1, n - 1);
    // The largest excess at the last stall check.
    let mut checked = f64::INFINITY;
    let mut end = PushEnd {
        sweeps: 0,
        stalled: false,
    };
    for sweep in 1..=sweeps {
        end.sweeps = sweep;
        let mut worst: f64 = 0.0;
        let (mut next_lo, mut next_hi) = (n, 0);
        let mut i = lo;
        while i < hi.min(n - 1) {
            let at = i;
            i += 1;
            if !pending[at] {
                continue;
            }
            let Some(l) = lim[at] else { continue };
            let zl = z_before[at - 1] - d[at - 1];
            let zr = z_before[at + 1] - d[at + 1];
            let zi = z_before[at] - d[at];
            let slope = (zr - zl) / (2.0 * dy);
            let stretch = arc_stretch(slope);
            let second = (zl - 2.0 * zi + zr) / (dy * dy);
            let excess = second - l * stretch;
            if excess <= 0.0 {
                pending[at] = false;
                continue;
            }
            worst = worst.max(excess / stretch);
            // Lifting z_i by δ and lowering both neighbours by δ/2 lowers the second
            // difference by 3δ/dy² (over-relaxed: the neighbours' own pushes undo part).
            let delta = (OVER_RELAXATION * excess * dy * dy / 3.0).min(d[at]);
            // Still too concave: evaluated again next sweep, pushed or not.
            next_lo = next_lo.min(at.saturating_sub(2).max(1));
            next_hi = next_hi.max((at + 3).min(n - 1));
            if delta <= 0.0 {
                continue;
            }
            d[at] -= delta;
            d[at - 1] += 0.5 * delta * radius[at] / radius[at - 1];
            d[at + 1] += 0.5 * delta * radius[at] / radius[at + 1];
            // Elements the band spreads onto are now touched by the same rail head.
            for k in [at - 1, at + 1] {
                if lim[k].is_none() && k > 0 && k + 1 < n {
                    lim[k] = Some(l.max(design[k]));
                }
            }
            // Every element whose stencil holds a moved depth; those after `at` are
            // still ahead in this sweep, as they were in a full one.
            pending[at.saturating_sub(2)..=(at + 2).min(n - 1)].fill(true);
            hi = hi.max((at + 3).min(n - 1));
        }
        if worst <= tol {
            break;
        }
        if stall > 0 && sweep % stall == 0 {
            if worst > (1.0 - STALL_DROP) * checked {
                end.stalled = true;
                break;
            }
            checked = worst;
        }
        lo = next_lo;
        hi = next_hi;
        if lo >= hi {
            break;
        }
    }
    end
}

/// Cubic smoothing spline (Reinsch 1967) of equidistant data `y` with step `h`: the
/// natural cubic spline s minimising Σ (y_i − s_i)² + λ ∫ s''². Returns its knot values.
/// Solved as (R + λ QᵀQ) γ = Qᵀy, s = y − λ Q γ, a pentadiagonal SPD system for the
/// interior second derivatives γ. Preserves Σ y_i exactly (the columns of Q sum to 0).
pub fn smoothing_spline(y: &[f64], h: f64, lambda: f64) -> Vec<f64> {
    let n = y.len();
    if n < 3 || lambda <= 0.0 {
        return y.to_vec();
    }
    let m = n - 2; // interior knots 1..=n-2, unknown γ_k for knot k+1
    // Q is n × m with column k = (1, −2, 1)/h at rows k, k+1, k+2.
    // R is m × m tridiagonal: diag 2h/3, off h/6.
    // A = R + λ QᵀQ: QᵀQ has diag 6/h², off1 −4/h², off2 1/h².
    let ih2 = 1.0 / (h * h);
    let a0 = vec![2.0 * h / 3.0 + lambda * 6.0 * ih2; m];
    let a1 = vec![h / 6.0 - lambda * 4.0 * ih2; m.saturating_sub(1)];
    let a2 = vec![lambda * ih2; m.saturating_sub(2)];
    // End columns of Q touch only rows 0 and n−1 once: QᵀQ diag is 6/h² everywhere
    // (1 + 4 + 1), off-diagonals as above, exact for all k.
    let mut rhs: Vec<f64> = (0..m)
        .map(|k| (y[k] - 2.0 * y[k + 1] + y[k + 2]) / h)
        .collect();
    // Banded LDLᵀ (bandwidth 2).
    let mut l1 = vec![0.0; m];
    let mut l2 = vec![0.0; m];
    let mut dg = vec![0.0; m];
    for k in 0..m {
        let mut dk = a0[k];
        if k >= 1 {
            dk -= l1[k - 1] * l1[k - 1] * dg[k - 1];
        }
        if k >= 2 {
            dk -= l2[k - 2] * l2[k - 2] * dg[k - 2];
        }
        dg[k] = dk;
        if k + 1 < m {
            let mut e = a1[k];
            if k >= 1 {
                e -= l1[k - 1] * l2[k - 1] * dg[k - 1];
            }
            l1[k] = e / dk;
        }
        if k + 2 < m {
            l2[k] = a2[k] / dk;
        }
    }
    // Forward, diagonal, backward.
    for k in 0..m {
        if k >= 1 {
            rhs[k] -= l1[k - 1] * rhs[k - 1];
        }
        if k >= 2 {
            rhs[k] -= l2[k - 2] * rhs[k - 2];
        }
    }
    for k in 0..m {
        rhs[k] /= dg[k];
    }
    for k in (0..m).rev() {
        if k + 1 < m {
            rhs[k] -= l1[k] * rhs[k + 1];
        }
        if k + 2 < m {
            rhs[k] -= l2[k] * rhs[k + 2];
        }
    }
    let gamma = rhs;
    let mut s = y.to_vec();
    for (k, g) in gamma.iter().enumerate() {
        s[k] -= lambda * g / h;
        s[k + 1] += 2.0 * lambda * g / h;
        s[k + 2] -= lambda * g / h;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tread-like profile: gentle parabola (valley radius 1000 mm) on a 1 mm grid.
    fn tread(n: usize) -> Vec<f64> {
        (0..n).map(|i| (i as f64 - 60.0).powi(2) / 2000.0).collect()
    }

    #[test]
    fn smoothing_spline_reproduces_straight_lines_and_keeps_the_sum() {
        // A straight line has ∫s''² = 0: the spline returns it unchanged.
        let line: Vec<f64> = (0..40).map(|i| 0.3 + 0.05 * i as f64).collect();
        let s = smoothing_spline(&line, 1.0, 16.0);
        for (a, b) in line.iter().zip(&s) {
            assert!((a - b).abs() < 1e-10);
        }
        // Noise is damped, the sum kept.
        let noisy: Vec<f64> = (0..40)
            .map(|i| if i % 2 == 0 { 1.0 } else { 0.0 })
            .collect();
        let s = smoothing_spline(&noisy, 1.0, 16.0);
        assert!((s.iter().sum::<f64>() - noisy.iter().sum::<f64>()).abs() < 1e-9);
        let amp = s[10..30]
            .iter()
            .fold(0.0_f64, |m, x| m.max((x - 0.5).abs()));
        assert!(amp < 0.05, "alternating noise left with amplitude {amp}");
    }

    #[test]
    fn smoothing_spline_solves_its_normal_equations() {
        // s = y − λ Q γ with (R + λ QᵀQ) γ = Qᵀ y  ⇔  γ are the spline's second
        // derivatives at the interior knots: R γ = Qᵀ s. Check that identity directly.
        let y: Vec<f64> = (0..25).map(|i| ((i * 37) % 11) as f64 * 0.1).collect();
        let (h, lambda) = (1.0, 5.0);
        let s = smoothing_spline(&y, h, lambda);
        let m = y.len() - 2;
        let qts = |v: &[f64], k: usize| (v[k] - 2.0 * v[k + 1] + v[k + 2]) / h;
        // γ from s: λQγ = y − s → read γ_k back from the first row it touches.
        let mut gamma = vec![0.0; m];
        // Recover γ properly by recursion on rows 0..m: row k = γ_k − 2γ_{k−1} + γ_{k−2}.
        for k in 0..m {
            let mut r = (y[k] - s[k]) * h / lambda;
            if k >= 1 {
                r += 2.0 * gamma[k - 1];
            }
            if k >= 2 {
                r -= gamma[k - 2];
            }
            gamma[k] = r;
        }
        for k in 0..m {
            let mut rg = 2.0 * h / 3.0 * gamma[k];
            if k >= 1 {
                rg += h / 6.0 * gamma[k - 1];
            }
            if k + 1 < m {
                rg += h / 6.0 * gamma[k + 1];
            }
            assert!(
                (rg - qts(&s, k)).abs() < 1e-8,
                "knot {k}: {rg} vs {}",
                qts(&s, k)
            );
        }
    }

    #[test]
    fn the_pre_step_excess_covers_the_elements_the_band_spreads_onto() {
        // An older kink (a 0.05 mm dip at element 69, valley curvature 0.1/mm) four
        // elements past a 0.5 mm deep band worn at 55..=65: not among the elements the
        // step wore or their neighbours, but the push spreads the band onto it, so the
        // final check looks at it, and what the profile had there before the step must
        // count as the pre-step excess (it counted 0, and the report called a step that
        // never touched the kink worse than before).
        let design = valley_curvatures_per_mm(&tread(121), 1.0);
        let mut z = tread(121);
        z[69] -= 0.05;
        let mut depth = vec![0.0; 121];
        for x in &mut depth[55..=65] {
            *x = 0.5;
        }
        let kappa = vec![1.0 / 300.0; 121];
        let radius: Vec<f64> = z.iter().map(|x| 460.0 + x).collect();
        let initial = limits(&design, &depth, &kappa);
        assert!(
            initial[69].is_none(),
            "the kink lies outside the worn elements"
        );
        let kink = valley_curvature(&z, 69, 1.0) - 1.0 / 300.0;
        assert!(kink > 0.09, "{kink}");
        let (_, rep) = smooth_wear_depth(
            &z,
            &depth,
            &kappa,
            &design,
            &radius,
            1.0,
            &SmoothingSettings::default(),
        )
        .unwrap();
        assert!(
            (rep.pre_step_excess_curvature_per_mm - kink).abs() < 1e-9,
            "{rep:?} vs the kink's {kink}"
        );
        assert!(rep.compatible, "{rep:?}");
    }

    /// The push as first written: every element with a limit evaluated in every sweep.
    fn push_every_element(g: &PushGround<'_>, d: &mut [f64], lim: &mut [Option<f64>], tol: f64) {
        let n = d.len();
        for _ in 0..500 {
            let mut worst: f64 = 0.0;
            for i in 1..n - 1 {
                let Some(l) = lim[i] else { continue };
                let zl = g.z_before[i - 1] - d[i - 1];
                let zr = g.z_before[i + 1] - d[i + 1];
                let zi = g.z_before[i] - d[i];
                let stretch = arc_stretch((zr - zl) / (2.0 * g.dy));
                let excess = (zl - 2.0 * zi + zr) / (g.dy * g.dy) - l * stretch;
                if excess <= 0.0 {
                    continue;
                }
                worst = worst.max(excess / stretch);
                let delta = (OVER_RELAXATION * excess * g.dy * g.dy / 3.0).min(d[i]);
                if delta <= 0.0 {
                    continue;
                }
                d[i] -= delta;
                d[i - 1] += 0.5 * delta * g.radius[i] / g.radius[i - 1];
                d[i + 1] += 0.5 * delta * g.radius[i] / g.radius[i + 1];
                for k in [i - 1, i + 1] {
                    if lim[k].is_none() && k > 0 && k + 1 < n {
                        lim[k] = Some(l.max(g.design[k]));
                    }
                }
            }
            if worst <= tol {
                break;
            }
        }
    }

    #[test]
    fn the_push_evaluating_only_touched_elements_gives_the_full_sweeps_bits() {
        // 300 pseudo-random wear patterns (a few bands of random place, width and depth,
        // on random scattered elements, some at the grid's ends, some elements worn to
        // nothing beside deep ones: those stay too concave without being pushed).
        let z = tread(121);
        let radius: Vec<f64> = z.iter().map(|x| 460.0 + x).collect();
        let design = valley_curvatures_per_mm(&z, 1.0);
        let kappa = vec![1.0 / 300.0; 121];
        let g = PushGround {
            z_before: &z,
            radius: &radius,
            design: &design,
            dy: 1.0,
        };
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut pushes_differ = 0;
        for _ in 0..300 {
            let mut depth = vec![0.0; 121];
            for _ in 0..1 + (next() * 4.0) as usize {
                let at = (next() * 121.0) as usize;
                let width = 1 + (next() * 6.0) as usize;
                for x in &mut depth[at..(at + width).min(121)] {
                    *x = if next() < 0.2 { 0.0 } else { next() * 0.8 };
                }
            }
            let lim = limits(&design, &depth, &kappa);
            let (mut d_full, mut lim_full) = (depth.clone(), lim.clone());
            let (mut d, mut lim) = (depth.clone(), lim);
            push_every_element(&g, &mut d_full, &mut lim_full, 1e-4);
            push_arc_chain(&g, &mut d, &mut lim, 1e-4, (500, 0));
            assert_eq!(d, d_full, "wear {depth:?}");
            assert_eq!(lim, lim_full, "wear {depth:?}");
            pushes_differ += usize::from(d != depth);
        }
        assert!(
            pushes_differ > 250,
            "only {pushes_differ} of 300 needed pushing"
        );
    }

    #[test]
    fn a_wear_spike_narrower_than_the_rail_head_is_smoothed_to_compatibility() {
        let z = tread(121);
        // 0.2 mm deep, 1 element wide: valley curvature 0.4/mm ≫ rail crown 1/300 mm.
        let mut depth = vec![0.0; 121];
        depth[60] = 0.2;
        let kappa = vec![1.0 / 300.0; 121];
        let radius: Vec<f64> = z.iter().map(|x| 460.0 + x).collect();
        let before = max_excess(
            &z,
            &depth,
            &limits(&valley_curvatures_per_mm(&z, 1.0), &depth, &kappa),
            1.0,
        );
        assert!(before > 0.1);
        let (d, rep) = smooth_wear_depth(
            &z,
            &depth,
            &kappa,
            &valley_curvatures_per_mm(&z, 1.0),
            &radius,
            1.0,
            &SmoothingSettings::default(),
        )
        .unwrap();
        assert!(rep.compatible && !rep.round_bound_hit, "{rep:?}");
        assert!(rep.mass_change_rel.abs() < 0.01, "{rep:?}");
        // The material is spread, not lost: the band widens and the peak falls.
        assert!(d[60] < 0.05, "peak {}", d[60]);
        assert!(d.iter().all(|x| *x >= 0.0));
        let worn: Vec<f64> = z.iter().zip(&d).map(|(a, b)| a - b).collect();
        for (i, k) in valley_curvatures_per_mm(&worn, 1.0).iter().enumerate() {
            if d[i.saturating_sub(1)..(i + 2).min(121)]
                .iter()
                .any(|x| *x > 0.0)
                && i > 0
                && i < 120
            {
                assert!(*k <= 1.0 / 300.0 + 1e-3, "element {i}: curvature {k}");
            }
        }
    }

    #[test]
    fn a_smooth_wide_wear_band_is_left_essentially_unchanged() {
        let z = tread(121);
        // Smooth band: half-width six spline lengths (24 mm at the default 4 mm), 20 µm
        // deep, valley curvature ≤ 2e-4/mm < 1/300.
        let half_width_mm = 6.0 * SmoothingSettings::default().spline_length_mm;
        assert!(half_width_mm < 55.0, "the band must fit the 121 mm grid");
        let depth: Vec<f64> = (0..121)
            .map(|i| {
                let u = (i as f64 - 60.0) / half_width_mm;
                if u.abs() < 1.0 {
                    0.02 * (0.5 * std::f64::consts::PI * u).cos().powi(2)
                } else {
                    0.0
                }
            })
            .collect();
        let kappa = vec![1.0 / 300.0; 121];
        let radius: Vec<f64> = z.iter().map(|x| 460.0 + x).collect();
        let (d, rep) = smooth_wear_depth(
            &z,
            &depth,
            &kappa,
            &valley_curvatures_per_mm(&z, 1.0),
            &radius,
            1.0,
            &SmoothingSettings::default(),
        )
        .unwrap();
        assert!(rep.compatible, "{rep:?}");
        assert!(rep.mass_change_rel.abs() < 0.01);
        let max_change = d
            .iter()
            .zip(&depth)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            max_change < 0.1 * 0.02,
            "a compatible band moved by {max_change} mm"
        );
    }

    #[test]
    fn bad_inputs_name_the_element_and_value() {
        let z = tread(10);
        let mut depth = vec![0.0; 10];
        depth[4] = -1.0;
        let e = smooth_wear_depth(
            &z,
            &depth,
            &[0.0; 10],
            &[0.0; 10],
            &[460.0; 10],
            1.0,
            &SmoothingSettings::default(),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "element 4: wear depth is -1 (must be finite and ≥ 0)"
        );
    }

    #[test]
    fn a_flange_root_band_on_s1002_becomes_compatible_with_the_gauge_corner_and_valid() {
        // A 0.4 mm deep, 8 mm wide flange band where the S1002 root (R 13 concave)
        // meets the UIC60 gauge corner (R 13 convex), plus a tread band on the crown
        // (R 300): the raw band makes the root tighter than R 13.
        let p = crate::profile::Profile::s1002();
        let z = p.z_mm().to_vec();
        let n = z.len();
        let y0 = p.y0_mm();
        let band = |c: f64, h: f64, peak: f64| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let u = (y0 + i as f64 - c) / h;
                    if u.abs() < 1.0 {
                        peak * (1.0 - u * u)
                    } else {
                        0.0
                    }
                })
                .collect()
        };
        let t = band(0.0, 8.0, 0.012);
        let f = band(-37.5, 4.0, 0.4);
        let depth: Vec<f64> = t.iter().zip(&f).map(|(a, b)| a + b).collect();
        let kappa: Vec<f64> = (0..n)
            .map(|i| if f[i] > 0.0 { 1.0 / 13.0 } else { 1.0 / 300.0 })
            .collect();
        let radius: Vec<f64> = z.iter().map(|x| 460.0 + x).collect();
        let lim = limits(&valley_curvatures_per_mm(&z, 1.0), &depth, &kappa);
        assert!(
            max_excess(&z, &depth, &lim, 1.0) > 1e-3,
            "the raw band must be incompatible"
        );
        let (d, rep) = smooth_wear_depth(
            &z,
            &depth,
            &kappa,
            &valley_curvatures_per_mm(&z, 1.0),
            &radius,
            1.0,
            &SmoothingSettings::default(),
        )
        .unwrap();
        assert!(rep.compatible && !rep.round_bound_hit, "{rep:?}");
        assert!(rep.mass_change_rel.abs() < 0.01, "{rep:?}");
        let worn: Vec<f64> = z.iter().zip(&d).map(|(a, b)| a - b).collect();
        let q = p.with_heights(worn).unwrap();
        q.validate().unwrap();
    }

    /// The inputs of one wheel's smoothing in a step (columns as `smooth_wear_depth`'s
    /// arguments, 1 mm grid), written from two steps of the paper study's seed 1 whose
    /// arc pushes stalled.
    fn step_inputs(csv: &str) -> [Vec<f64>; 5] {
        let mut cols: [Vec<f64>; 5] = Default::default();
        for line in csv.lines().skip(1) {
            for (c, v) in cols.iter_mut().zip(line.split(',')) {
                c.push(v.parse().unwrap());
            }
        }
        cols
    }

    #[test]
    fn a_stalled_arc_push_ends_early_with_the_depth_that_pushing_on_gives() {
        // A tread band made compatible in 3 rounds, and a flank band that stays
        // incompatible for all 8 (its pre-step profile already was): pushed to the cap
        // of 500 sweeps per round, or ended where 50 sweeps lowered the excess by < 1 %.
        for (name, csv) in [
            ("tread", include_str!("testdata/push_stalls_tread.csv")),
            ("flank", include_str!("testdata/push_stalls_flank.csv")),
        ] {
            let [z, depth, kappa, design, radius] = step_inputs(csv);
            let smooth = |stall| {
                let settings = SmoothingSettings {
                    push_stall_sweeps: stall,
                    ..SmoothingSettings::default()
                };
                smooth_wear_depth(&z, &depth, &kappa, &design, &radius, 1.0, &settings).unwrap()
            };
            let (full, full_rep) = smooth(0);
            let (cut, cut_rep) = smooth(50);
            assert_eq!(full_rep.pushes_stalled, 0, "{name}");
            assert!(cut_rep.pushes_stalled >= 1, "{name}: {cut_rep:?}");
            assert!(
                cut_rep.push_sweeps * 2 < full_rep.push_sweeps,
                "{name}: {} against {} sweeps",
                cut_rep.push_sweeps,
                full_rep.push_sweeps
            );
            assert_eq!(
                (cut_rep.rounds, cut_rep.compatible),
                (full_rep.rounds, full_rep.compatible),
                "{name}"
            );
            // The sweeps left out moved the depth by a few µm at most (0.3 % of the
            // deepest element on the flank, where the radial depth is mm) and the excess
            // by under 1 %: what a stalled push does, it undoes.
            let deepest = depth.iter().copied().fold(0.0, f64::max);
            let moved = full
                .iter()
                .zip(&cut)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(moved < 0.005 * deepest, "{name}: {moved} mm of {deepest}");
            let (e_full, e_cut) = (
                full_rep.max_excess_curvature_per_mm,
                cut_rep.max_excess_curvature_per_mm,
            );
            assert!(
                (e_cut - e_full).abs() <= 0.01 * e_full,
                "{name}: {e_cut} / {e_full}"
            );
            assert!(cut_rep.mass_change_rel.abs() < 1e-9, "{name}: {cut_rep:?}");
        }
    }
}
