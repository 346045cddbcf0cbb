//! The wear loop: steps of ΔS until a permitted dimension is exhausted (or the distance
//! cap is reached), for any source of per-step lengths (a line, or the operation
//! process) and any model of the section wear loads (the dynamics).
//!
//! One step, in order (the pipeline of `../shared/DESIGN.md`):
//! 1. lengths l_j of the step per section kind and direction;
//! 2. wear loads w_ij of every kind with the current profiles (computed, or reused
//!    while the profiles are expected to have moved by less than `reuse_tolerance_mm`
//!    since, or for the reversed vehicle taken from the forward run of the other hand
//!    while the profiles are fore-aft symmetric, `mirror_reversed_runs`);
//! 3. W_i = Σ_j w_ij l_j per wheel (eq 8);
//! 4. Δr_i = W_i/(ρ·2π·r_i·Δy) (eq 9), smoothed (section 2.4), worn profile (eq 10);
//! 5. Sh, Sd, qR, hollow of every wheel; μ_k where a condition is crossed.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::MileageError;
use super::limits::{Condition, Dimensions, ExhaustionTracker, PermittedDimensions};
use super::line::TravelLength;
use crate::profile::{MeasureSettings, Profile, WheelMeasures};
use crate::track::section::SectionKind;
use crate::wear::smoothing::{SmoothingSettings, smooth_wear_depth, valley_curvatures_per_mm};
use crate::wear::step::{
    Orientation, StepWear, WHEEL_STEEL_DENSITY_KG_PER_M3, WheelWearLoads, fore_aft,
    radius_decrements_mm,
};

/// The section wear loads for the wear loop: the dynamics behind a small interface.
pub trait SectionWearModel {
    /// The profiles changed (once per step, before the first [`Self::wear_load`] of the
    /// step): rebuild whatever depends on them (contact tables). Vehicle wheel order.
    fn set_profiles(&mut self, wheels: &[Profile]) -> Result<(), MileageError>;

    /// The wear mass rate, mg/m, against which the following loads' early stops may
    /// take their tolerance where a kind wears less (`MileageSettings::
    /// early_stop_at_mean_rate`); 0: each run's own rate. Models that do not stop early
    /// ignore it.
    fn set_early_stop_floor(&mut self, _mg_per_m: f64) {}

    /// Wear loads per metre of a section kind seen in the direction of travel, run with
    /// the vehicle in `orientation`, returned in the vehicle's wheel order.
    fn wear_load(
        &mut self,
        kind: &SectionKind,
        orientation: Orientation,
    ) -> Result<WheelWearLoads, MileageError>;

    /// The loads of several (kind, orientation) pairs with the same profiles, in the
    /// order asked. A model may compute them concurrently; the results must not depend
    /// on whether it does.
    fn wear_loads(&mut self, keys: &[LoadKey]) -> Result<Vec<WheelWearLoads>, MileageError> {
        keys.iter()
            .map(|(kind, orientation)| self.wear_load(kind, *orientation))
            .collect()
    }
}

/// Numerical knobs and options of a wear-to-exhaustion run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MileageSettings {
    /// Wear step ΔS, km (default 1500, the paper's). Smaller steps follow the profile
    /// evolution more closely at proportionally more cost; the step-convergence test
    /// checks that 750 km changes M by < 3 %.
    pub step_km: f64,
    /// Safety cap on distance, km (default 2 000 000): a run still within every limit
    /// there ends and says so instead of returning a mileage.
    pub distance_cap_km: f64,
    /// Wheel steel density ρ, kg/m³ (default 7850, physics.md §5).
    pub density_kg_per_m3: f64,
    /// Measuring-circle radius r0 of the new wheel, mm (default 460, physics.md §2);
    /// element radius r_i = r0 + z_i (eq 9).
    pub nominal_radius_mm: f64,
    /// A section kind's wear loads are reused while the profiles, moving at the rate they
    /// moved between the kind's load before and these, have moved by less than this
    /// (along the profile normal) since they were computed, mm (default 0.1, the
    /// published value: loops hold the wear distribution fixed over ~0.1 mm of wear
    /// depth, Jendel, Wear 253 (2002) 89–99; physics.md §8). 0 recomputes every step,
    /// the naive loop. The rate before, not the move since: the move since is this
    /// load's own wear, so with 25 m samples a load on the low side of its scatter was
    /// held longer than one on the high side, which lengthened μ on an R 400 m line in
    /// 200 km steps by +2.0 ± 0.4 % (24 pairs, model revision 8; +2.5 % even at 0.05 mm,
    /// where 2 % of the loads were held); with the rate before −0.4 ± 0.5 % (model
    /// revision 9, 2026-12-21, with the built-in line's four pairs). Measured earlier
    /// (fresh runs, model revision 2): on the built-in regional line six pairs +0.26 ±
    /// 0.73 % (mean ± standard error) with half the section runs and half the time; on
    /// the paper study's realizations (seeds 1–8) −0.05 ± 2.4 % with a tenth fewer
    /// runs, since its 20× wear moves the profiles past 0.1 mm in most steps. Tests:
    /// `reusing_wear_loads_on_the_built_in_line_moves_the_mileage_by_less_than_2_percent`
    /// and its R 400 m sibling. Earlier builds defaulted to 0.02 mm (with
    /// pure Hertz ellipses the 0.1 mm lag had shortened one run by 54 %). Scenarios set
    /// it as `sweep.reuse_tolerance_mm`. Plain updates only:
    /// under `max_update_depth_mm` or `update_tolerance_mm` every update computes its
    /// loads on its own profiles (the error control's end loads are the next update's
    /// start loads), since a load held over several short updates is a coarse update
    /// again.
    pub reuse_tolerance_mm: f64,
    /// Stop a section kind's run early once its wear rate has settled to the early
    /// stop's tolerance of the larger of its own rate and the step's mean rate (the
    /// distance-weighted mean over the step's kinds of their last computed loads);
    /// default true. A kind that wears less than the mean then contributes at most
    /// tolerance × mean × its length to the step's error, so all such kinds together
    /// at most tolerance × the step's wear, and straight track stops after its
    /// shortest sample instead of running to the cap with a relative tolerance on a
    /// rate 100× below the curves'. False: every kind to its own rate. Fresh runs only
    /// (`WearModelSettings::continued_sample_m` = 0, and a kind's first run): a continued
    /// update samples its fixed distance.
    pub early_stop_at_mean_rate: bool,
    /// Take the loads of the vehicle running reversed on a kind from its forward run on
    /// the kind of the other hand, wheelsets taken end for end, while the vehicle's
    /// profiles are fore-aft symmetric (wheelset w's left and right profiles equal, bit
    /// for bit, to wheelset n − 1 − w's) and the step runs every kind as far in each
    /// direction as its mirror image in the other (a line shuttled A→B→A); default true.
    /// Then the reversed vehicle's running order meets exactly the mirror images of the
    /// forward one's contact tables, so its run on a kind is the mirror image of the
    /// forward run on the other hand (the model has no handedness: test
    /// `a_left_hand_curve_is_the_mirror_image_of_the_right_hand_one`), its irregularity a
    /// mirrored realization of the same process. Half the section runs, and the step's
    /// wear stays fore-aft symmetric, so the profiles do. False: every direction run
    /// (the naive loop).
    pub mirror_reversed_runs: bool,
    /// Largest wear depth along the profile normal that one profile update may remove
    /// from any wheel, mm (default 0: no bound, every step is one update as in the
    /// paper). Above it the step is split: that share of the step's distance is worn,
    /// the loads are recomputed on the worn profiles and the rest of the step continues
    /// from there. Published loops hold the wear distribution fixed over ≈ 0.1 mm
    /// (Jendel, Wear 253 (2002) 89–99), but here a coarse update lets flank wear run
    /// ahead of the contact geometry that should move with it: on a 40 %-R 400 m line
    /// 0.05 mm still shortened μ by ≈ 40 %, 0.01 mm matched 375 km steps (issue 4).
    pub max_update_depth_mm: f64,
    /// Most profile updates per step when `max_update_depth_mm` or
    /// `update_tolerance_mm` splits it; the last one wears the rest of the
    /// step whatever its depth or error (reported). Default 1024.
    pub max_updates_per_step: usize,
    /// Error control of the profile updates, mm along the profile normal (default 0:
    /// off). Every update's wear is worn again with the loads of the profiles it
    /// produced; half the largest difference of the two wear depths is the local
    /// error of the explicit update (the Euler–Heun pair). Above the tolerance the
    /// update is rejected and retried shorter; the next update's length follows the
    /// error seen (× 0.9·√(tol/err), within ×0.2…×2). The end loads of an accepted
    /// update are the next one's start loads, so it costs one set of section runs.
    /// Why: on tight curves the loads jump when the flange root wears into two-point
    /// contact; an update that runs past the jump keeps wearing the old contact band
    /// (issue 4).
    pub update_tolerance_mm: f64,
    /// Keep running after M is found until every condition is exhausted (μ1..μ4 all
    /// defined) or the cap is hit. Default false: stop at M (the others stay `None`).
    pub all_conditions: bool,
    /// Keep every step's profiles in the records (default false).
    pub keep_profiles: bool,
    /// Distances at which to keep the profiles for the profile field ζ(S, y), km,
    /// interpolated linearly between the steps around them (default none).
    pub snapshot_km: Vec<f64>,
    pub smoothing: SmoothingSettings,
    pub limits: PermittedDimensions,
    pub measures: MeasureSettings,
}

impl Default for MileageSettings {
    fn default() -> Self {
        Self {
            step_km: 1500.0,
            distance_cap_km: 2.0e6,
            density_kg_per_m3: WHEEL_STEEL_DENSITY_KG_PER_M3,
            nominal_radius_mm: 460.0,
            reuse_tolerance_mm: 0.1,
            early_stop_at_mean_rate: true,
            mirror_reversed_runs: true,
            max_update_depth_mm: 0.0,
            max_updates_per_step: 1024,
            update_tolerance_mm: 0.0,
            all_conditions: false,
            keep_profiles: false,
            snapshot_km: Vec::new(),
            smoothing: SmoothingSettings::default(),
            limits: PermittedDimensions::default(),
            measures: MeasureSettings::default(),
        }
    }
}

impl MileageSettings {
    pub fn check(&self) -> Result<(), MileageError> {
        let positive = [
            ("step_km", self.step_km),
            ("distance_cap_km", self.distance_cap_km),
            ("density_kg_per_m3", self.density_kg_per_m3),
            ("nominal_radius_mm", self.nominal_radius_mm),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(MileageError::Setting {
                    field,
                    value,
                    expect: "finite and > 0",
                });
            }
        }
        if !(self.max_update_depth_mm.is_finite() && self.max_update_depth_mm >= 0.0) {
            return Err(MileageError::Setting {
                field: "max_update_depth_mm",
                value: self.max_update_depth_mm,
                expect: "finite and ≥ 0 (0: no bound)",
            });
        }
        if !(self.update_tolerance_mm.is_finite() && self.update_tolerance_mm >= 0.0) {
            return Err(MileageError::Setting {
                field: "update_tolerance_mm",
                value: self.update_tolerance_mm,
                expect: "finite and ≥ 0 (0: no error control)",
            });
        }
        if self.max_updates_per_step == 0 {
            return Err(MileageError::Setting {
                field: "max_updates_per_step",
                value: 0.0,
                expect: "≥ 1",
            });
        }
        if !(self.reuse_tolerance_mm.is_finite() && self.reuse_tolerance_mm >= 0.0) {
            return Err(MileageError::Setting {
                field: "reuse_tolerance_mm",
                value: self.reuse_tolerance_mm,
                expect: "finite and ≥ 0",
            });
        }
        self.limits.check()?;
        self.smoothing.check()?;
        Ok(())
    }
}

/// What one step did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// 1 for the first step.
    pub step: usize,
    /// Distance covered at the end of the step, km.
    pub distance_km: f64,
    /// Sh, Sd, qR, hollow of every wheel (vehicle order) after the step.
    pub wheels: Vec<Dimensions>,
    /// Largest wear depth of any wheel since new, mm.
    pub max_wear_depth_mm: f64,
    /// Largest wear depth of any wheel in this step, mm.
    pub step_max_wear_depth_mm: f64,
    /// Mass removed from every wheel in the step, mg.
    pub wheel_mass_mg: Vec<f64>,
    /// Most smoothing rounds any wheel needed; whether any hit the bound.
    pub smoothing_rounds: usize,
    pub smoothing_bound_hit: bool,
    /// Section-kind wear loads computed by the model / reused from earlier steps /
    /// taken for the reversed vehicle from the forward run of the kind's mirror image
    /// (`MileageSettings::mirror_reversed_runs`).
    pub loads_computed: usize,
    pub loads_reused: usize,
    #[serde(default)]
    pub loads_mirrored: usize,
    /// Profile updates the step took (1 unless `max_update_depth_mm` or
    /// `update_tolerance_mm` split it), and whether one had to exceed that depth or
    /// tolerance (`max_updates_per_step` reached, or the error control gave up).
    #[serde(default = "one")]
    pub updates: usize,
    #[serde(default)]
    pub update_bound_hit: bool,
    /// Updates rejected by the error control (`update_tolerance_mm`) and retried
    /// shorter.
    #[serde(default)]
    pub updates_rejected: usize,
    /// Deepest wear that one profile update of the step removed from any wheel, mm
    /// along the profile normal (smoothed). What decides whether the loop has
    /// converged in its update length: see [`coarse_update_depth_mm`].
    #[serde(default)]
    pub max_update_depth_mm: f64,
    /// Every wheel's heights after the step, when `keep_profiles` is set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profiles_z_mm: Option<Vec<Vec<f64>>>,
}

fn one() -> usize {
    1
}

/// Deepest profile update (mm along the normal) that still gives μ converged in the
/// update length, for a smoothing spline of `spline_length_mm`; runs with deeper updates
/// say so ([`MileageResult::coarse_update_warning`]). Measured (issue 4):
/// - 2 mm spline: 0.05 mm updates still gave ≈ 40 % less than 0.01 mm ones on the curvy
///   R 400 m test line, and 0.1 mm 53 599 km against 72 944 km with error control at
///   0.03 mm on the paper study, so 0.05 mm. Shorter splines (and 3 mm, which was
///   still +23 % from ΔS = 1500 to 750 km) get the same bound.
/// - 4 mm spline (the default) and longer: the paper study's realizations (seeds 1–8)
///   with 375 km steps, whose updates reach 0.44–0.66 mm, land +0.3 ± 0.6 % from 0.1 mm
///   updates; 750 km steps (0.83–0.91 mm) −2.2 ± 1.7 %, 1500 km (1.3–1.8 mm)
///   −6.7 ± 2.9 %; so 0.7 mm.
pub fn coarse_update_depth_mm(spline_length_mm: f64) -> f64 {
    if spline_length_mm >= 4.0 { 0.7 } else { 0.05 }
}

/// Wheel heights at one snapshot distance (interpolated between steps).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileSnapshot {
    pub distance_km: f64,
    /// `[wheel][element]`, mm on the wheels' grid.
    pub z_mm: Vec<Vec<f64>>,
}

/// The outcome of a wear-to-exhaustion run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MileageResult {
    /// M = min_k μ_k, km; `None` when the cap ended the run first.
    pub mileage_km: Option<f64>,
    pub governing: Option<Condition>,
    /// μ_k per condition ([`Condition::ALL`] order), km; `None` if not exhausted.
    pub mu_km: [Option<f64>; 4],
    /// The wheel (vehicle index) that exhausted each condition.
    pub mu_wheel: [Option<usize>; 4],
    /// The run ended at the distance cap with every condition still permitted.
    pub capped: bool,
    /// Distance covered when the run ended, km.
    pub distance_km: f64,
    /// Dimensions of the new wheels (step 0).
    pub initial: Vec<Dimensions>,
    pub steps: Vec<StepRecord>,
    pub snapshots: Vec<ProfileSnapshot>,
    /// The wheels' grid.
    pub y0_mm: f64,
    pub dy_mm: f64,
    /// The final profiles' heights, `[wheel][element]`.
    pub final_z_mm: Vec<Vec<f64>>,
}

impl MileageResult {
    /// The distance that stands for μ in statistics: M, or the distance covered when
    /// the cap ended the run (a lower bound, flagged by `capped`).
    pub fn mileage_or_cap_km(&self) -> f64 {
        self.mileage_km.unwrap_or(self.distance_km)
    }

    /// The deepest single profile update of the run, mm along the normal, and the step
    /// it was in (1-based); `None` before the first step.
    pub fn deepest_update(&self) -> Option<(f64, usize)> {
        self.steps
            .iter()
            .map(|s| (s.max_update_depth_mm, s.step))
            .max_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// A warning for the user when an update went deeper than
    /// [`coarse_update_depth_mm`] for the run's spline: the mileage is then not
    /// converged in the update length, and the message says how to check it. None for
    /// a run with error control (`settings.update_tolerance_mm` > 0): it judges its
    /// updates by their error.
    pub fn coarse_update_warning(&self, settings: &MileageSettings) -> Option<String> {
        if settings.update_tolerance_mm > 0.0 {
            return None;
        }
        let (depth, step) = self.deepest_update()?;
        let spline = settings.smoothing.spline_length_mm;
        let bound = coarse_update_depth_mm(spline);
        (depth > bound).then(|| {
            let measured = if bound > 0.1 {
                "the paper study's 1500 km steps, 1.3-1.8 mm deep, are 6.7 % short of 0.1 mm \
                 updates, its 375 km steps within 0.3 %"
            } else {
                "2-5x short on tight curves"
            };
            format!(
                "profile updates wore up to {depth:.3} mm along the normal in one go \
                 (step {step}); above {bound} mm with a {spline} mm smoothing spline the \
                 mileage can come out short of its converged value ({measured}): check it \
                 with a shorter --step-km, --update-tolerance-mm 0.01 or \
                 --max-update-depth-mm 0.1"
            )
        })
    }
}

fn dimensions(p: &Profile, s: &MeasureSettings, wheel: usize) -> Result<Dimensions, MileageError> {
    let m = WheelMeasures::of(p, s).map_err(|e| MileageError::Measure {
        wheel,
        message: e.to_string(),
    })?;
    Ok(Dimensions {
        flange_height_mm: m.flange_height_mm,
        flange_thickness_mm: m.flange_thickness_mm,
        qr_mm: m.qr_mm,
        hollow_mm: m.hollow_mm,
    })
}

/// A section kind run in one direction: what a load is cached under.
pub type LoadKey = (SectionKind, Orientation);

struct CachedLoad {
    loads: WheelWearLoads,
    z_mm: Vec<Vec<f64>>,
    /// Distance run when the load was computed, km.
    at_km: f64,
    /// How fast the profiles moved (mm per km, [`max_moved_mm`]) between the kind's
    /// load before this one and this one; None for a kind's first load.
    earlier_rate_mm_per_km: Option<f64>,
}

impl CachedLoad {
    /// Whether the load was computed on exactly these profiles (the error control's end
    /// loads are the next update's start loads; a wheel that does not wear).
    fn computed_on(&self, profiles: &[Profile]) -> bool {
        profiles.len() == self.z_mm.len()
            && profiles
                .iter()
                .zip(&self.z_mm)
                .all(|(p, z)| p.z_mm() == z.as_slice())
    }

    /// Whether the load may stand for the profiles at `now_km`: the profiles are
    /// expected to have moved by no more than `reuse_mm` since it was computed, at the
    /// rate they moved before it. Not the move since, which this load's own wear
    /// drives: a load sampled on the low side of its scatter would then move the
    /// profiles less, be held longer and lengthen the mileage (+2.5 % on an R 400 m
    /// line, 24 pairs, with 25 m samples, even where only 2 % of the loads were held).
    fn holds_at(&self, now_km: f64, reuse_mm: f64) -> bool {
        // (Not for a kind's first load, which no independent rate judges.)
        self.earlier_rate_mm_per_km
            .is_some_and(|rate| rate * (now_km - self.at_km) <= reuse_mm)
    }
}

/// The largest normal displacement of any wheel's profile between `then` and now, mm:
/// |Δz|·cos γ with γ the profile's slope angle, since the contact geometry (and so the
/// loads) sees the surface move along its normal; on a 70° flank the radial change is
/// three times the normal one. Taken over the whole profile of every wheel: a load of
/// straight track ages with the flanges too, as the curves' flange wear reshapes the
/// tread beside it (on the curvy test line, reusing tread-only loads while only the
/// flanges moved lengthened μ by 5–14 %).
fn max_moved_mm(now: &[Profile], then: &[Vec<f64>]) -> f64 {
    let mut worst: f64 = 0.0;
    for (p, z_then) in now.iter().zip(then) {
        let z = p.z_mm();
        for i in 0..z.len() {
            worst = worst.max((z[i] - z_then[i]).abs() * cos_slope(z, i, p.dy_mm()));
        }
    }
    worst
}

/// cos γ of the profile z at element i (γ its slope angle, central difference, one-sided
/// at the ends): the share of a radial change that lies along the normal.
fn cos_slope(z: &[f64], i: usize, dy: f64) -> f64 {
    let n = z.len();
    let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
    let slope = if b > a {
        (z[b] - z[a]) / ((b - a) as f64 * dy)
    } else {
        0.0
    };
    1.0 / (1.0 + slope * slope).sqrt()
}

/// Runs wear steps from the new `wheels` (vehicle order, one grid for all) until a
/// permitted dimension is exhausted or the cap is reached. `lengths(step, start_km)`
/// gives the lengths run in step `step` (0-based) that starts at `start_km`; they should
/// add up to `settings.step_km`.
pub fn wear_to_exhaustion(
    model: &mut dyn SectionWearModel,
    wheels: &[Profile],
    settings: &MileageSettings,
    mut lengths: impl FnMut(usize, f64) -> Result<Vec<TravelLength>, MileageError>,
) -> Result<MileageResult, MileageError> {
    settings.check()?;
    let Some(first) = wheels.first() else {
        return Err(MileageError::NoWheels);
    };
    let (y0, dy, n) = (first.y0_mm(), first.dy_mm(), first.len());
    for (w, p) in wheels.iter().enumerate() {
        if p.y0_mm() != y0 || p.dy_mm() != dy || p.len() != n {
            return Err(MileageError::WheelGrids {
                wheel: w,
                y0_mm: p.y0_mm(),
                dy_mm: p.dy_mm(),
                len: p.len(),
                first_y0_mm: y0,
                first_dy_mm: dy,
                first_len: n,
            });
        }
    }
    let new_z: Vec<Vec<f64>> = wheels.iter().map(|p| p.z_mm().to_vec()).collect();
    let design: Vec<Vec<f64>> = new_z
        .iter()
        .map(|z| valley_curvatures_per_mm(z, dy))
        .collect();
    let mut current: Vec<Profile> = wheels.to_vec();
    let initial = current
        .iter()
        .enumerate()
        .map(|(w, p)| dimensions(p, &settings.measures, w))
        .collect::<Result<Vec<_>, _>>()?;
    let mut tracker = ExhaustionTracker::new(settings.limits.worst_margins_mm(&initial));
    let mut cache: BTreeMap<(SectionKind, Orientation), CachedLoad> = BTreeMap::new();
    let mut steps = Vec::new();
    let mut snapshots = Vec::new();
    let mut snap_wanted: Vec<f64> = settings.snapshot_km.clone();
    snap_wanted.sort_by(f64::total_cmp);
    let mut snap_next = 0;
    while snap_next < snap_wanted.len() && snap_wanted[snap_next] <= 0.0 {
        snapshots.push(ProfileSnapshot {
            distance_km: snap_wanted[snap_next],
            z_mm: new_z.clone(),
        });
        snap_next += 1;
    }
    let mut distance_km = 0.0;
    let mut capped = false;
    let mut step_index = 0;
    let mut bound_steps = SmoothingBoundSteps::default();
    let control = settings.update_tolerance_mm > 0.0;
    // Split updates are short so that the loads follow the wear; a load held over
    // several of them would undo that (curvy line, seed 1, bound 0.01 mm: 212 117 km
    // recomputing every load, 116 875 km reusing them within 0.02 mm). Under either
    // control only loads of the very profiles at hand are reused: the error control's
    // end loads, which are the next update's start loads.
    let reuse_mm = if control || settings.max_update_depth_mm > 0.0 {
        0.0
    } else {
        settings.reuse_tolerance_mm
    };
    let policy = LoadPolicy {
        reuse_mm,
        mean_rate_floor: settings.early_stop_at_mean_rate,
        mirror_reversed: settings.mirror_reversed_runs,
    };
    // Length of the next error-controlled update, km.
    let mut update_km = settings.step_km;
    while !done(&tracker, settings) {
        if distance_km >= settings.distance_cap_km {
            capped = tracker.mileage().is_none();
            break;
        }
        let run = lengths(step_index, distance_km)?;
        let step_start_km = distance_km;
        let at_step_start: Vec<Vec<f64>> = current.iter().map(|p| p.z_mm().to_vec()).collect();
        let mut totals = StepTotals::new(current.len());
        // Share of the step worn so far; each update wears the rest or, where that would
        // go deeper than the bound or beyond the error-controlled length, a share of it.
        let mut worn_share = 0.0;
        let mut rejected_in_a_row = 0;
        while worn_share < 1.0 {
            let rest = 1.0 - worn_share;
            let last_allowed = totals.updates + 1 >= settings.max_updates_per_step;
            // The last update allowed wears the rest of the step, controlled or not, so
            // a load that chatters between two contact states cannot stall the run.
            let controlled = control && !last_allowed && update_km < rest * settings.step_km;
            let share = if controlled {
                update_km / settings.step_km
            } else {
                rest
            };
            // Distance run at the update's start, km.
            let at_km = step_start_km + worn_share * settings.step_km;
            let UpdateLoads {
                mut step,
                fresh,
                mirrored,
            } = loads_of(model, &cache, &run, &current, share, at_km, policy)?;
            totals.computed += fresh.len();
            totals.mirrored += mirrored;
            totals.reused += run.iter().filter(|t| t.metres > 0.0).count() - fresh.len() - mirrored;
            cache.extend(fresh);
            let mut update = smooth_step(&current, &step, &design, settings)?;
            let mut share = share;
            let bound = settings.max_update_depth_mm;
            if bound > 0.0 && update.normal_depth_mm > bound {
                if !last_allowed {
                    // Wear is linear in distance at fixed loads: a share of the rest
                    // reaches the bound (smoothed again, as it is not linear; the
                    // smoothed depth can then exceed the bound by up to a third, but
                    // rescaling again chases the arc push's own depth, not the wear).
                    let f = bound / update.normal_depth_mm;
                    step.scale(f);
                    update = smooth_step(&current, &step, &design, settings)?;
                    share *= f;
                } else {
                    totals.update_bound_hit = true;
                }
            }
            if control {
                // The same update worn with the loads of the profiles it produced; they
                // enter the cache only if the update is accepted.
                let UpdateLoads {
                    step: end,
                    fresh: end_loads,
                    ..
                } = loads_of(
                    model,
                    &cache,
                    &run,
                    &update.profiles,
                    share,
                    at_km + share * settings.step_km,
                    policy,
                )?;
                totals.computed += end_loads.len();
                let err = 0.5 * depth_difference_mm(&current, &step, &end, settings);
                let tol = settings.update_tolerance_mm;
                let factor = if err > 0.0 {
                    0.9 * (tol / err).sqrt()
                } else {
                    2.0
                };
                let share_km = share * settings.step_km;
                if err > tol && !last_allowed && rejected_in_a_row < MAX_REJECTIONS {
                    update_km = share_km * factor.clamp(0.2, 0.9);
                    totals.rejected += 1;
                    rejected_in_a_row += 1;
                    continue;
                }
                if err > tol {
                    totals.update_bound_hit = true;
                }
                rejected_in_a_row = 0;
                let proposal = (share_km * factor.clamp(0.2, 2.0)).min(settings.step_km);
                // An update cut short by the end of the step says nothing about longer ones.
                if controlled || proposal < update_km {
                    update_km = proposal;
                }
                cache.extend(end_loads);
            }
            let before: Vec<Vec<f64>> = current.iter().map(|p| p.z_mm().to_vec()).collect();
            let update_start_km = step_start_km + worn_share * settings.step_km;
            worn_share = if share >= rest {
                1.0
            } else {
                worn_share + share
            };
            let update_end_km = step_start_km + worn_share * settings.step_km;
            totals.absorb(&update, &step);
            current = update.profiles;
            let dims = current
                .iter()
                .enumerate()
                .map(|(w, p)| dimensions(p, &settings.measures, w))
                .collect::<Result<Vec<_>, _>>()?;
            tracker.record(update_end_km, settings.limits.worst_margins_mm(&dims));
            while snap_next < snap_wanted.len() && snap_wanted[snap_next] <= update_end_km {
                let s = snap_wanted[snap_next];
                let t = (s - update_start_km) / (update_end_km - update_start_km);
                snapshots.push(ProfileSnapshot {
                    distance_km: s,
                    z_mm: before
                        .iter()
                        .zip(&current)
                        .map(|(a, p)| {
                            a.iter()
                                .zip(p.z_mm())
                                .map(|(x, y)| x + t * (y - x))
                                .collect()
                        })
                        .collect(),
                });
                snap_next += 1;
            }
            totals.dims = dims;
        }
        if totals.bound_hit {
            // A step only removes material: where the profile before it was already more
            // concave than this step's rail curvature allows, no redistribution of the
            // step's wear can make it compatible; the report says which case it is.
            let no_worse = totals.excess_left
                <= totals.excess_before + settings.smoothing.curvature_tolerance_per_mm;
            tracing::debug!(
                step = step_index + 1,
                excess_left_per_mm = totals.excess_left,
                excess_before_step_per_mm = totals.excess_before,
                no_worse,
                "smoothing reached its round bound without full curvature compatibility"
            );
            bound_steps.record(step_index + 1, totals.excess_left, no_worse);
        }
        if totals.update_bound_hit {
            tracing::warn!(
                step = step_index + 1,
                updates = totals.updates,
                bound_mm = settings.max_update_depth_mm,
                tolerance_mm = settings.update_tolerance_mm,
                "an update of the step went deeper than max_update_depth_mm or beyond \
                 update_tolerance_mm (max_updates_per_step reached, or the error control \
                 gave up shortening it)"
            );
        }
        distance_km = step_start_km + settings.step_km;
        step_index += 1;
        let max_depth = current
            .iter()
            .zip(&new_z)
            .flat_map(|(p, z0)| p.z_mm().iter().zip(z0).map(|(a, b)| b - a))
            .fold(0.0, f64::max);
        let step_depth = current
            .iter()
            .zip(&at_step_start)
            .flat_map(|(p, z0)| p.z_mm().iter().zip(z0).map(|(a, b)| b - a))
            .fold(0.0, f64::max);
        steps.push(StepRecord {
            step: step_index,
            distance_km,
            wheels: totals.dims,
            max_wear_depth_mm: max_depth,
            step_max_wear_depth_mm: step_depth,
            wheel_mass_mg: totals.mass_mg,
            smoothing_rounds: totals.rounds,
            smoothing_bound_hit: totals.bound_hit,
            loads_computed: totals.computed,
            loads_reused: totals.reused,
            loads_mirrored: totals.mirrored,
            updates: totals.updates,
            update_bound_hit: totals.update_bound_hit,
            updates_rejected: totals.rejected,
            max_update_depth_mm: totals.deepest_update_mm,
            profiles_z_mm: settings
                .keep_profiles
                .then(|| current.iter().map(|p| p.z_mm().to_vec()).collect()),
        });
    }
    bound_steps.report(step_index);
    let mileage = tracker.mileage();
    Ok(MileageResult {
        mileage_km: mileage.map(|(m, _)| m),
        governing: mileage.map(|(_, c)| c),
        mu_km: tracker.mu_km.map(|m| m.map(|(x, _)| x)),
        mu_wheel: tracker.mu_km.map(|m| m.map(|(_, w)| w)),
        capped,
        distance_km,
        initial,
        steps,
        snapshots,
        y0_mm: y0,
        dy_mm: dy,
        final_z_mm: current.iter().map(|p| p.z_mm().to_vec()).collect(),
    })
}

/// The steps whose smoothing hit its round bound, reported once per run: one line per
/// step filled a sweep's `workers.log` (457 lines for the 18 realizations of the main
/// job); each step's flag stays in its record (`smoothing_bound_hit`).
#[derive(Default)]
struct SmoothingBoundSteps {
    count: usize,
    first: usize,
    worst_excess_per_mm: f64,
    worse_than_before: usize,
}

impl SmoothingBoundSteps {
    fn record(&mut self, step: usize, excess_left_per_mm: f64, no_worse: bool) {
        if self.count == 0 {
            self.first = step;
        }
        self.count += 1;
        self.worst_excess_per_mm = self.worst_excess_per_mm.max(excess_left_per_mm);
        self.worse_than_before += usize::from(!no_worse);
    }

    fn report(&self, steps: usize) {
        if self.count == 0 {
            return;
        }
        tracing::warn!(
            steps_hit = self.count,
            of_steps = steps,
            first_step = self.first,
            worst_excess_per_mm = self.worst_excess_per_mm,
            worse_than_before_the_step = self.worse_than_before,
            "smoothing reached its round bound without full curvature compatibility in {} \
             of {steps} steps; {}",
            self.count,
            if self.worse_than_before == 0 {
                "each left the profile no more incompatible than it was at the same \
                 elements before its step (wear only removes material, so it cannot undo \
                 older curvature where the band spreads)"
            } else {
                "some left the profile more incompatible than before their step \
                 (raise smoothing.max_rounds, or see the steps' smoothing_bound_hit)"
            }
        );
    }
}

/// One profile update: every wheel's smoothed wear of `step` and what smoothing did.
struct Update {
    profiles: Vec<Profile>,
    /// Largest depth along the profile normal of any wheel, mm.
    normal_depth_mm: f64,
    rounds: usize,
    bound_hit: bool,
    excess_left: f64,
    excess_before: f64,
}

/// Radius decrements of eq 9 from the step's wear mass, smoothed (section 2.4) and
/// removed from every wheel (eq 10).
fn smooth_step(
    current: &[Profile],
    step: &StepWear,
    design: &[Vec<f64>],
    settings: &MileageSettings,
) -> Result<Update, MileageError> {
    let mut u = Update {
        profiles: Vec::with_capacity(current.len()),
        normal_depth_mm: 0.0,
        rounds: 0,
        bound_hit: false,
        excess_left: 0.0,
        excess_before: 0.0,
    };
    for (w, p) in current.iter().enumerate() {
        let z = p.z_mm();
        // A wheel with the same profile and wear as one before it (the two ends of a
        // fore-aft symmetric vehicle) is worn and smoothed the same: its result.
        let twin = (0..w).find(|&t| {
            current[t].z_mm() == z
                && step.mass_mg[t] == step.mass_mg[w]
                && step.max_rail_curvature_per_mm[t] == step.max_rail_curvature_per_mm[w]
        });
        if let Some(t) = twin {
            let q = u.profiles[t].clone();
            u.profiles.push(q);
            continue;
        }
        let dy = p.dy_mm();
        let radius: Vec<f64> = z.iter().map(|x| settings.nominal_radius_mm + x).collect();
        let dr = radius_decrements_mm(&step.mass_mg[w], &radius, dy, settings.density_kg_per_m3);
        let (d, report) = smooth_wear_depth(
            z,
            &dr,
            &step.max_rail_curvature_per_mm[w],
            &design[w],
            &radius,
            dy,
            &settings.smoothing,
        )
        .map_err(|e| MileageError::Smoothing {
            wheel: w,
            message: e.to_string(),
        })?;
        u.rounds = u.rounds.max(report.rounds);
        u.bound_hit |= report.round_bound_hit;
        if report.round_bound_hit {
            u.excess_left = u.excess_left.max(report.max_excess_curvature_per_mm);
            u.excess_before = u.excess_before.max(report.pre_step_excess_curvature_per_mm);
        }
        let worn: Vec<f64> = z.iter().zip(&d).map(|(a, b)| a - b).collect();
        u.normal_depth_mm = u.normal_depth_mm.max(max_normal_depth_mm(z, &d, dy));
        let q = p.with_heights(worn).map_err(|e| MileageError::Profile {
            wheel: w,
            message: e.to_string(),
        })?;
        q.validate().map_err(|e| MileageError::Profile {
            wheel: w,
            message: e.to_string(),
        })?;
        u.profiles.push(q);
    }
    Ok(u)
}

/// Which loads [`loads_of`] reuses, and the early stop's floor of the ones it computes.
#[derive(Clone, Copy)]
struct LoadPolicy {
    /// [`CachedLoad::holds_at`]'s tolerance, mm; 0: none.
    reuse_mm: f64,
    /// Stop early against the step's mean rate (`early_stop_at_mean_rate`).
    mean_rate_floor: bool,
    /// Reversed loads from mirrored forward ones where that is exact
    /// (`mirror_reversed_runs`).
    mirror_reversed: bool,
}

/// The wear of `share` of a step's lengths `run`, starting `at_km`, with the loads of
/// `profiles`: cached loads where they hold there ([`CachedLoad::holds_at`]), the
/// model's otherwise. Returns the newly computed loads for the caller to cache, each
/// with the rate the profiles moved at since the kind's load before, and how many of
/// the lengths took a mirrored forward load (`LoadPolicy::mirror_reversed`).
fn loads_of(
    model: &mut dyn SectionWearModel,
    cache: &BTreeMap<LoadKey, CachedLoad>,
    run: &[TravelLength],
    profiles: &[Profile],
    share: f64,
    at_km: f64,
    policy: LoadPolicy,
) -> Result<UpdateLoads, MileageError> {
    let LoadPolicy {
        reuse_mm,
        mean_rate_floor,
        mirror_reversed,
    } = policy;
    let Some(first) = profiles.first() else {
        return Err(MileageError::NoWheels);
    };
    let mirrored = mirror_reversed && fore_aft_symmetric(profiles) && mirror_image_lengths(run);
    // Per length of the run: its cached loads, or its place among the loads to compute,
    // and whether it takes them end for end (a reversed kind from its mirror image).
    let mut wanted: Vec<LoadKey> = Vec::new();
    let mut plan: Vec<(f64, Result<&WheelWearLoads, usize>, bool)> = Vec::new();
    for t in run.iter().filter(|t| t.metres > 0.0) {
        let end_for_end = mirrored && t.orientation == Orientation::Reversed;
        let key = if end_for_end {
            (t.kind.reversed(), Orientation::Forward)
        } else {
            (t.kind, t.orientation)
        };
        let source = match cache.get(&key) {
            Some(c)
                if c.computed_on(profiles) || (reuse_mm > 0.0 && c.holds_at(at_km, reuse_mm)) =>
            {
                Ok(&c.loads)
            }
            _ => Err(wanted.iter().position(|k| *k == key).unwrap_or_else(|| {
                wanted.push(key);
                wanted.len() - 1
            })),
        };
        plan.push((t.metres, source, end_for_end));
    }
    let computed = if wanted.is_empty() {
        Vec::new()
    } else {
        model.set_profiles(profiles)?;
        model.set_early_stop_floor(if mean_rate_floor {
            mean_cached_rate_mg_per_m(cache, run, mirrored)
        } else {
            0.0
        });
        model.wear_loads(&wanted)?
    };
    if computed.len() != wanted.len() {
        return Err(MileageError::Model(format!(
            "{} wear loads asked, {} returned",
            wanted.len(),
            computed.len()
        )));
    }
    // Summed in the run's order whichever loads were computed, so the step is the same
    // for any split between computed and reused ones.
    let mut step = StepWear::new(first.y0_mm(), first.dy_mm(), profiles.len(), first.len());
    let mirrored_lengths = plan
        .iter()
        .filter(|(_, _, end_for_end)| *end_for_end)
        .count();
    for (metres, source, end_for_end) in plan {
        let loads = match source {
            Ok(cached) => cached,
            Err(i) => &computed[i],
        };
        if end_for_end {
            step.add_end_for_end(loads, metres * share)?;
        } else {
            step.add(loads, metres * share)?;
        }
    }
    if mirrored {
        // Wheelsets w and n − 1 − w received the same terms in another order: equal
        // sums but for rounding, which would end the symmetry after one step.
        step.make_fore_aft_symmetric();
    }
    let z_mm: Vec<Vec<f64>> = profiles.iter().map(|p| p.z_mm().to_vec()).collect();
    let fresh = wanted
        .into_iter()
        .zip(computed)
        .map(|(key, loads)| {
            let earlier_rate_mm_per_km = cache
                .get(&key)
                .filter(|c| at_km > c.at_km)
                .map(|c| max_moved_mm(profiles, &c.z_mm) / (at_km - c.at_km));
            (
                key,
                CachedLoad {
                    loads,
                    z_mm: z_mm.clone(),
                    at_km,
                    earlier_rate_mm_per_km,
                },
            )
        })
        .collect();
    Ok(UpdateLoads {
        step,
        fresh,
        mirrored: mirrored_lengths,
    })
}

/// What [`loads_of`] found: the update's wear, the loads it computed (to cache), and
/// how many lengths took a mirrored forward load.
struct UpdateLoads {
    step: StepWear,
    fresh: Vec<(LoadKey, CachedLoad)>,
    mirrored: usize,
}

/// Whether wheelset w's (left, right) profiles are wheelset n − 1 − w's, bit for bit.
fn fore_aft_symmetric(profiles: &[Profile]) -> bool {
    let n = profiles.len();
    n.is_multiple_of(2)
        && (0..n).all(|v| {
            let u = fore_aft(v, n);
            let (a, b) = (&profiles[v], &profiles[u]);
            a.y0_mm() == b.y0_mm() && a.dy_mm() == b.dy_mm() && a.z_mm() == b.z_mm()
        })
}

/// Whether every kind is run as far reversed as its mirror image (the other hand) is
/// run forward, and the other way round, to the bit.
fn mirror_image_lengths(run: &[TravelLength]) -> bool {
    let metres = |kind: SectionKind, o: Orientation| -> f64 {
        run.iter()
            .filter(|t| t.kind == kind && t.orientation == o && t.metres > 0.0)
            .map(|t| t.metres)
            .sum()
    };
    run.iter().filter(|t| t.metres > 0.0).all(|t| {
        let other = match t.orientation {
            Orientation::Forward => Orientation::Reversed,
            Orientation::Reversed => Orientation::Forward,
        };
        metres(t.kind.reversed(), other) == metres(t.kind, t.orientation)
    })
}

/// Distance-weighted mean wear mass rate of the lengths `run` over the kinds that have
/// loads in `cache` (their last computed ones, whatever the profiles have moved since),
/// mg/m of vehicle travel; 0 where none has. `mirrored`: the reversed kinds take their
/// mirror images' forward loads (which carry the same total rate).
fn mean_cached_rate_mg_per_m(
    cache: &BTreeMap<LoadKey, CachedLoad>,
    run: &[TravelLength],
    mirrored: bool,
) -> f64 {
    let (mut mass, mut metres) = (0.0, 0.0);
    for t in run.iter().filter(|t| t.metres > 0.0) {
        let key = if mirrored && t.orientation == Orientation::Reversed {
            (t.kind.reversed(), Orientation::Forward)
        } else {
            (t.kind, t.orientation)
        };
        if let Some(c) = cache.get(&key) {
            let rate: f64 = c.loads.wear_mg_per_m.iter().flatten().sum();
            mass += rate * t.metres;
            metres += t.metres;
        }
    }
    if metres > 0.0 { mass / metres } else { 0.0 }
}

/// Rejections in a row after which an error-controlled update is taken anyway (and
/// reported): a load jump that no shortening resolves must not stall the run.
const MAX_REJECTIONS: usize = 12;

/// Largest difference, along the profile normal, between the wear depths that the
/// step wears `a` and `b` would remove from the profiles `current` (eq 9, unsmoothed),
/// mm.
fn depth_difference_mm(
    current: &[Profile],
    a: &StepWear,
    b: &StepWear,
    settings: &MileageSettings,
) -> f64 {
    let mut worst = 0.0f64;
    for (w, p) in current.iter().enumerate() {
        let z = p.z_mm();
        let radius: Vec<f64> = z.iter().map(|x| settings.nominal_radius_mm + x).collect();
        let diff: Vec<f64> = a.mass_mg[w]
            .iter()
            .zip(&b.mass_mg[w])
            .map(|(x, y)| y - x)
            .collect();
        let dr = radius_decrements_mm(&diff, &radius, p.dy_mm(), settings.density_kg_per_m3);
        for (i, d) in dr.iter().enumerate() {
            worst = worst.max(d.abs() * cos_slope(z, i, p.dy_mm()));
        }
    }
    worst
}

/// Largest radial decrement `d` seen along the normal of the profile `z`, mm.
fn max_normal_depth_mm(z: &[f64], d: &[f64], dy: f64) -> f64 {
    (0..z.len())
        .map(|i| d[i] * cos_slope(z, i, dy))
        .fold(0.0, f64::max)
}

/// What the updates of one step add up to.
struct StepTotals {
    mass_mg: Vec<f64>,
    rounds: usize,
    bound_hit: bool,
    excess_left: f64,
    excess_before: f64,
    computed: usize,
    reused: usize,
    mirrored: usize,
    updates: usize,
    update_bound_hit: bool,
    rejected: usize,
    deepest_update_mm: f64,
    dims: Vec<Dimensions>,
}

impl StepTotals {
    fn new(wheels: usize) -> Self {
        Self {
            mass_mg: vec![0.0; wheels],
            rounds: 0,
            bound_hit: false,
            excess_left: 0.0,
            excess_before: 0.0,
            computed: 0,
            reused: 0,
            mirrored: 0,
            updates: 0,
            update_bound_hit: false,
            rejected: 0,
            deepest_update_mm: 0.0,
            dims: Vec::new(),
        }
    }

    fn absorb(&mut self, u: &Update, step: &StepWear) {
        for (w, m) in self.mass_mg.iter_mut().enumerate() {
            *m += step.wheel_total_mg(w);
        }
        self.rounds = self.rounds.max(u.rounds);
        self.bound_hit |= u.bound_hit;
        self.excess_left = self.excess_left.max(u.excess_left);
        self.excess_before = self.excess_before.max(u.excess_before);
        self.updates += 1;
        self.deepest_update_mm = self.deepest_update_mm.max(u.normal_depth_mm);
    }
}

fn done(t: &ExhaustionTracker, s: &MileageSettings) -> bool {
    if s.all_conditions {
        t.all_exhausted()
    } else {
        t.mileage().is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mileage::line::{regional_line, step_lengths};
    use crate::track::section::CurveDirection;
    use crate::wear::step::{annulus_mass_mg, decrement_mass_mg};

    /// A stand-in for the dynamics with loads fixed in advance: a tread band on every
    /// wheel, and on curves a flange band on the outer wheel of the leading wheelset
    /// whose rate grows as 1/R. It exercises the loop, not the physics.
    struct BandModel {
        y0_mm: f64,
        n: usize,
        tread_mg_per_m: f64,
        flange_mg_per_m_at_300: f64,
        calls: usize,
    }

    fn band(y0: f64, n: usize, centre: f64, half: f64, total: f64) -> Vec<f64> {
        let w: Vec<f64> = (0..n)
            .map(|i| {
                let u = (y0 + i as f64 - centre) / half;
                if u.abs() < 1.0 { 1.0 - u * u } else { 0.0 }
            })
            .collect();
        let s: f64 = w.iter().sum();
        w.iter().map(|x| total * x / s).collect()
    }

    impl SectionWearModel for BandModel {
        fn set_profiles(&mut self, _wheels: &[Profile]) -> Result<(), MileageError> {
            Ok(())
        }
        fn wear_load(
            &mut self,
            kind: &SectionKind,
            orientation: Orientation,
        ) -> Result<WheelWearLoads, MileageError> {
            self.calls += 1;
            let tread = band(self.y0_mm, self.n, 0.0, 20.0, self.tread_mg_per_m);
            let mut wear = vec![tread; 8];
            let mut kappa = vec![vec![1.0 / 300.0; self.n]; 8];
            if let Some(r) = kind.radius_m() {
                // A right-hand curve has its outer rail on the left.
                let outer = match kind.direction() {
                    CurveDirection::Right => 0,
                    CurveDirection::Left => 1,
                };
                let f = band(
                    self.y0_mm,
                    self.n,
                    -37.5,
                    4.0,
                    self.flange_mg_per_m_at_300 * 300.0 / r,
                );
                for (a, b) in wear[outer].iter_mut().zip(&f) {
                    *a += b;
                }
                for (i, k) in kappa[outer].iter_mut().enumerate() {
                    if f[i] > 0.0 {
                        *k = 1.0 / 13.0;
                    }
                }
            }
            Ok(WheelWearLoads {
                y0_mm: self.y0_mm,
                dy_mm: 1.0,
                wear_mg_per_m: wear,
                max_rail_curvature_per_mm: kappa,
            }
            .into_vehicle_order(orientation))
        }
    }

    fn model(p: &Profile) -> BandModel {
        BandModel {
            y0_mm: p.y0_mm(),
            n: p.len(),
            tread_mg_per_m: 2.0e-3,
            flange_mg_per_m_at_300: 0.5,
            calls: 0,
        }
    }

    fn run(settings: &MileageSettings, m: &mut BandModel) -> MileageResult {
        let wheels = vec![Profile::s1002(); 8];
        let line = regional_line();
        let step = settings.step_km;
        wear_to_exhaustion(m, &wheels, settings, |_, _| Ok(step_lengths(&line, step))).unwrap()
    }

    #[test]
    fn mirrored_reversed_loads_halve_the_runs_and_keep_the_vehicle_fore_aft_symmetric() {
        // The band model's reversed load on a kind is exactly its forward load on the
        // other hand, wheelsets end for end, as the dynamics' is for fore-aft symmetric
        // profiles: taking it from there must give the same wear with half the calls.
        let p = Profile::s1002();
        let settings = MileageSettings {
            keep_profiles: true,
            reuse_tolerance_mm: 0.0,
            ..Default::default()
        };
        assert!(settings.mirror_reversed_runs);
        let (mut mirrored, mut both) = (model(&p), model(&p));
        let a = run(&settings, &mut mirrored);
        let both_ways = MileageSettings {
            mirror_reversed_runs: false,
            ..settings.clone()
        };
        let b = run(&both_ways, &mut both);
        let (ma, mb) = (a.mileage_km.unwrap(), b.mileage_km.unwrap());
        assert!((ma - mb).abs() <= 1e-9 * mb, "{ma} vs {mb}");
        assert_eq!(a.steps.len(), b.steps.len());
        // Nine kinds each way on the built-in line.
        assert_eq!(both.calls, 18 * b.steps.len());
        assert_eq!(mirrored.calls, 9 * a.steps.len());
        for s in &a.steps {
            assert_eq!(
                (s.loads_computed, s.loads_mirrored),
                (9, 9),
                "step {}",
                s.step
            );
            let z = s.profiles_z_mm.as_ref().unwrap();
            for v in 0..8 {
                assert_eq!(z[v], z[fore_aft(v, 8)], "step {} wheel {v}", s.step);
            }
        }
        assert!(b.steps.iter().all(|s| s.loads_mirrored == 0));
    }

    #[test]
    fn reversed_loads_are_not_mirrored_for_unlike_ends_or_unlike_directions() {
        let p = Profile::s1002();
        let settings = MileageSettings {
            reuse_tolerance_mm: 0.0,
            distance_cap_km: 3000.0,
            ..Default::default()
        };
        let line = regional_line();
        // The last wheelset's right wheel a little worn: the ends differ.
        let mut wheels = vec![p.clone(); 8];
        let z: Vec<f64> = p.z_mm().iter().map(|z| z - 0.01).collect();
        wheels[7] = p.with_heights(z).unwrap();
        let mut m = model(&p);
        let r = wear_to_exhaustion(&mut m, &wheels, &settings, |_, _| {
            Ok(step_lengths(&line, 1500.0))
        })
        .unwrap();
        assert_eq!(m.calls, 18 * r.steps.len());
        assert!(r.steps.iter().all(|s| s.loads_mirrored == 0));
        // Like ends, but the B→A trip a metre shorter on one kind.
        let mut m = model(&p);
        let new = vec![p.clone(); 8];
        let r = wear_to_exhaustion(&mut m, &new, &settings, |_, _| {
            let mut l = step_lengths(&line, 1500.0);
            let last = l.len() - 1;
            assert_eq!(l[last].orientation, Orientation::Reversed);
            l[last].metres -= 1.0;
            Ok(l)
        })
        .unwrap();
        assert_eq!(m.calls, 18 * r.steps.len());
        // And a step of like ends and directions mirrors them.
        let mut m = model(&p);
        let r = wear_to_exhaustion(&mut m, &new, &settings, |_, _| {
            Ok(step_lengths(&line, 1500.0))
        })
        .unwrap();
        assert_eq!(m.calls, 9 * r.steps.len());
    }

    #[test]
    fn every_step_removes_the_section_wear_mass_from_the_profile() {
        let p = Profile::s1002();
        let settings = MileageSettings {
            keep_profiles: true,
            ..Default::default()
        };
        let r = run(&settings, &mut model(&p));
        let line = regional_line();
        let lengths = step_lengths(&line, 1500.0);
        let mut m = model(&p);
        let mut prev: Vec<Vec<f64>> = vec![p.z_mm().to_vec(); 8];
        for rec in &r.steps {
            let z = rec.profiles_z_mm.as_ref().unwrap();
            for w in 0..8 {
                // Σ_j w_ij l_j from the loads directly (eq 8).
                let sections: f64 = lengths
                    .iter()
                    .map(|t| {
                        m.wear_load(&t.kind, t.orientation)
                            .unwrap()
                            .wheel_total_mg_per_m(w)
                            * t.metres
                    })
                    .sum();
                assert!((rec.wheel_mass_mg[w] - sections).abs() <= 1e-9 * sections);
                let r0: Vec<f64> = prev[w].iter().map(|x| 460.0 + x).collect();
                let r1: Vec<f64> = z[w].iter().map(|x| 460.0 + x).collect();
                let dr: Vec<f64> = r0.iter().zip(&r1).map(|(a, b)| a - b).collect();
                let annulus = annulus_mass_mg(&r0, &r1, 1.0, 7850.0);
                let linear = decrement_mass_mg(&r0, &dr, 1.0, 7850.0);
                assert!(
                    (annulus - sections).abs() <= 0.01 * sections,
                    "wheel {w}: {annulus} vs {sections}"
                );
                assert!(
                    (linear - sections).abs() <= 0.01 * sections,
                    "wheel {w}: {linear} vs {sections}"
                );
            }
            prev = z.clone();
        }
        assert!(!r.steps.is_empty());
    }

    #[test]
    fn mileage_is_interpolated_inside_the_last_step_and_flange_loads_thin_only_leading_flanges() {
        let p = Profile::s1002();
        let r = run(&MileageSettings::default(), &mut model(&p));
        let m = r.mileage_km.unwrap();
        let c = r.governing.unwrap();
        assert_eq!(r.mu_km[c.index()], Some(m));
        // Interpolated inside the last step, not a multiple of it.
        let last = r.steps.last().unwrap().distance_km;
        assert!(m > last - 1500.0 && m <= last);
        assert!((m / 1500.0).fract() > 1e-6);
        // The flange loads sit on the leading wheelsets of both directions (vehicle
        // wheelsets 0 and 3); the trailing ones (1 and 2) keep their flanges.
        let end = &r.steps.last().unwrap().wheels;
        for w in [0, 1, 6, 7] {
            assert!(
                end[w].flange_thickness_mm < r.initial[w].flange_thickness_mm - 0.1,
                "wheel {w}"
            );
        }
        // (Tread wear lowers the datum, so the trailing Sd moves a little too.)
        for (lead, trail) in [(0, 2), (1, 3), (6, 4), (7, 5)] {
            let thinning = |w: usize| r.initial[w].flange_thickness_mm - end[w].flange_thickness_mm;
            assert!(thinning(trail) < 0.2 * thinning(lead), "{lead} vs {trail}");
        }
    }

    #[test]
    fn halving_the_step_moves_the_mileage_by_less_than_3_percent() {
        let p = Profile::s1002();
        let a = run(&MileageSettings::default(), &mut model(&p));
        let b = run(
            &MileageSettings {
                step_km: 750.0,
                ..Default::default()
            },
            &mut model(&p),
        );
        let (ma, mb) = (a.mileage_km.unwrap(), b.mileage_km.unwrap());
        assert!((ma - mb).abs() < 0.03 * mb, "{ma} vs {mb}");
    }

    #[test]
    fn split_and_controlled_updates_hold_no_load_over_worn_profiles() {
        // The default reuse tolerance (0.1 mm) is wider than a 0.01 mm update: reusing
        // within it would hold loads over two updates, and under error control would
        // give the end loads of a short update the start profiles' loads (no error seen).
        let p = Profile::s1002();
        // Both directions run, so that every length of a step is a load of its own.
        let capped = MileageSettings {
            distance_cap_km: 6000.0,
            mirror_reversed_runs: false,
            ..Default::default()
        };
        assert!(capped.reuse_tolerance_mm >= 0.02);
        let kinds = step_lengths(&regional_line(), capped.step_km)
            .iter()
            .filter(|t| t.metres > 0.0)
            .count();
        // The run under `settings` and the loads the model was asked for.
        let counted = |settings: MileageSettings| {
            let mut m = model(&p);
            let r = run(&settings, &mut m);
            (r, m.calls)
        };
        let (split, calls) = counted(MileageSettings {
            max_update_depth_mm: 0.01,
            ..capped.clone()
        });
        for s in &split.steps {
            assert!(s.updates >= 2, "step {}: {} updates", s.step, s.updates);
            assert_eq!(s.loads_reused, 0, "step {}", s.step);
            assert_eq!(s.loads_computed, s.updates * kinds, "step {}", s.step);
        }
        assert_eq!(
            calls,
            split.steps.iter().map(|s| s.loads_computed).sum::<usize>()
        );
        // Error control: the end loads are computed on the worn profiles, and reused
        // only as the next update's start loads, on exactly those profiles.
        let (controlled, _) = counted(MileageSettings {
            update_tolerance_mm: 0.01,
            ..capped.clone()
        });
        for s in &controlled.steps {
            assert_eq!(
                s.loads_computed,
                (s.updates + s.updates_rejected) * kinds + { if s.step == 1 { kinds } else { 0 } },
                "step {}",
                s.step
            );
        }
        // Plain updates still reuse where a step moves the profiles less than that.
        let (plain, _) = counted(MileageSettings {
            step_km: 150.0,
            ..capped
        });
        assert!(plain.steps.iter().any(|s| s.loads_reused > 0));
    }

    #[test]
    fn a_depth_bound_splits_steps_into_updates_that_keep_the_wear_mass() {
        // The band model's loads do not depend on the profiles, so splitting a step must
        // leave every step's wear mass as it was and move μ only through the smoothing
        // of smaller increments and the finer interpolation.
        let p = Profile::s1002();
        let keep = MileageSettings {
            keep_profiles: true,
            ..Default::default()
        };
        let mut m_plain = model(&p);
        let plain = run(&keep, &mut m_plain);
        let bound = 0.1;
        let mut m_split = model(&p);
        let split = run(
            &MileageSettings {
                max_update_depth_mm: bound,
                ..keep.clone()
            },
            &mut m_split,
        );
        let mut prev = vec![p.z_mm().to_vec(); 8];
        for (a, b) in plain.steps.iter().zip(&split.steps) {
            for w in 0..8 {
                let (ma, mb) = (a.wheel_mass_mg[w], b.wheel_mass_mg[w]);
                assert!((ma - mb).abs() <= 1e-9 * ma, "step {} wheel {w}", a.step);
            }
            // At least as many updates as the step's normal depth needs at the bound.
            let z = b.profiles_z_mm.as_ref().unwrap();
            let depth = (0..8)
                .map(|w| {
                    let d: Vec<f64> = prev[w].iter().zip(&z[w]).map(|(x, y)| x - y).collect();
                    max_normal_depth_mm(&prev[w], &d, 1.0)
                })
                .fold(0.0, f64::max);
            assert!(
                b.updates as f64 >= (depth / bound).floor(),
                "step {}: {} updates for {depth} mm",
                b.step,
                b.updates
            );
            assert!(!b.update_bound_hit);
            // The deepest update is recorded; it is the bound's share of the step,
            // smoothed again (measured up to 17 % deeper than the bound here).
            assert!(
                b.max_update_depth_mm > 0.0 && b.max_update_depth_mm <= bound * 1.25,
                "step {}: {} mm",
                b.step,
                b.max_update_depth_mm
            );
            prev = z.clone();
        }
        assert!(split.steps.iter().any(|s| s.updates >= 2));
        let (deepest, _) = plain.deepest_update().unwrap();
        assert!(deepest > bound, "{deepest} mm");
        // 0.1 mm is coarse for a 2 mm spline: both runs warn, and name the deepest
        // update; the default 4 mm spline allows 0.7 mm.
        let narrow = MileageSettings {
            smoothing: SmoothingSettings {
                spline_length_mm: 2.0,
                ..keep.smoothing
            },
            ..keep.clone()
        };
        let w = split.coarse_update_warning(&narrow).unwrap();
        let (d, k) = split.deepest_update().unwrap();
        assert!(
            w.contains(&format!("{d:.3} mm")) && w.contains(&format!("step {k}")),
            "{w}"
        );
        assert!(
            w.contains("above 0.05 mm with a 2 mm smoothing spline"),
            "{w}"
        );
        assert!(plain.coarse_update_warning(&narrow).is_some());
        assert!(split.coarse_update_warning(&keep).is_none());
        // Updates within the threshold do not warn, a hair deeper do.
        for (settings, bound) in [(&narrow, 0.05), (&keep, 0.7)] {
            let mut at = split.clone();
            for s in &mut at.steps {
                s.max_update_depth_mm = bound;
            }
            assert!(at.coarse_update_warning(settings).is_none(), "{bound} mm");
            at.steps[0].max_update_depth_mm = bound * 1.01;
            let w = at
                .coarse_update_warning(settings)
                .expect("deeper than the bound");
            assert!(w.contains(&format!("above {bound} mm")), "{w}");
        }
        // An error-controlled run is judged by its error, not its depth.
        let controlled = MileageSettings {
            update_tolerance_mm: 0.01,
            ..keep.clone()
        };
        assert!(plain.coarse_update_warning(&controlled).is_none());
        assert!(m_split.calls > m_plain.calls);
        let (ma, mb) = (plain.mileage_km.unwrap(), split.mileage_km.unwrap());
        assert!((ma - mb).abs() < 0.02 * ma, "{ma} vs {mb}");
    }

    /// The band model with a load jump: once the outer flange band of wheel 0 is worn
    /// `switch_depth_mm` deep (radially, at its centre), its flange wear jumps
    /// `JUMP_MM` elements away (far enough that smoothing the new band does not reach
    /// the old one), as a contact jumps when the worn flange root gives way to
    /// two-point contact.
    struct JumpModel {
        band: BandModel,
        switch_depth_mm: f64,
        new_z_mm: Vec<f64>,
        worn_mm: f64,
    }

    const JUMP_BAND_MM: f64 = -37.5;
    const JUMP_MM: usize = 50;

    impl JumpModel {
        fn element(&self, y_mm: f64) -> usize {
            (y_mm - self.band.y0_mm).round() as usize
        }
    }

    impl SectionWearModel for JumpModel {
        fn set_profiles(&mut self, wheels: &[Profile]) -> Result<(), MileageError> {
            let i = self.element(JUMP_BAND_MM);
            self.worn_mm = self.new_z_mm[i] - wheels[0].z_mm()[i];
            Ok(())
        }
        fn wear_load(
            &mut self,
            kind: &SectionKind,
            orientation: Orientation,
        ) -> Result<WheelWearLoads, MileageError> {
            let mut loads = self.band.wear_load(kind, orientation)?;
            if self.worn_mm >= self.switch_depth_mm {
                // The flange band lies beyond y = −25 mm, the tread band inside it.
                let cut = self.element(-25.0);
                let row = &mut loads.wear_mg_per_m[0];
                let flange = row[..cut].to_vec();
                row[..cut].fill(0.0);
                let last = row.len() - 1;
                for (i, f) in flange.iter().enumerate() {
                    row[(i + JUMP_MM).min(last)] += f;
                }
            }
            Ok(loads)
        }
    }

    fn jump_run(settings: &MileageSettings) -> (f64, usize) {
        let (depth, calls, _) = jump_result(settings);
        (depth, calls)
    }

    /// The jump model's run: final depth of the old band, mm, loads asked, the result.
    fn jump_result(settings: &MileageSettings) -> (f64, usize, MileageResult) {
        let p = Profile::s1002();
        let mut m = JumpModel {
            band: model(&p),
            switch_depth_mm: 0.3,
            new_z_mm: p.z_mm().to_vec(),
            worn_mm: 0.0,
        };
        let wheels = vec![p.clone(); 8];
        let line = regional_line();
        let step = settings.step_km;
        let r = wear_to_exhaustion(&mut m, &wheels, settings, |_, _| {
            Ok(step_lengths(&line, step))
        })
        .unwrap();
        let i = m.element(JUMP_BAND_MM);
        (p.z_mm()[i] - r.final_z_mm[0][i], m.band.calls, r)
    }

    #[test]
    fn error_control_wears_the_rest_of_the_step_in_its_last_allowed_update() {
        // A tolerance this tight needs more updates per step than allowed around the
        // jump (6 rejections in its step); the cap must hold (it ran on past it: 2 004
        // updates in one step of the paper study at a cap of 1024, 9 here at 3) and
        // every step must still end at its length.
        let settings = MileageSettings {
            distance_cap_km: 30_000.0,
            update_tolerance_mm: 0.001,
            max_updates_per_step: 3,
            ..Default::default()
        };
        let (_, _, r) = jump_result(&settings);
        for (k, s) in r.steps.iter().enumerate() {
            assert!(s.updates <= 3, "step {}: {} updates", s.step, s.updates);
            let end = (k + 1) as f64 * settings.step_km;
            assert!((s.distance_km - end).abs() < 1e-9, "step {}", s.step);
        }
        assert!(
            r.steps
                .iter()
                .any(|s| s.updates == 3 && s.updates_rejected > 0)
        );
        assert!(r.steps.len() >= 10);
    }

    #[test]
    fn error_control_stops_an_update_at_a_load_jump_instead_of_running_past_it() {
        // After the jump nothing wears the old band, so its final depth is the depth at
        // which the run noticed the jump. Fixed 1500 km steps overshoot by up to a
        // step's flange wear; 1500/32 km steps of the naive loop (every load computed,
        // as error control does) are the reference; error control must find the jump
        // as well as they do for a fraction of their section runs.
        let settings = MileageSettings {
            distance_cap_km: 30_000.0,
            all_conditions: true,
            ..Default::default()
        };
        let (naive, _) = jump_run(&settings);
        let (fine, fine_calls) = jump_run(&MileageSettings {
            step_km: settings.step_km / 32.0,
            reuse_tolerance_mm: 0.0,
            ..settings.clone()
        });
        let (controlled, calls) = jump_run(&MileageSettings {
            update_tolerance_mm: 0.005,
            max_updates_per_step: 1024,
            ..settings.clone()
        });
        assert!(fine > 0.3 && fine < 0.33, "fine steps: {fine} mm");
        assert!(naive > fine + 0.05, "1500 km steps: {naive} vs {fine} mm");
        assert!(
            (controlled - fine).abs() < 0.015,
            "error control: {controlled} vs {fine} mm"
        );
        assert!(
            2 * calls < fine_calls,
            "{calls} vs {fine_calls} section loads"
        );
    }

    #[test]
    fn a_vehicle_that_does_not_wear_stops_at_the_cap_and_says_so() {
        let p = Profile::s1002();
        let mut m = model(&p);
        m.tread_mg_per_m = 0.0;
        m.flange_mg_per_m_at_300 = 0.0;
        let s = MileageSettings {
            distance_cap_km: 30_000.0,
            ..Default::default()
        };
        let r = run(&s, &mut m);
        assert!(r.capped && r.mileage_km.is_none() && r.governing.is_none());
        assert_eq!(r.distance_km, 30_000.0);
        assert_eq!(r.steps.len(), 20);
        // Unchanged profiles: the loads of step 1 are reused for all later steps, and
        // the reversed vehicle's are the forward ones of the other hand.
        let lengths = step_lengths(&regional_line(), 1500.0);
        assert_eq!(2 * m.calls, lengths.len());
        assert!(
            r.steps
                .iter()
                .all(|s| s.loads_mirrored == lengths.len() / 2)
        );
    }

    #[test]
    fn snapshots_interpolate_between_the_steps_around_them() {
        let p = Profile::s1002();
        let s = MileageSettings {
            keep_profiles: true,
            snapshot_km: vec![0.0, 2250.0],
            ..Default::default()
        };
        let r = run(&s, &mut model(&p));
        assert_eq!(r.snapshots.len(), 2);
        assert_eq!(r.snapshots[0].z_mm[0], p.z_mm());
        let z1 = r.steps[0].profiles_z_mm.as_ref().unwrap();
        let z2 = r.steps[1].profiles_z_mm.as_ref().unwrap();
        for i in 0..p.len() {
            let mid = 0.5 * (z1[1][i] + z2[1][i]);
            assert!((r.snapshots[1].z_mm[1][i] - mid).abs() < 1e-12);
        }
    }

    #[test]
    fn smoothing_bound_steps_are_summed_up_for_one_report_per_run() {
        let mut b = SmoothingBoundSteps::default();
        b.record(8, 0.02, true);
        b.record(9, 0.12, false);
        b.record(12, 0.05, true);
        assert_eq!(
            (b.count, b.first, b.worst_excess_per_mm, b.worse_than_before),
            (3, 8, 0.12, 1)
        );
    }

    #[test]
    fn a_bad_smoothing_setting_stops_the_run_before_any_step() {
        let p = Profile::s1002();
        let mut m = model(&p);
        let mut s = MileageSettings::default();
        s.smoothing.spline_length_mm = f64::NAN;
        let e = wear_to_exhaustion(&mut m, &vec![p; 8], &s, |_, _| {
            Ok(step_lengths(&regional_line(), 1500.0))
        })
        .unwrap_err();
        assert!(e.to_string().contains("spline_length_mm = NaN"), "{e}");
        assert_eq!(m.calls, 0);
    }
}
