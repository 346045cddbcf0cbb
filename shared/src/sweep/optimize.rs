//! The stochastic stiffness optimiser (paper section 7): eq 22, M(s) = Eμ(s) = max!, by
//! the gradient method of eq 11 over the rectangular domain E, every evaluation point a
//! set of Monte Carlo realizations; then eq 23, D(s) = Dμ(s) = min!, as the
//! supplementary objective over the region where M is within ε of its maximum.
//!
//! - Common random numbers: every point is evaluated with the same seeds, so the
//!   per-seed central differences (μ_k(s + h e_i) − μ_k(s − h e_i)) / 2h see the change
//!   in s, not the noise between seeds. The gradient is their mean, its standard error
//!   their deviation / √n.
//! - The step is that of eq 11 and is projected onto E
//!   ([`crate::mileage::optimize::ascent_step`], shared with `optimize --line`).
//! - The step Δs is halved when the gradient is not significant
//!   (|ḡ| < z·√(SE_x² + SE_y²), z = 2 by default) and whenever the candidate does not
//!   improve M (paired mean difference over the common seeds ≤ 0).
//! - Tolerance: the search stops once Δs < `min_step_mn_per_m`; the optimum is then a
//!   point from which no step of length ≥ that tolerance along the estimated gradient
//!   improves M, i.e. located to within about the tolerance along the gradient.
//!
//! The search is a deterministic function of the samples: [`maximize_expected`] asks
//! its evaluator for batches of points and nothing else, so an evaluator that returns
//! journaled samples (the runner's directory, [`DirPoints`]) replays an interrupted
//! search exactly and runs only what is missing.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{JobSpec, Realizer, SweepError, SweepPlan, files, run_in_process, same_point};
use crate::mileage::optimize::{Rectangle, ascent_step, difference_stencil};
use crate::protocol::{SampleRecord, Stiffness};
use crate::stats;

/// File name of the optimiser's result in its directory.
pub const OPTIMUM_JSON: &str = "optimum.json";

/// Knobs of the stochastic gradient search. Stiffnesses in MN/m per axle box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StochasticSettings {
    /// Initial step Δs, MN/m (default: a tenth of E's longer side, see
    /// [`StochasticSettings::for_domain`]; 5 MN/m without a domain).
    pub step_mn_per_m: f64,
    /// Half-width h of the central differences, MN/m (default Δs/5). Smaller follows the
    /// roughness of single realizations, larger blurs the optimum.
    pub difference_mn_per_m: f64,
    /// Stop once Δs has been halved below this, MN/m (default Δs/10): the tolerance to
    /// which the optimum is located along the gradient.
    pub min_step_mn_per_m: f64,
    /// Most distinct evaluation points (default 60), a guard against a flat M.
    pub max_points: usize,
    /// z of the significance test |ḡ| ≥ z·SE(ḡ) (default 2: about 95 % one-sided).
    pub significance_z: f64,
    /// ε of the eq 23 region M ≥ (1 − ε)·max M (default 0.02, the 2 %).
    pub epsilon: f64,
}

impl Default for StochasticSettings {
    fn default() -> Self {
        Self {
            step_mn_per_m: 5.0,
            difference_mn_per_m: 1.0,
            min_step_mn_per_m: 0.5,
            max_points: 60,
            significance_z: 2.0,
            epsilon: 0.02,
        }
    }
}

impl StochasticSettings {
    /// Defaults scaled to E: Δs = a tenth of its longer side (5.5 MN/m for the paper's
    /// 5–60 × 1–20 MN/m, close to `optimize --line`'s 5), h = Δs/5, tolerance Δs/10.
    pub fn for_domain(domain: &Rectangle) -> Self {
        let side = (domain.sx_max_mn_per_m - domain.sx_min_mn_per_m)
            .max(domain.sy_max_mn_per_m - domain.sy_min_mn_per_m);
        if !(side.is_finite() && side > 0.0) {
            return Self::default();
        }
        let step = side / 10.0;
        Self {
            step_mn_per_m: step,
            difference_mn_per_m: step / 5.0,
            min_step_mn_per_m: step / 10.0,
            ..Self::default()
        }
    }

    /// The settings with a new initial step; h and the tolerance follow it.
    pub fn with_step(self, step_mn_per_m: f64) -> Self {
        Self {
            step_mn_per_m,
            difference_mn_per_m: step_mn_per_m / 5.0,
            min_step_mn_per_m: step_mn_per_m / 10.0,
            ..self
        }
    }

    pub fn check(&self) -> Result<(), String> {
        for (field, v) in [
            ("step_mn_per_m", self.step_mn_per_m),
            ("difference_mn_per_m", self.difference_mn_per_m),
            ("min_step_mn_per_m", self.min_step_mn_per_m),
            ("significance_z", self.significance_z),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{field} = {v}: must be finite and > 0"));
            }
        }
        if !(0.0..1.0).contains(&self.epsilon) {
            return Err(format!("epsilon = {}: must be in [0, 1)", self.epsilon));
        }
        Ok(())
    }
}

/// Mileage samples of one point, one per seed in seed order; `None`: the realization
/// failed (it drops out of the paired differences that need it).
pub type SeedSamples = Vec<Option<f64>>;

/// M, its standard error and D at one point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointEstimate {
    /// (s_x, s_y), MN/m.
    pub stiffness_mn_per_m: [f64; 2],
    /// Successful realizations.
    pub n: usize,
    /// M = Eμ, km.
    pub mean_km: f64,
    /// Standard error of M, km (`None` with fewer than two samples).
    pub standard_error_km: Option<f64>,
    /// D = Dμ, km (`None` with fewer than two samples).
    pub deviation_km: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The estimate of M, SE and D at `s` from its samples.
pub fn estimate(s: [f64; 2], samples: &[Option<f64>]) -> PointEstimate {
    let mus: Vec<f64> = samples.iter().flatten().copied().collect();
    let m = stats::moments(&mus);
    PointEstimate {
        stiffness_mn_per_m: s,
        n: m.n,
        mean_km: m.mean,
        standard_error_km: finite(m.standard_error),
        deviation_km: finite(m.deviation),
    }
}

/// Mean and standard error of the per-seed differences (a_k − b_k) / width over the
/// seeds where both succeeded; (NaN, NaN, 0) without any pair, SE NaN with one.
pub fn paired_difference(a: &[Option<f64>], b: &[Option<f64>], width: f64) -> (f64, f64, usize) {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .filter_map(|(x, y)| Some((x.as_ref()? - y.as_ref()?) / width))
        .collect();
    let m = stats::moments(&d);
    (m.mean, m.standard_error, m.n)
}

/// grad M at a point from the per-seed central differences.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GradientEstimate {
    /// Mean of the per-seed differences, km per MN/m (0 along an axis where E is flat).
    pub mean_km_per_mn_per_m: [f64; 2],
    /// Standard error of each component, km per MN/m (`None` with fewer than two pairs).
    pub standard_error_km_per_mn_per_m: [Option<f64>; 2],
    /// Whether |ḡ| ≥ z·√(SE_x² + SE_y²); with fewer than two seeds there is no noise
    /// estimate and any non-zero gradient counts as significant.
    pub significant: bool,
}

/// One accepted point of the search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StochasticPathPoint {
    #[serde(flatten)]
    pub estimate: PointEstimate,
    pub gradient: GradientEstimate,
    /// Δs in force when the search left (or ended at) this point, MN/m.
    pub step_mn_per_m: f64,
}

/// Why the search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StochasticStop {
    /// Δs was halved below the tolerance.
    StepBelowTolerance,
    /// ḡ = 0 (M flat around the point, e.g. capped everywhere).
    ZeroGradient,
    /// The projected step does not move (the gradient points out of a corner of E).
    PinnedAtBoundary,
    /// `max_points` reached.
    PointBudget,
}

/// What the search found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StochasticResult {
    /// Accepted points in order; the last is the optimum.
    pub path: Vec<StochasticPathPoint>,
    /// s* with M(s*) ± SE and D(s*).
    pub optimum: PointEstimate,
    pub stop: StochasticStop,
    /// Distinct points evaluated (accepted, stencils and rejected candidates).
    pub points_evaluated: usize,
    /// Batches asked of the evaluator.
    pub rounds: usize,
}

struct Cache {
    points: Vec<([f64; 2], SeedSamples)>,
    rounds: usize,
}

impl Cache {
    fn get(&self, s: [f64; 2]) -> Option<&SeedSamples> {
        self.points
            .iter()
            .find(|(p, _)| p[0].to_bits() == s[0].to_bits() && p[1].to_bits() == s[1].to_bits())
            .map(|(_, v)| v)
    }

    fn fetch<E>(
        &mut self,
        batch: &[[f64; 2]],
        evaluate: &mut impl FnMut(&[[f64; 2]]) -> Result<Vec<SeedSamples>, E>,
    ) -> Result<(), E> {
        let mut new: Vec<[f64; 2]> = Vec::new();
        for &p in batch {
            if self.get(p).is_none() && !new.contains(&p) {
                new.push(p);
            }
        }
        if new.is_empty() {
            return Ok(());
        }
        self.rounds += 1;
        let samples = evaluate(&new)?;
        self.points.extend(new.into_iter().zip(samples));
        Ok(())
    }

    fn samples(&self, s: [f64; 2]) -> &[Option<f64>] {
        self.get(s).map_or(&[], |v| v.as_slice())
    }
}

fn stencil_points(domain: &Rectangle, s: [f64; 2], h: f64) -> Vec<[f64; 2]> {
    let mut pts = vec![s];
    for (up, dn, _) in difference_stencil(domain, s, h) {
        pts.push(up);
        pts.push(dn);
    }
    pts
}

fn gradient_at(cache: &Cache, domain: &Rectangle, s: [f64; 2], h: f64, z: f64) -> GradientEstimate {
    let mut mean = [0.0; 2];
    let mut se = [None; 2];
    let mut noise2 = 0.0;
    let mut all_have_noise = true;
    for (k, (up, dn, width)) in difference_stencil(domain, s, h).into_iter().enumerate() {
        if width <= 0.0 {
            continue;
        }
        let (m, e, n) = paired_difference(cache.samples(up), cache.samples(dn), width);
        mean[k] = if n > 0 { m } else { 0.0 };
        se[k] = finite(e);
        match se[k] {
            Some(e) => noise2 += e * e,
            None => all_have_noise = false,
        }
    }
    let norm = mean[0].hypot(mean[1]);
    let significant = norm > 0.0 && (!all_have_noise || norm >= z * noise2.sqrt());
    GradientEstimate {
        mean_km_per_mn_per_m: mean,
        standard_error_km_per_mn_per_m: se,
        significant,
    }
}

/// Maximises M(s) = Eμ(s) over E from `start` (eq 22 by eq 11). `evaluate(points)`
/// returns every point's samples, one per common seed in seed order; it is called once
/// per round with the points not evaluated yet: the start and its stencil, then each
/// candidate, then each accepted candidate's stencil.
pub fn maximize_expected<E>(
    domain: &Rectangle,
    start_mn_per_m: [f64; 2],
    settings: &StochasticSettings,
    mut evaluate: impl FnMut(&[[f64; 2]]) -> Result<Vec<SeedSamples>, E>,
) -> Result<StochasticResult, E> {
    let h = settings.difference_mn_per_m;
    let mut cache = Cache {
        points: Vec::new(),
        rounds: 0,
    };
    let mut s = domain.project(start_mn_per_m);
    cache.fetch(&stencil_points(domain, s, h), &mut evaluate)?;
    let mut step = settings.step_mn_per_m;
    let mut path: Vec<StochasticPathPoint> = Vec::new();
    let stop = 'search: loop {
        let g = gradient_at(&cache, domain, s, h, settings.significance_z);
        path.push(StochasticPathPoint {
            estimate: estimate(s, cache.samples(s)),
            gradient: g,
            step_mn_per_m: step,
        });
        let grad = g.mean_km_per_mn_per_m;
        if ascent_step(domain, s, grad, step).is_none() {
            break StochasticStop::ZeroGradient;
        }
        if !g.significant {
            step *= 0.5;
        }
        loop {
            if let Some(last) = path.last_mut() {
                last.step_mn_per_m = step;
            }
            if step < settings.min_step_mn_per_m {
                break 'search StochasticStop::StepBelowTolerance;
            }
            let Some(cand) = ascent_step(domain, s, grad, step) else {
                break 'search StochasticStop::ZeroGradient;
            };
            if cand == s {
                break 'search StochasticStop::PinnedAtBoundary;
            }
            if cache.points.len() + 1 > settings.max_points {
                break 'search StochasticStop::PointBudget;
            }
            cache.fetch(&[cand], &mut evaluate)?;
            let (gain, _, pairs) = paired_difference(cache.samples(cand), cache.samples(s), 1.0);
            if pairs > 0 && gain > 0.0 {
                s = cand;
                if cache.points.len() + 4 > settings.max_points {
                    path.push(StochasticPathPoint {
                        estimate: estimate(s, cache.samples(s)),
                        gradient: GradientEstimate {
                            mean_km_per_mn_per_m: [f64::NAN; 2],
                            standard_error_km_per_mn_per_m: [None; 2],
                            significant: false,
                        },
                        step_mn_per_m: step,
                    });
                    break 'search StochasticStop::PointBudget;
                }
                cache.fetch(&stencil_points(domain, s, h), &mut evaluate)?;
                break;
            }
            step *= 0.5;
        }
    };
    Ok(StochasticResult {
        optimum: estimate(s, cache.samples(s)),
        path,
        stop,
        points_evaluated: cache.points.len(),
        rounds: cache.rounds,
    })
}

/// A candidate point of the eq 23 region.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionPoint {
    /// (s_x, s_y), MN/m.
    pub stiffness_mn_per_m: [f64; 2],
    pub mean_km: f64,
    pub deviation_km: Option<f64>,
}

/// Eq 23 as the supplementary objective: the points where M ≥ (1 − ε)·max M, and among
/// them the one with the lowest D.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Region {
    pub epsilon: f64,
    /// Where the candidates came from (e.g. "grid of runs/paper").
    pub source: String,
    /// max M over the candidates, km.
    pub max_mean_km: f64,
    /// (1 − ε)·max M, km.
    pub threshold_km: f64,
    pub points: Vec<RegionPoint>,
    /// The region's point with the lowest D (`None` if no point has a D).
    pub lowest_deviation: Option<RegionPoint>,
}

/// The eq 23 region over `candidates` (those without a finite M are left out).
pub fn region_eq23(candidates: &[RegionPoint], epsilon: f64, source: String) -> Option<Region> {
    let finite: Vec<RegionPoint> = candidates
        .iter()
        .filter(|c| c.mean_km.is_finite())
        .copied()
        .collect();
    let max = finite
        .iter()
        .map(|c| c.mean_km)
        .fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return None;
    }
    let threshold = (1.0 - epsilon) * max;
    let points: Vec<RegionPoint> = finite
        .into_iter()
        .filter(|c| c.mean_km >= threshold)
        .collect();
    let lowest_deviation = points
        .iter()
        .filter(|c| c.deviation_km.is_some())
        .min_by(|a, b| {
            a.deviation_km
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.deviation_km.unwrap_or(f64::INFINITY))
        })
        .copied();
    Some(Region {
        epsilon,
        source,
        max_mean_km: max,
        threshold_km: threshold,
        points,
        lowest_deviation,
    })
}

/// `optimum.json`: everything a user (and the report) needs of a search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimumFile {
    pub scenario_hash: String,
    pub domain_mn_per_m: Rectangle,
    pub start_mn_per_m: [f64; 2],
    pub settings: StochasticSettings,
    /// The common seeds, first..first + count.
    pub first_seed: u64,
    pub seeds: u64,
    /// The sweep directory the search started from (`--from-sweep`), if any.
    pub from_sweep: Option<PathBuf>,
    pub optimum: PointEstimate,
    pub stop: StochasticStop,
    pub points_evaluated: usize,
    pub path: Vec<StochasticPathPoint>,
    /// Eq 23 over the grid points of the sweep (or over the path without one).
    pub region: Option<Region>,
}

impl OptimumFile {
    pub fn load(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(OPTIMUM_JSON);
        let text = std::fs::read_to_string(&path).map_err(super::io_err(&path))?;
        serde_json::from_str(&text).map_err(|e| SweepError::Format {
            path: path.clone(),
            msg: e.to_string(),
        })
    }

    pub fn store(&self, dir: &Path) -> Result<(), SweepError> {
        let text = serde_json::to_string_pretty(self).unwrap_or_default();
        super::write_atomic(&dir.join(OPTIMUM_JSON), (text + "\n").as_bytes())
    }
}

/// The runner's stiffness (N/m) of an optimiser point (MN/m): a point within a relative
/// 1e-9 of a `known` one (a grid point) is that point bit for bit, so MN/m ↔ N/m
/// rounding never hides a journaled sample.
pub fn runner_stiffness(s_mn_per_m: [f64; 2], known: &[Stiffness]) -> Stiffness {
    let s = Stiffness {
        s_x_n_per_m: s_mn_per_m[0] * 1e6,
        s_y_n_per_m: s_mn_per_m[1] * 1e6,
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    known
        .iter()
        .find(|k| close(k.s_x_n_per_m, s.s_x_n_per_m) && close(k.s_y_n_per_m, s.s_y_n_per_m))
        .copied()
        .unwrap_or(s)
}

/// The settled sample of every seed of `seeds` at `at` (first success wins, as in the
/// fields); `None` for a failed or missing job.
pub fn samples_at(
    records: &[SampleRecord],
    at: Stiffness,
    seeds: std::ops::Range<u64>,
) -> SeedSamples {
    seeds
        .map(|seed| {
            records
                .iter()
                .filter(|r| r.seed == seed && same_point(r.stiffness, at))
                .find_map(|r| r.outcome.as_ref().ok().map(|s| s.mu_km))
        })
        .collect()
}

/// The evaluation points of a search kept in a sweep directory: each batch is appended
/// to the plan's explicit points and run by `run` (the runner: coordinator, workers,
/// journal), then read back from the journal. Samples of `--from-sweep` are copied into
/// the journal first where points and seeds coincide, so they are not recomputed.
pub struct DirPoints<R> {
    pub dir: PathBuf,
    pub plan: SweepPlan,
    /// Grid points the optimiser's points snap to (this plan's and the source sweep's).
    pub known: Vec<Stiffness>,
    /// Settled records of the source sweep (`--from-sweep`), reusable here.
    pub reusable: Vec<SampleRecord>,
    /// Runs the pending jobs of the plan in the directory (it is stored already).
    pub run: R,
}

impl<R, E> DirPoints<R>
where
    R: FnMut(&Path, &SweepPlan) -> Result<(), E>,
    E: From<SweepError>,
{
    /// Evaluates `points` (MN/m): see [`DirPoints`].
    pub fn evaluate(&mut self, points: &[[f64; 2]]) -> Result<Vec<SeedSamples>, E> {
        let at: Vec<Stiffness> = points
            .iter()
            .map(|p| runner_stiffness(*p, &self.known))
            .collect();
        for s in &at {
            if !self.plan.grid().iter().any(|g| same_point(*g, *s)) {
                self.plan.points.push(*s);
            }
        }
        self.plan.store(&self.dir)?;
        self.import(&at)?;
        (self.run)(&self.dir, &self.plan)?;
        let path = self.dir.join(files::JOURNAL);
        let records = crate::journal::read::<SampleRecord>(&path)
            .map_err(SweepError::from)?
            .records;
        Ok(at
            .iter()
            .map(|s| samples_at(&records, *s, self.plan.seed_range()))
            .collect())
    }

    fn import(&self, at: &[Stiffness]) -> Result<(), SweepError> {
        if self.reusable.is_empty() {
            return Ok(());
        }
        let path = self.dir.join(files::JOURNAL);
        let have = super::output::settled_keys(&crate::journal::recover(&path)?.records);
        let mut writer: Option<crate::journal::JournalWriter> = None;
        for r in &self.reusable {
            let wanted = at.iter().any(|s| same_point(*s, r.stiffness))
                && self.plan.seed_range().contains(&r.seed)
                && super::output::is_final(r)
                && !have.contains(&r.key());
            if wanted {
                let w = match &mut writer {
                    Some(w) => w,
                    None => writer.insert(crate::journal::JournalWriter::open(&path)?),
                };
                w.append(r)?;
            }
        }
        if let Some(w) = &mut writer {
            w.sync()?;
        }
        Ok(())
    }
}

/// Evaluates points in this process with `realizer` on `threads` threads: the library
/// path of the same search (unit tests, benchmarks). With `independent_seeds` every
/// point gets its own seeds (point p: first + p·K ..), which switches the common random
/// numbers off for comparison.
pub struct InProcessPoints<'a> {
    pub realizer: &'a dyn Realizer,
    pub first_seed: u64,
    pub seeds: u64,
    pub threads: usize,
    pub independent_seeds: bool,
    evaluated: u64,
}

impl<'a> InProcessPoints<'a> {
    pub fn new(realizer: &'a dyn Realizer, first_seed: u64, seeds: u64) -> Self {
        Self {
            realizer,
            first_seed,
            seeds,
            threads: 2,
            independent_seeds: false,
            evaluated: 0,
        }
    }

    pub fn evaluate(&mut self, points: &[[f64; 2]]) -> Vec<SeedSamples> {
        let mut jobs = Vec::new();
        for (i, p) in points.iter().enumerate() {
            let offset = if self.independent_seeds {
                (self.evaluated + i as u64) * self.seeds
            } else {
                0
            };
            for k in 0..self.seeds {
                jobs.push(JobSpec {
                    grid_index: i as u32,
                    stiffness: runner_stiffness(*p, &[]),
                    seed: self.first_seed + offset + k,
                    snapshots: false,
                });
            }
        }
        self.evaluated += points.len() as u64;
        let records = run_in_process(self.realizer, &jobs, self.threads);
        (0..points.len())
            .map(|i| {
                records
                    .iter()
                    .filter(|r| r.grid_index == i as u32 && super::output::is_final(r))
                    .map(|r| r.outcome.as_ref().ok().map(|s| s.mu_km))
                    .collect()
            })
            .collect()
    }
}

/// The runner of a [`DirPoints`] in this process (tests): runs the plan's pending jobs
/// with `realizer`, journals them and writes the outputs, as the coordinator does.
#[cfg(test)]
pub(crate) fn run_pending_in_process(
    realizer: &dyn Realizer,
    ran: &mut Vec<crate::protocol::JobKey>,
    dir: &Path,
    plan: &SweepPlan,
) -> Result<(), SweepError> {
    let path = dir.join(files::JOURNAL);
    let mut records = crate::journal::recover::<SampleRecord>(&path)?.records;
    let (pending, _) = super::output::pending_jobs(plan, &records);
    let jobs: Vec<JobSpec> = pending.iter().map(|(j, _)| *j).collect();
    let new = run_in_process(realizer, &jobs, 2);
    let mut w = crate::journal::JournalWriter::open(&path)?;
    for r in &new {
        w.append(r)?;
        ran.push(r.key());
    }
    w.sync()?;
    records.extend(new);
    super::output::write_all(dir, plan, &records, &Default::default())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::TrivialRealizer;

    #[test]
    fn a_search_in_a_directory_resumes_without_running_any_job_twice() {
        let (_guard, dir) = crate::scratch::scratch_dir("opt-resume");
        let r = ridge_at(1.5, 2.5);
        let mut spec = crate::sweep::SweepSpec::builtin("trivial").unwrap();
        spec.realizer = crate::sweep::RealizerConfig::Trivial(r.clone());
        spec.seeds = 4;
        let mut plan = spec.plan();
        plan.s_x_n_per_m.clear();
        plan.s_y_n_per_m.clear();
        let domain = trivial_domain();
        let settings = StochasticSettings::for_domain(&domain);
        let search =
            |plan: SweepPlan, ran: &mut Vec<crate::protocol::JobKey>, fail_after: usize| {
                let mut rounds = 0;
                let mut pts = DirPoints {
                    dir: dir.clone(),
                    plan,
                    known: Vec::new(),
                    reusable: Vec::new(),
                    run: |d: &Path, p: &SweepPlan| -> Result<(), SweepError> {
                        rounds += 1;
                        if rounds > fail_after {
                            // A coordinator killed before this round ran anything.
                            return Err(SweepError::UnknownScenario("stopped".into()));
                        }
                        run_pending_in_process(&r, ran, d, p)
                    },
                };
                maximize_expected(&domain, [4.0, 0.5], &settings, |b| pts.evaluate(b))
            };
        let mut ran = Vec::new();
        assert!(search(plan.clone(), &mut ran, 5).is_err());
        let first = ran.len();
        // Resume: the stored plan (with its points) and the journal; same search again.
        let stored = SweepPlan::load(&dir).unwrap();
        assert!(!stored.points.is_empty());
        let resumed = search(stored, &mut ran, usize::MAX).unwrap();
        let mut keys = ran.clone();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), ran.len(), "a job ran twice");
        assert!(ran.len() > first);
        // Uninterrupted, in-process: the same search, bit for bit.
        let mut direct = InProcessPoints::new(&r, 0, 4);
        let reference = maximize_expected(&domain, [4.0, 0.5], &settings, |b| {
            Ok::<_, ()>(direct.evaluate(b))
        })
        .unwrap();
        assert_eq!(resumed, reference);
        // plan.json reads back bit for bit: no point was added twice.
        let fin = SweepPlan::load(&dir).unwrap();
        assert_eq!(fin.points.len(), reference.points_evaluated);
        assert_eq!(ran.len(), 4 * reference.points_evaluated);
    }

    /// E of the trivial runner spec, 0.2–5 MN/m on both axes.
    fn trivial_domain() -> Rectangle {
        Rectangle {
            sx_min_mn_per_m: 0.2,
            sx_max_mn_per_m: 5.0,
            sy_min_mn_per_m: 0.2,
            sy_max_mn_per_m: 5.0,
        }
    }

    fn ridge_at(sx: f64, sy: f64) -> TrivialRealizer {
        TrivialRealizer {
            optimum: Stiffness {
                s_x_n_per_m: sx * 1e6,
                s_y_n_per_m: sy * 1e6,
            },
            ..TrivialRealizer::default()
        }
    }

    #[test]
    fn search_ends_within_the_tolerance_of_the_known_interior_optimum() {
        // The trivial ridge's E μ = g(s)·E[min_j M_j(½ + u_j)] peaks at its `optimum`.
        let r = ridge_at(1.5, 2.5);
        let domain = trivial_domain();
        let settings = StochasticSettings::for_domain(&domain);
        let mut points = InProcessPoints::new(&r, 0, 8);
        let res = maximize_expected(&domain, [4.0, 0.5], &settings, |p| {
            Ok::<_, ()>(points.evaluate(p))
        })
        .unwrap();
        assert_eq!(res.stop, StochasticStop::StepBelowTolerance, "{res:?}");
        let s = res.optimum.stiffness_mn_per_m;
        // Tolerance: no improving step ≥ min_step along the gradient, plus the bias of
        // h-wide central differences on the curved ridge: 2 × min_step per axis.
        let tol = 2.0 * settings.min_step_mn_per_m;
        assert!(
            (s[0] - 1.5).abs() < tol && (s[1] - 2.5).abs() < tol,
            "{s:?}, tol {tol}"
        );
        // M rises along the path, and every point lies in E.
        for w in res.path.windows(2) {
            assert!(w[1].estimate.mean_km > w[0].estimate.mean_km);
        }
        assert!(res.path.iter().all(|p| {
            let q = p.estimate.stiffness_mn_per_m;
            (0.2..=5.0).contains(&q[0]) && (0.2..=5.0).contains(&q[1])
        }));
        // M(s*) is the seeds' mean of the closed-form samples there.
        let mus: Vec<f64> = (0..8)
            .map(|k| r.sample(runner_stiffness(s, &[]), k).mu_km)
            .collect();
        assert_eq!(res.optimum.mean_km, stats::moments(&mus).mean);
        assert_eq!(res.optimum.n, 8);
    }

    #[test]
    fn common_random_numbers_shrink_the_gradient_standard_error() {
        // Same code, same points; only the seeds differ: common (the same 8 at every
        // point) or independent (8 fresh ones per point).
        let r = ridge_at(1.5, 2.5);
        let domain = trivial_domain();
        let s = [3.0, 1.0];
        let h = 0.1;
        let pts = stencil_points(&domain, s, h);
        let se_norm = |independent: bool| {
            let mut e = InProcessPoints::new(&r, 0, 8);
            e.independent_seeds = independent;
            let samples = e.evaluate(&pts);
            let cache = Cache {
                points: pts.iter().copied().zip(samples).collect(),
                rounds: 1,
            };
            let g = gradient_at(&cache, &domain, s, h, 2.0);
            let [a, b] = g.standard_error_km_per_mn_per_m.map(|x| x.unwrap());
            (a.hypot(b), g)
        };
        let (crn, g_crn) = se_norm(false);
        let (ind, g_ind) = se_norm(true);
        // On the trivial ridge μ_k(s) = g(s)·c_k: with common numbers the per-seed
        // difference is c_k·Δg/2h, whose spread is that of c_k times a small Δg; with
        // independent seeds it carries the whole spread of c_k·g(s) divided by 2h.
        assert!(crn * 20.0 < ind, "SE with CRN {crn}, independent {ind}");
        assert!(g_crn.significant, "{g_crn:?}");
        assert!(!g_ind.significant, "{g_ind:?}");
    }

    #[test]
    fn an_optimum_beyond_the_domain_is_found_on_its_edge() {
        // Ridge peak at s_x = 8 MN/m, outside E (s_x ≤ 5): s* sits on the edge s_x = 5.
        let r = ridge_at(8.0, 1.0);
        let domain = trivial_domain();
        let settings = StochasticSettings::for_domain(&domain);
        let mut points = InProcessPoints::new(&r, 0, 6);
        let res = maximize_expected(&domain, [2.0, 3.0], &settings, |p| {
            Ok::<_, ()>(points.evaluate(p))
        })
        .unwrap();
        let s = res.optimum.stiffness_mn_per_m;
        assert_eq!(s[0], 5.0, "{res:?}");
        assert!(
            (s[1] - 1.0).abs() < 2.0 * settings.min_step_mn_per_m,
            "{s:?}"
        );
    }

    #[test]
    fn paired_differences_skip_failed_seeds() {
        let a = [Some(10.0), None, Some(14.0), Some(9.0)];
        let b = [Some(8.0), Some(1.0), Some(10.0), None];
        let (m, se, n) = paired_difference(&a, &b, 2.0);
        assert_eq!(n, 2);
        assert_eq!(m, 1.5); // (1 + 2) / 2
        // Differences 1 and 2: deviation 1/√2, SE = 0.5.
        assert!((se - 0.5).abs() < 1e-12, "{se}");
    }

    #[test]
    fn eq23_region_holds_points_within_epsilon_and_picks_the_lowest_deviation() {
        let p = |sx: f64, m: f64, d: f64| RegionPoint {
            stiffness_mn_per_m: [sx, 1.0],
            mean_km: m,
            deviation_km: Some(d),
        };
        let c = [
            p(1.0, 100_000.0, 9_000.0),
            p(2.0, 98_500.0, 4_000.0),
            p(3.0, 97_900.0, 1_000.0),
            p(4.0, f64::NAN, 0.0),
        ];
        let r = region_eq23(&c, 0.02, "test".into()).unwrap();
        assert_eq!(r.threshold_km, 98_000.0);
        assert_eq!(r.points.len(), 2);
        assert_eq!(r.lowest_deviation.unwrap().stiffness_mn_per_m, [2.0, 1.0]);
    }

    #[test]
    fn runner_stiffness_snaps_to_a_grid_point_bit_for_bit() {
        let g = Stiffness {
            s_x_n_per_m: 5.0e6,
            s_y_n_per_m: 1.2e7,
        };
        let s = runner_stiffness([g.s_x_n_per_m * 1e-6, g.s_y_n_per_m * 1e-6], &[g]);
        assert!(same_point(s, g));
        let off = runner_stiffness([5.001, 12.0], &[g]);
        assert!(!same_point(off, g));
    }
}
