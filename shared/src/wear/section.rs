//! The wear load of one track section (paper eq 6–7): the vehicle model of
//! [`crate::vehicle::model`] runs over the section kind; every step, each wheel's tread
//! and flange mass removal rates (wear law, eq 2–3) are spread over the profile elements
//! the contact ellipse covers (Hertz-ellipsoid slices, eq 5), and the sum divided by the
//! distance sampled gives w_ij in mg per metre travelled.
//!
//! Wheel indices are 2·wheelset + side (0 left, 1 right as seen in the direction of
//! travel), wheelset 0 leading. For the B→A direction the caller runs
//! `section.reversed()` with the tables in running order (the vehicle's last wheelset
//! first, its wheels swapped) and maps the result back with
//! [`SectionWearLoad::to_vehicle_order`].

use crate::contact::table::WheelsetContactTable;
use crate::track::irregularity::{Irregularity, IrregularityError, IrregularitySettings};
use crate::track::section::Section;
use crate::track::settings::TrackDynamics;
use crate::vehicle::model::{
    DynamicsError, DynamicsSettings, EnergyLedger, StepContacts, VehicleModel, VehicleState,
};
use crate::vehicle::params::VehicleParams;
use crate::wear::distribution::deposit;
use crate::wear::laws::{FlangeWork, TreadWork, WearLaw};
use serde::{Deserialize, Serialize};

/// Lateral grid of the wheel profiles' elements (the wheel profile's y0, Δy and count).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileGrid {
    pub y0_mm: f64,
    pub dy_mm: f64,
    pub n: usize,
}

impl ProfileGrid {
    /// The element grid of a wheel profile.
    pub fn of(profile: &crate::profile::Profile) -> Self {
        Self {
            y0_mm: profile.y0_mm(),
            dy_mm: profile.dy_mm(),
            n: profile.len(),
        }
    }
}

/// Settings of one section run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SectionRunSettings {
    /// Distance sampled for the wear load after the transient, m; default 500 m (about
    /// 3 wavelengths of the longest irregularity wave; the early stop usually ends
    /// sooner).
    pub distance_m: f64,
    /// Distance run and discarded before sampling, m; default 30 m from a steady curving
    /// state (the suspension modes decay within ~1 s), use ≥ 150 m from rest.
    pub transient_m: f64,
    /// Relative change of the total wear mass rate between two checks below which the
    /// run stops early; default 0.005. 0 disables the early stop.
    pub convergence_tolerance: f64,
    /// Wear mass rate, mg/m, below which the early stop's tolerance is taken relative
    /// to this rate instead of the run's own; default 0 (always the run's own). The
    /// mileage loop raises it to the distance-weighted mean rate of the step's section
    /// kinds (`MileageSettings::early_stop_at_mean_rate`), so that a kind that wears
    /// far less than the step's mean (straight track) stops once its error is small
    /// against the step's wear, not against its own.
    pub convergence_floor_mg_per_m: f64,
    /// Distance between convergence checks, m; default 50 m.
    pub check_interval_m: f64,
    /// Shortest sampled distance before an early stop, m; default 150 m (one long
    /// irregularity wavelength).
    pub min_distance_m: f64,
    /// Start from the solved quasi-static curving state when no start state is given;
    /// default true.
    pub steady_start: bool,
    /// The wear laws and the slice distribution are evaluated every this many steps,
    /// the mass rate held over the interval; default 8 (10 ms: 0.22 m of travel at
    /// 80 km/h, 0.44 m at 160 km/h, far below the 3 m shortest irregularity wave; a
    /// section's wear mass moves by ≤ 0.1 % against sampling every step, R 300 m to
    /// straight track). 1 evaluates every step.
    pub wear_sample_steps: usize,
    /// Keep the run's energy ledger (`SectionRun::ledger`), the model's energy-balance
    /// check; default false: its powers cost a few per cent of a run, and no result
    /// depends on them (so it is part of no scenario either).
    #[serde(skip)]
    pub energy_ledger: bool,
    pub dynamics: DynamicsSettings,
    pub irregularity: IrregularitySettings,
}

impl Default for SectionRunSettings {
    fn default() -> Self {
        Self {
            distance_m: 500.0,
            transient_m: 30.0,
            convergence_tolerance: 0.005,
            convergence_floor_mg_per_m: 0.0,
            check_interval_m: 50.0,
            min_distance_m: 150.0,
            steady_start: true,
            wear_sample_steps: 8,
            energy_ledger: false,
            dynamics: DynamicsSettings::default(),
            irregularity: IrregularitySettings::default(),
        }
    }
}

/// Per-wheel means over the sampled distance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WheelDiagnostics {
    /// Share of the distance with an active flange contact (0–1).
    pub flange_contact_share: f64,
    /// Mean frictional power of the tread creep forces, W.
    pub tread_power_w: f64,
    /// Mean frictional power at the flange, W.
    pub flange_power_w: f64,
    /// Total wear mass rate (tread + flange), mg per metre travelled.
    pub wear_mg_per_m: f64,
    /// The flange's part of `wear_mg_per_m`, mg per metre travelled.
    pub flange_wear_mg_per_m: f64,
}

/// Per-wheelset means over the sampled distance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WheelsetDiagnostics {
    /// Mean lateral displacement relative to the track centre line, mm (positive right).
    pub lateral_mm: f64,
    /// Mean yaw angle relative to the radial direction, mrad (positive front to the
    /// right).
    pub angle_of_attack_mrad: f64,
    pub left: WheelDiagnostics,
    pub right: WheelDiagnostics,
}

/// The wear load of one section kind (agreed interface).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SectionWearLoad {
    pub y0_mm: f64,
    pub dy_mm: f64,
    /// w_ij, mg per metre travelled, [wheel index][element].
    pub wear_mg_per_m: Vec<Vec<f64>>,
    /// Tightest (largest convex) rail curvature contacted per element, 1/mm.
    pub max_rail_curvature_per_mm: Vec<Vec<f64>>,
    pub wheelsets: Vec<WheelsetDiagnostics>,
}

/// The vehicle's wheel index of wheel `run_index` of a run (wheelset 0 leading in the
/// run) when the vehicle runs reversed (its last wheelset leads and its left wheels are
/// on the right of the direction of travel).
pub fn vehicle_wheel_index(run_index: usize, reversed: bool) -> usize {
    if reversed {
        let (w, side) = (run_index / 2, run_index % 2);
        2 * (3 - w) + (1 - side)
    } else {
        run_index
    }
}

impl SectionWearLoad {
    /// Sum of all wheels' wear mass rates, mg per metre.
    pub fn total_mg_per_m(&self) -> f64 {
        self.wear_mg_per_m.iter().flatten().sum()
    }

    /// Wear mass rate of one wheel, mg per metre.
    pub fn wheel_mg_per_m(&self, wheel: usize) -> f64 {
        self.wear_mg_per_m[wheel].iter().sum()
    }

    /// Maps a run of the reversed vehicle to the vehicle's own wheel numbering
    /// (identity when `reversed` is false).
    pub fn to_vehicle_order(self, reversed: bool) -> Self {
        if !reversed {
            return self;
        }
        let mut wear = self.wear_mg_per_m.clone();
        let mut curv = self.max_rail_curvature_per_mm.clone();
        for i in 0..8 {
            let j = vehicle_wheel_index(i, true);
            wear[j] = self.wear_mg_per_m[i].clone();
            curv[j] = self.max_rail_curvature_per_mm[i].clone();
        }
        let wheelsets = self
            .wheelsets
            .iter()
            .rev()
            .map(|d| WheelsetDiagnostics {
                lateral_mm: -d.lateral_mm,
                angle_of_attack_mrad: -d.angle_of_attack_mrad,
                left: d.right,
                right: d.left,
            })
            .collect();
        Self {
            y0_mm: self.y0_mm,
            dy_mm: self.dy_mm,
            wear_mg_per_m: wear,
            max_rail_curvature_per_mm: curv,
            wheelsets,
        }
    }
}

/// Everything one section run needs.
pub struct SectionInput<'a> {
    pub section: &'a Section,
    /// Contact tables of the four wheelsets in running order (0 leading).
    pub tables: [&'a WheelsetContactTable; 4],
    pub vehicle: &'a VehicleParams,
    pub track: &'a TrackDynamics,
    pub wear_law: &'a dyn WearLaw,
    /// Shear modulus of the wheel/rail steel, Pa.
    pub shear_modulus_pa: f64,
    pub grid: ProfileGrid,
    /// Constant torque on every wheelset, N·m (negative: rolling resistance and journal
    /// friction, or braking).
    pub torque_nm: f64,
    /// Seed of the track irregularity.
    pub seed: u64,
}

/// Result of one section run: the wear load and what a caller needs to continue.
#[derive(Clone, Debug, PartialEq)]
pub struct SectionRun {
    pub load: SectionWearLoad,
    /// State at the end: a start for the next run of the same kind.
    pub end_state: VehicleState,
    /// Distance sampled for the wear load (after the transient), m.
    pub sampled_m: f64,
    /// Work done over the sampled distance (energy balance); all zero unless
    /// `SectionRunSettings::energy_ledger` is set.
    pub ledger: EnergyLedger,
    /// Mechanical energy at the start and end of the sampled distance, J; with the
    /// ledger only (evaluating it reads the contacts once more at each end, which a
    /// production run has no use for).
    pub energy_start_j: Option<f64>,
    pub energy_end_j: Option<f64>,
    /// Track position of the vehicle's centre at the end, m (the rearmost wheelset is
    /// half the wheelbase and half the bogie spacing behind it): where a continued run of
    /// the same kind picks up ([`Continuation`]).
    pub end_s_m: f64,
}

/// Where a continued run of a section kind picks up: the previous run's end state and
/// its track position on the kind's irregularity.
#[derive(Clone, Debug, PartialEq)]
pub struct Continuation {
    pub state: VehicleState,
    /// Track position of the vehicle's centre, m ([`SectionRun::end_s_m`]).
    pub s_m: f64,
}

/// Why a section run failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SectionError {
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    #[error(transparent)]
    Irregularity(#[from] IrregularityError),
    #[error("section run setting {field} must be positive and finite, got {value}")]
    BadSetting { field: &'static str, value: f64 },
    #[error("section run setting {field} must be zero or positive and finite, got {value}")]
    NegativeSetting { field: &'static str, value: f64 },
    #[error("profile grid must have n > 0 and dy_mm > 0, got n = {n}, dy_mm = {dy_mm}")]
    BadGrid { n: usize, dy_mm: f64 },
    /// A contact table's sample that the run read could not be solved.
    #[error("contact table: {0}")]
    Contact(String),
}

/// Runs one section and returns its wear load with the end state. `start` continues
/// from a previous run's end state (same kind); without it the run starts from the solved
/// steady curving state (or from rest if `settings.steady_start` is false).
pub fn run_section(
    input: &SectionInput<'_>,
    settings: &SectionRunSettings,
    start: Option<&VehicleState>,
) -> Result<SectionRun, SectionError> {
    check_settings(input, settings)?;
    let stretch_m = settings.transient_m + settings.distance_m;
    let s0 = rear_offset_m(input);
    run_on_stretch(
        input,
        settings,
        stretch_m,
        start,
        s0,
        (settings.transient_m, None),
    )
}

/// How a continued run begins: `distance_m` unsampled on the new contact tables, at the
/// time step `time_step_s` (it needs the integration's stability, not its accuracy:
/// nothing of it is sampled).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeadIn {
    pub distance_m: f64,
    pub time_step_s: f64,
}

/// Runs one section on a stretch of `track_m` metres of the kind's irregularity,
/// continuing `from` a previous run (same kind: its end state and track position) where
/// the stretch has room for this run, else starting at its beginning as [`run_section`]
/// does. A continued run first runs its `lead_in` unsampled, on the new contact tables,
/// then samples. Consecutive continued runs sample consecutive pieces of one
/// irregularity realization, so their loads average over the whole stretch.
pub fn run_section_on_track(
    input: &SectionInput<'_>,
    settings: &SectionRunSettings,
    from: Option<&Continuation>,
    track_m: f64,
    lead_in: LeadIn,
) -> Result<SectionRun, SectionError> {
    let lead_in_m = lead_in.distance_m;
    if !(track_m.is_finite() && track_m > settings.transient_m + settings.distance_m) {
        return Err(SectionError::BadSetting {
            field: "continued_track_m",
            value: track_m,
        });
    }
    if !(lead_in_m.is_finite() && lead_in_m >= 0.0) {
        return Err(SectionError::BadSetting {
            field: "continued_lead_in_m",
            value: lead_in_m,
        });
    }
    let dt = lead_in.time_step_s;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(SectionError::BadSetting {
            field: "continued_lead_in_time_step_s",
            value: dt,
        });
    }
    check_settings(input, settings)?;
    let s0 = rear_offset_m(input);
    match from {
        Some(c) if c.s_m + lead_in_m + settings.distance_m <= track_m + s0 => {
            let lead = (lead_in_m, Some(dt));
            run_on_stretch(input, settings, track_m, Some(&c.state), c.s_m, lead)
        }
        _ => run_on_stretch(
            input,
            settings,
            track_m,
            None,
            s0,
            (settings.transient_m, None),
        ),
    }
}

/// Distance from the rearmost wheelset to the vehicle's centre, m: the centre's track
/// position when the rearmost wheelset is at s = 0 of the irregularity.
fn rear_offset_m(input: &SectionInput<'_>) -> f64 {
    input.vehicle.semi_bogie_spacing_m + input.vehicle.semi_wheelbase_m
}

/// Track a run may read beyond its last centre position and front wheelset, m.
const READ_MARGIN_M: f64 = 10.0;

/// One run on an irregularity stretch of `stretch_m` (plus the vehicle's length), from
/// `start` (else the steady curving state, or rest) with the vehicle's centre at
/// `s_start_m`, discarding the first `transient_m` (run at the time step given with it,
/// else the dynamics' own).
fn run_on_stretch(
    input: &SectionInput<'_>,
    settings: &SectionRunSettings,
    stretch_m: f64,
    start: Option<&VehicleState>,
    s_start_m: f64,
    (transient_m, transient_dt_s): (f64, Option<f64>),
) -> Result<SectionRun, SectionError> {
    let s0 = rear_offset_m(input);
    // The front wheelset reads the track s0 ahead of the centre; the margin covers the
    // run's rounding to whole steps and sample intervals (a few time steps).
    let reach_m = s_start_m + transient_m + settings.distance_m + s0 + READ_MARGIN_M;
    let irr = Irregularity::cached_to(
        input.seed,
        stretch_m + 2.0 * s0 + 1.0,
        reach_m,
        &settings.irregularity,
    )?;
    let mut model = model_of(input, &irr, settings)?;
    // In the fastest clone the processor executes ([`crate::cpu`]).
    let run = crate::cpu::fastest(
        #[inline(always)]
        || {
            let transient = (transient_m, transient_dt_s);
            if settings.energy_ledger {
                integrate::<true>(&mut model, start, input, settings, s_start_m, transient)
            } else {
                integrate::<false>(&mut model, start, input, settings, s_start_m, transient)
            }
        },
    );
    // A sample that could not be solved reads as NaN, so a run that read one has
    // diverged; its table says why (a run that did not read it keeps its result).
    run.map_err(|e| match input.tables.iter().find_map(|t| t.failure()) {
        Some(why) => SectionError::Contact(why),
        None => e,
    })
}

fn model_of<'a>(
    input: &SectionInput<'a>,
    irr: &'a Irregularity,
    settings: &'a SectionRunSettings,
) -> Result<VehicleModel<'a>, SectionError> {
    Ok(VehicleModel::new(
        input.vehicle,
        input.track,
        input.section,
        input.tables,
        irr,
        input.torque_nm,
        input.shear_modulus_pa,
        &settings.dynamics,
    )?)
}

fn check_settings(
    input: &SectionInput<'_>,
    settings: &SectionRunSettings,
) -> Result<(), SectionError> {
    for (field, value) in [
        ("distance_m", settings.distance_m),
        ("check_interval_m", settings.check_interval_m),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(SectionError::BadSetting { field, value });
        }
    }
    for (field, value) in [
        ("transient_m", settings.transient_m),
        (
            "convergence_floor_mg_per_m",
            settings.convergence_floor_mg_per_m,
        ),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(SectionError::NegativeSetting { field, value });
        }
    }
    let g = input.grid;
    if g.n == 0 || !(g.dy_mm.is_finite() && g.dy_mm > 0.0) {
        return Err(SectionError::BadGrid {
            n: g.n,
            dy_mm: g.dy_mm,
        });
    }
    Ok(())
}

/// The time integration of a run: steady solve, transient, sampling.
#[inline(always)] // into the processor-specific clones
fn integrate<const LEDGER: bool>(
    model: &mut VehicleModel<'_>,
    start: Option<&VehicleState>,
    input: &SectionInput<'_>,
    settings: &SectionRunSettings,
    s0: f64,
    (transient_m, transient_dt_s): (f64, Option<f64>),
) -> Result<SectionRun, SectionError> {
    let mut st = match start {
        Some(s) => s.clone(),
        None if settings.steady_start => model.steady_state(None)?,
        None => VehicleState::default(),
    };
    let st = &mut st;
    let g = input.grid;
    let dt = model.time_step_s();
    let vel = model.speed_m_per_s();
    let ds = vel * dt;
    let mut out = StepContacts::default();
    let mut s = s0;
    let transient_dt = transient_dt_s.unwrap_or(dt);
    model.set_time_step_s(transient_dt);
    let ds_transient = vel * transient_dt;
    let transient_steps = (transient_m / ds_transient).ceil() as usize;
    for _ in 0..transient_steps {
        model.step_with::<false, LEDGER>(st, s, &mut out);
        s += ds_transient;
    }
    model.set_time_step_s(dt);
    if !st.q.iter().chain(st.v.iter()).all(|x| x.is_finite()) {
        return Err(DynamicsError::Diverged(s - s0).into());
    }
    let energy_start_j = LEDGER.then(|| model.energy_of(st, s));
    model.reset_ledger();

    let mut wear = vec![vec![0.0; g.n]; 8];
    let mut curv = vec![vec![0.0f64; g.n]; 8];
    let mut flange_steps = [0usize; 8];
    let mut flange_mass = [0.0; 8];
    let mut tread_energy = [0.0; 8];
    let mut flange_energy = [0.0; 8];
    let mut lateral = [0.0; 4];
    let mut yaw = [0.0; 4];
    let max_steps = (settings.distance_m / ds).ceil() as usize;
    let check_steps = ((settings.check_interval_m / ds).ceil() as usize).max(1);
    let min_steps = (settings.min_distance_m / ds).ceil() as usize;
    let mut last_total = f64::NAN;
    let sample_every = settings.wear_sample_steps.max(1);
    let ds_sample = ds * sample_every as f64;
    // Whole sample intervals only, so every sample carries the same distance.
    let max_steps = max_steps.div_ceil(sample_every) * sample_every;
    let check_steps = check_steps.div_ceil(sample_every) * sample_every;
    let mut steps = 0;
    while steps < max_steps {
        // The wear laws read the contacts at the sampled steps only.
        let sampled = steps % sample_every == 0;
        if sampled {
            model.step_with::<true, LEDGER>(st, s, &mut out);
        } else {
            model.step_with::<false, LEDGER>(st, s, &mut out);
        }
        s += ds;
        steps += 1;
        for w in 0..4 {
            lateral[w] += out.shift_m[w];
            yaw[w] += out.yaw_rad[w];
        }
        for i in 0..8 {
            let t = &out.tread[i];
            tread_energy[i] += t.power_w * dt;
            let f = &out.flange[i];
            if f.active {
                flange_steps[i] += 1;
                flange_energy[i] += f.power_w * dt;
            }
            if !sampled {
                continue;
            }
            let rate = input.wear_law.tread_mg_per_m(&TreadWork {
                fx_n: t.fx_n,
                fy_n: t.fy_n,
                xi: t.xi,
                eta: t.eta,
                normal_n: t.normal_n,
                a_m: t.a_m,
                b_m: t.b_m,
            });
            let hw_mm = t.b_m * 1e3 * t.contact.contact_angle_rad.cos().abs();
            let centre_mm = t.contact.wheel_y_mm + t.contact.band_offset_mm;
            deposit(
                &mut wear[i],
                g.y0_mm,
                g.dy_mm,
                centre_mm,
                hw_mm,
                rate * ds_sample,
            );
            mark_curvature(
                &mut curv[i],
                g,
                centre_mm,
                hw_mm,
                t.contact.rail_curvature_per_mm,
            );
            if f.active {
                let rate = input.wear_law.flange_mg_per_m(&FlangeWork {
                    friction_n: f.friction_n,
                    sliding_speed_m_per_s: f.sliding_m_per_s,
                    speed_m_per_s: vel,
                    normal_n: f.normal_n,
                    a_m: f.a_m,
                    b_m: f.b_m,
                });
                flange_mass[i] += rate * ds_sample;
                let hw_mm = f.b_m * 1e3 * f.contact.contact_angle_rad.cos().abs();
                let centre_mm = f.contact.wheel_y_mm + f.contact.band_offset_mm;
                deposit(
                    &mut wear[i],
                    g.y0_mm,
                    g.dy_mm,
                    centre_mm,
                    hw_mm,
                    rate * ds_sample,
                );
                mark_curvature(
                    &mut curv[i],
                    g,
                    centre_mm,
                    hw_mm,
                    f.contact.rail_curvature_per_mm,
                );
            }
        }
        if steps % check_steps == 0 {
            if !st.q.iter().chain(st.v.iter()).all(|x| x.is_finite()) {
                return Err(DynamicsError::Diverged(s - s0).into());
            }
            let total: f64 = wear.iter().flatten().sum::<f64>() / (steps as f64 * ds);
            if settings.convergence_tolerance > 0.0
                && steps >= min_steps
                && (total - last_total).abs()
                    <= settings.convergence_tolerance
                        * total.abs().max(settings.convergence_floor_mg_per_m)
            {
                break;
            }
            last_total = total;
        }
    }
    if !st.q.iter().chain(st.v.iter()).all(|x| x.is_finite()) {
        return Err(DynamicsError::Diverged(s - s0).into());
    }
    let sampled_m = steps as f64 * ds;
    let time_s = steps as f64 * dt;
    for row in &mut wear {
        for x in row.iter_mut() {
            *x /= sampled_m;
        }
    }
    let wheel = |i: usize| WheelDiagnostics {
        flange_contact_share: flange_steps[i] as f64 / steps as f64,
        tread_power_w: tread_energy[i] / time_s,
        flange_power_w: flange_energy[i] / time_s,
        wear_mg_per_m: wear[i].iter().sum(),
        flange_wear_mg_per_m: flange_mass[i] / sampled_m,
    };
    let wheelsets = (0..4)
        .map(|w| WheelsetDiagnostics {
            lateral_mm: lateral[w] / steps as f64 * 1e3,
            angle_of_attack_mrad: yaw[w] / steps as f64 * 1e3,
            left: wheel(2 * w),
            right: wheel(2 * w + 1),
        })
        .collect();
    let ledger = model.ledger();
    let energy_end_j = LEDGER.then(|| model.energy_of(st, s));
    Ok(SectionRun {
        load: SectionWearLoad {
            y0_mm: g.y0_mm,
            dy_mm: g.dy_mm,
            wear_mg_per_m: wear,
            max_rail_curvature_per_mm: curv,
            wheelsets,
        },
        end_state: st.clone(),
        sampled_m,
        ledger,
        energy_start_j,
        energy_end_j,
        end_s_m: s,
    })
}

/// Keeps, per element the contact band covers, the tightest rail curvature contacted.
#[inline(always)] // into the processor-specific clones of a section run
fn mark_curvature(curv: &mut [f64], g: ProfileGrid, centre_mm: f64, half_width_mm: f64, k: f64) {
    let lo = ((centre_mm - half_width_mm - g.y0_mm) / g.dy_mm + 0.5)
        .floor()
        .max(0.0) as usize;
    let hi = ((centre_mm + half_width_mm - g.y0_mm) / g.dy_mm + 0.5).floor();
    if hi < 0.0 {
        return;
    }
    let hi = (hi as usize).min(g.n - 1);
    for c in curv.iter_mut().take(hi + 1).skip(lo) {
        if k > *c {
            *c = k;
        }
    }
}

/// The wear load of one section (convenience around [`run_section`]).
pub fn section_wear_load(
    input: &SectionInput<'_>,
    settings: &SectionRunSettings,
) -> Result<SectionWearLoad, SectionError> {
    Ok(run_section(input, settings, None)?.load)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::table::WheelsetContactTable;
    use crate::track::irregularity::IrregularityLevel;
    use crate::track::section::CurveDirection;
    use crate::vehicle::model::{fixtures::coned_table, wheelset_dof};
    use crate::wear::laws::EnergyLaw;

    fn curve(radius_m: Option<f64>, speed_kmh: f64, cant_mm: f64) -> Section {
        Section {
            length_m: 500.0,
            radius_m,
            direction: CurveDirection::Right,
            cant_mm,
            speed_kmh,
        }
    }

    /// Speed at which `cant_mm` balances the centrifugal force in a curve of `r_m`, km/h.
    fn balanced_speed_kmh(r_m: f64, cant_mm: f64) -> f64 {
        (9.81 * cant_mm * 1e-3 / 1.5 * r_m).sqrt() * 3.6
    }

    /// Equivalent conicity of the test wheelset.
    const CONE: f64 = 0.15;

    #[allow(dead_code)]
    fn coned() -> WheelsetContactTable {
        coned_table(CONE)
    }

    /// New S1002 wheels on UIC60 rails (1:40, 1435 mm gauge), built once.
    fn table() -> WheelsetContactTable {
        static T: std::sync::OnceLock<WheelsetContactTable> = std::sync::OnceLock::new();
        T.get_or_init(|| {
            let w = crate::profile::Profile::s1002();
            let r = crate::profile::Profile::uic60();
            crate::contact::geometry::build_table(
                &w,
                &w,
                &r,
                &crate::contact::geometry::TrackGeometry::default(),
                &crate::contact::hertz::Material::default(),
                &crate::contact::geometry::TableSettings::default(),
            )
            .unwrap()
        })
        .clone()
    }

    /// The input of a test run: the default track dynamics, energy wear law and S1002
    /// element grid.
    fn input_of<'a>(
        section: &'a Section,
        table: &'a WheelsetContactTable,
        vehicle: &'a VehicleParams,
        seed: u64,
    ) -> SectionInput<'a> {
        static TRACK: std::sync::LazyLock<TrackDynamics> =
            std::sync::LazyLock::new(TrackDynamics::default);
        static LAW: std::sync::LazyLock<EnergyLaw> = std::sync::LazyLock::new(EnergyLaw::default);
        SectionInput {
            section,
            tables: [table; 4],
            vehicle,
            track: &TRACK,
            wear_law: &*LAW,
            shear_modulus_pa: 80.8e9,
            grid: ProfileGrid::of(&crate::profile::Profile::s1002()),
            torque_nm: -300.0,
            seed,
        }
    }

    fn run(
        table: &WheelsetContactTable,
        section: &Section,
        settings: &SectionRunSettings,
        vehicle: &VehicleParams,
        start: Option<&VehicleState>,
    ) -> SectionRun {
        run_section(&input_of(section, table, vehicle, 1), settings, start).unwrap()
    }

    fn perfect() -> SectionRunSettings {
        let mut s = SectionRunSettings::default();
        s.irregularity.level = IrregularityLevel::None;
        s
    }

    fn fixed_distance(distance_m: f64) -> SectionRunSettings {
        SectionRunSettings {
            distance_m,
            convergence_tolerance: 0.0,
            ..Default::default()
        }
    }

    #[test]
    fn a_rate_floor_above_its_own_rate_stops_a_straight_run_after_its_shortest_sample() {
        // Straight track with irregularity wears ≈ 150× less than a curve, and its rate
        // settles slowly: against its own rate it runs past the shortest sample.
        let t = table();
        let v = VehicleParams::default();
        let sec = curve(None, 120.0, 0.0);
        let own = run(&t, &sec, &SectionRunSettings::default(), &v, None);
        let rate = own.load.total_mg_per_m();
        let floored = SectionRunSettings {
            convergence_floor_mg_per_m: 100.0 * rate,
            ..Default::default()
        };
        let short = run(&t, &sec, &floored, &v, None);
        let min = floored.min_distance_m;
        let check = floored.check_interval_m;
        assert!(own.sampled_m > min + check, "own rate: {} m", own.sampled_m);
        assert!(
            short.sampled_m >= min && short.sampled_m < min + check,
            "floored: {} m",
            short.sampled_m
        );
        // A floor below the run's own rate changes nothing.
        let low = SectionRunSettings {
            convergence_floor_mg_per_m: 0.5 * rate,
            ..Default::default()
        };
        assert_eq!(run(&t, &sec, &low, &v, None), own);
        let bad = SectionRunSettings {
            convergence_floor_mg_per_m: -1.0,
            ..Default::default()
        };
        let err = run_section(&input_of(&sec, &t, &v, 1), &bad, None).unwrap_err();
        assert!(
            err.to_string().contains("convergence_floor_mg_per_m")
                && err.to_string().contains("-1"),
            "{err}"
        );
    }

    #[test]
    fn two_continued_runs_wear_what_one_run_of_both_lengths_wears() {
        // R 600 m at 72 km/h: 0.025 m per 1.25 ms step, so 100 m is 4000 steps, a whole
        // number of wear samples. The block Jacobians are made afresh every step, so
        // that a new model for the second half starts from nothing the first half had:
        // then the halves' wear, weighted by their distances, is the whole run's wear
        // up to rounding (a continuation that restarted the irregularity or dropped the
        // state would differ by per cent).
        let t = table();
        let section = Section {
            length_m: 500.0,
            radius_m: Some(600.0),
            direction: CurveDirection::Right,
            cant_mm: 60.0,
            speed_kmh: 72.0,
        };
        let vehicle = VehicleParams::default();
        let input = input_of(&section, &t, &vehicle, 3);
        let mut settings = fixed_distance(200.0);
        settings.dynamics.jacobian_refresh_s = 0.0;
        let lead = |distance_m: f64| LeadIn {
            distance_m,
            time_step_s: settings.dynamics.time_step_s,
        };
        let whole = run_section_on_track(&input, &settings, None, 1000.0, lead(0.0)).unwrap();
        settings.distance_m = 100.0;
        let first = run_section_on_track(&input, &settings, None, 1000.0, lead(0.0)).unwrap();
        let from = Continuation {
            state: first.end_state.clone(),
            s_m: first.end_s_m,
        };
        let second =
            run_section_on_track(&input, &settings, Some(&from), 1000.0, lead(0.0)).unwrap();
        assert_eq!(first.sampled_m + second.sampled_m, whole.sampled_m);
        assert_eq!(second.end_s_m, whole.end_s_m);
        let mut diff = 0.0;
        let mut total = 0.0;
        for w in 0..8 {
            for k in 0..whole.load.wear_mg_per_m[w].len() {
                let halves = first.load.wear_mg_per_m[w][k] * first.sampled_m
                    + second.load.wear_mg_per_m[w][k] * second.sampled_m;
                let one = whole.load.wear_mg_per_m[w][k] * whole.sampled_m;
                diff += (halves - one).abs();
                total += one;
            }
        }
        assert!(total > 0.0);
        assert!(diff <= 1e-9 * total, "relative difference {}", diff / total);
        // The halves sample different track: their loads differ.
        assert_ne!(first.load.wear_mg_per_m, second.load.wear_mg_per_m);
        // Where the stretch has no room left, the run starts afresh at its beginning.
        let late = Continuation {
            state: second.end_state.clone(),
            s_m: 950.0,
        };
        let again =
            run_section_on_track(&input, &settings, Some(&late), 1000.0, lead(0.0)).unwrap();
        assert_eq!(again, first);
        // A stretch too short for the run is a settings error naming the field.
        let short = run_section_on_track(&input, &settings, None, 120.0, lead(0.0)).unwrap_err();
        assert!(short.to_string().contains("continued_track_m"), "{short}");
        // A lead-in runs unsampled first: the run with 100 m of it samples what the second
        // of two plain continued runs samples (a new model for each run, as above), and
        // ends where that one ends.
        let led =
            run_section_on_track(&input, &settings, Some(&from), 1000.0, lead(100.0)).unwrap();
        let after = Continuation {
            state: second.end_state.clone(),
            s_m: second.end_s_m,
        };
        let third =
            run_section_on_track(&input, &settings, Some(&after), 1000.0, lead(0.0)).unwrap();
        assert_eq!(led.sampled_m, third.sampled_m);
        assert_eq!(led.end_s_m, third.end_s_m);
        let (mut diff, mut total) = (0.0, 0.0);
        for (a, b) in led.load.wear_mg_per_m.iter().zip(&third.load.wear_mg_per_m) {
            for (x, y) in a.iter().zip(b) {
                diff += (x - y).abs();
                total += y;
            }
        }
        assert!(total > 0.0);
        assert!(diff <= 1e-9 * total, "relative difference {}", diff / total);
        for bad in [-1.0, f64::NAN] {
            let e = run_section_on_track(&input, &settings, Some(&from), 1000.0, lead(bad));
            let e = e.unwrap_err().to_string();
            assert!(e.contains("continued_lead_in_m"), "{e}");
        }
        // The default 5 m lead-in on four times the step (`WearModelSettings::
        // continued_lead_in_time_step_s`) ends where the fine one ends, and the 100 m it
        // samples after it wear as after the fine one: the coarse steps damp the
        // high-frequency part of the motion, which the sample's first metres restore.
        // Measured +0.004 % here; the bound is the scatter of a rounding-level change
        // on a flanging curve (≤ 0.3 %, `model`'s docs).
        let fine = run_section_on_track(&input, &settings, Some(&from), 1000.0, lead(5.0));
        let fine = fine.unwrap();
        let coarse = LeadIn {
            time_step_s: 4.0 * settings.dynamics.time_step_s,
            ..lead(5.0)
        };
        let led_coarse = run_section_on_track(&input, &settings, Some(&from), 1000.0, coarse);
        let led_coarse = led_coarse.unwrap();
        // The same whole number of fine steps, summed in longer strides.
        assert!(
            (led_coarse.end_s_m - fine.end_s_m).abs() < 1e-9,
            "{}",
            led_coarse.end_s_m
        );
        assert_eq!(led_coarse.sampled_m, fine.sampled_m);
        let mass = |r: &SectionRun| r.load.wear_mg_per_m.iter().flatten().sum::<f64>();
        let change = mass(&led_coarse) / mass(&fine) - 1.0;
        assert!(change.abs() < 3e-3, "wear {:+.3} %", 100.0 * change);
        assert_ne!(
            led_coarse.load, fine.load,
            "the coarse lead-in is a different path"
        );
        for bad in [0.0, -1e-3, f64::INFINITY] {
            let e = run_section_on_track(
                &input,
                &settings,
                Some(&from),
                1000.0,
                LeadIn {
                    time_step_s: bad,
                    ..lead(5.0)
                },
            );
            let e = e.unwrap_err().to_string();
            assert!(e.contains("continued_lead_in_time_step_s"), "{e}");
        }
    }

    /// The processor-specific clone of the integration ([`crate::cpu::fastest`]) gives
    /// the portable code's run bit for bit (a flanging curve with irregularity, so every
    /// contact path is taken).
    #[test]
    fn a_flange_that_touches_only_past_the_table_still_guides_the_wheelset() {
        // A worn flange touches the rail at a larger shift than a new one; here a table
        // of new S1002 that ends at ±4 mm, before its flanges touch (5–8 mm), stands in
        // for it. In a flanging R 300 m curve the leading wheelset must still be held at
        // its outer flange, close to where the full table holds it (past the end the
        // gap closes with the shift, so the flange engages about 1 mm earlier, see the
        // geometry test). With the gaps held at the end the flange never engaged, and on
        // a worn S1002 the leading wheelset ran 450 mm off the track with 10° of yaw,
        // wearing 50× the curve's normal mass.
        let full = table();
        let w = crate::profile::Profile::s1002();
        let short = crate::contact::geometry::build_table(
            &w,
            &w,
            &crate::profile::Profile::uic60(),
            &crate::contact::geometry::TrackGeometry::default(),
            &crate::contact::hertz::Material::default(),
            &crate::contact::geometry::TableSettings {
                first_shift_mm: -4.0,
                last_shift_mm: 4.0,
                flange_engagement_mm: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
        let section = curve(Some(300.0), 60.0, 100.0);
        let vehicle = VehicleParams::default();
        let settings = fixed_distance(150.0);
        let a = run(&short, &section, &settings, &vehicle, None);
        let b = run(&full, &section, &settings, &vehicle, None);
        let (la, lb) = (a.load.wheelsets[0], b.load.wheelsets[0]);
        // The curve turns left: the leading wheelset flanges on its left (outer) wheel.
        assert!(lb.left.flange_contact_share > 0.5, "{lb:?}");
        assert!(la.left.flange_contact_share > 0.5, "{la:?}");
        assert!(
            (la.lateral_mm - lb.lateral_mm).abs() < 1.5,
            "leading wheelset at {} mm with the short table, {} mm with the full one",
            la.lateral_mm,
            lb.lateral_mm
        );
        assert!(la.angle_of_attack_mrad.abs() < 2.0 * lb.angle_of_attack_mrad.abs() + 1.0);
        let (ma, mb) = (a.load.total_mg_per_m(), b.load.total_mg_per_m());
        assert!(ma < 2.0 * mb, "wear {ma} against {mb} mg/m");
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_clone_of_a_run_equals_the_portable_run_bit_for_bit() {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            eprintln!("this processor has no AVX2/FMA: the runs are the portable code's");
            return;
        }
        let t = table();
        let section = curve(Some(300.0), 60.0, 100.0);
        let vehicle = VehicleParams::default();
        let input = input_of(&section, &t, &vehicle, 5);
        let settings = fixed_distance(150.0);
        let s0 = rear_offset_m(&input);
        let irr = Irregularity::cached(input.seed, 400.0, &settings.irregularity).unwrap();
        let model = || model_of(&input, &irr, &settings).unwrap();
        let transient = settings.transient_m;
        let portable =
            integrate::<true>(&mut model(), None, &input, &settings, s0, (transient, None))
                .unwrap();
        let mut m = model();
        let clone = crate::cpu::fastest(
            #[inline(always)]
            || integrate::<true>(&mut m, None, &input, &settings, s0, (transient, None)),
        )
        .unwrap();
        let flanging = |w: &WheelsetDiagnostics| {
            w.left
                .flange_contact_share
                .max(w.right.flange_contact_share)
        };
        assert!(portable.load.wheelsets.iter().any(|w| flanging(w) > 0.1));
        assert_eq!(clone, portable);
        let bits = |r: &SectionRun| -> Vec<u64> {
            r.load
                .wear_mg_per_m
                .iter()
                .flatten()
                .map(|x| x.to_bits())
                .collect()
        };
        assert_eq!(bits(&clone), bits(&portable));
    }

    #[test]
    fn straight_perfect_track_centres_the_vehicle_with_mirror_image_wear_and_no_flange_contact() {
        let t = table();
        let mut start = VehicleState::default();
        for w in 0..4 {
            start.q[wheelset_dof(w)] = 2e-3;
        }
        let settings = SectionRunSettings {
            transient_m: 300.0,
            ..perfect()
        };
        let r = run(
            &t,
            &curve(None, 120.0, 0.0),
            &settings,
            &VehicleParams::default(),
            Some(&start),
        );
        let load = &r.load;
        for (w, d) in load.wheelsets.iter().enumerate() {
            assert!(
                d.lateral_mm.abs() < 0.01,
                "wheelset {w} at {} mm",
                d.lateral_mm
            );
            assert!(d.angle_of_attack_mrad.abs() < 0.01);
            assert_eq!(d.left.flange_contact_share, 0.0);
            assert_eq!(d.right.flange_contact_share, 0.0);
            let (l, rt) = (&load.wear_mg_per_m[2 * w], &load.wear_mg_per_m[2 * w + 1]);
            let peak = l.iter().cloned().fold(0.0, f64::max);
            assert!(peak > 0.0, "the resisting torque wears the treads");
            // Each wheel in its own coordinates: mirror images are equal arrays.
            for (a, b) in l.iter().zip(rt) {
                assert!((a - b).abs() <= 1e-3 * peak, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn a_left_hand_curve_is_the_mirror_image_of_the_right_hand_one() {
        // R 400 m with the leading wheelsets flanging: on perfect track every left/right
        // quantity must swap exactly between the hands (the model has no handedness).
        // A flange connection that loaded the wrong rail mass once broke this by 11 %
        // of flange power on one hand only.
        let t = table();
        let run_hand = |direction| {
            let sec = Section {
                direction,
                ..curve(Some(400.0), 60.0, 120.0)
            };
            run(&t, &sec, &perfect(), &VehicleParams::default(), None).load
        };
        let (right, left) = (
            run_hand(CurveDirection::Right),
            run_hand(CurveDirection::Left),
        );
        assert!(right.wheelsets[0].left.flange_contact_share > 0.9);
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1e-9),
                "{what}: {a} vs {b}"
            );
        };
        for (w, (r, l)) in right.wheelsets.iter().zip(&left.wheelsets).enumerate() {
            close(
                r.lateral_mm,
                -l.lateral_mm,
                &format!("wheelset {w} lateral"),
            );
            close(
                r.angle_of_attack_mrad,
                -l.angle_of_attack_mrad,
                "angle of attack",
            );
            for (a, b) in [(&r.left, &l.right), (&r.right, &l.left)] {
                close(
                    a.flange_contact_share,
                    b.flange_contact_share,
                    "flange share",
                );
                close(a.flange_power_w, b.flange_power_w, "flange power");
                close(a.tread_power_w, b.tread_power_w, "tread power");
                close(a.wear_mg_per_m, b.wear_mg_per_m, "wear mass");
            }
        }
        for w in 0..4 {
            let (a, b) = (&right.wear_mg_per_m[2 * w], &left.wear_mg_per_m[2 * w + 1]);
            let peak = a.iter().cloned().fold(0.0, f64::max);
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-6 * peak, "wheelset {w}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn large_radius_curve_shifts_the_leading_wheelset_outwards_by_the_rolling_radius_difference() {
        let t = table();
        let (r_m, cant) = (5000.0, 50.0);
        let sec = curve(Some(r_m), balanced_speed_kmh(r_m, cant), cant);
        let run = run(&t, &sec, &perfect(), &VehicleParams::default(), None);
        let lead = run.load.wheelsets[0];
        // Pure rolling of a free wheelset: y = r0·b/(λ·R); the bogie's yaw stiffness
        // holds the wheelsets off radial, so the shift is of that order, not equal.
        let y_free_mm = 460.0 * 750.0 / (CONE * r_m * 1e3);
        assert!(
            lead.lateral_mm < 0.0,
            "outwards (left) in a right-hand curve"
        );
        let ratio = -lead.lateral_mm / y_free_mm;
        assert!(
            (0.5..5.0).contains(&ratio),
            "shift {} mm vs {y_free_mm} mm",
            lead.lateral_mm
        );
        for d in &run.load.wheelsets {
            assert_eq!(d.left.flange_contact_share, 0.0);
            assert_eq!(d.right.flange_contact_share, 0.0);
        }
    }

    #[test]
    fn tightening_the_radius_brings_outer_flange_contact_and_then_flange_wear_dominates() {
        let t = table();
        let cant = 100.0;
        let mut shares = Vec::new();
        let mut flange_part = Vec::new();
        for r_m in [4000.0, 2000.0, 1000.0, 500.0, 300.0, 200.0] {
            let v = balanced_speed_kmh(r_m, cant).min(100.0);
            let run = run(
                &t,
                &curve(Some(r_m), v, cant),
                &perfect(),
                &VehicleParams::default(),
                None,
            );
            let outer = run.load.wheelsets[0].left;
            shares.push(outer.flange_contact_share);
            flange_part.push(outer.flange_wear_mg_per_m / outer.wear_mg_per_m);
            // The inner flange of the leading wheelset stays clear.
            assert_eq!(run.load.wheelsets[0].right.flange_contact_share, 0.0);
        }
        assert_eq!(shares[0], 0.0, "{shares:?}");
        assert!(shares[5] > 0.5, "{shares:?}");
        assert!(shares.windows(2).all(|w| w[1] >= w[0]), "{shares:?}");
        assert!(flange_part[5] > 0.5, "flange share of wear {flange_part:?}");
    }

    #[test]
    fn softer_longitudinal_guidance_steers_the_wheelsets_in_a_tight_curve() {
        let t = table();
        let sec = curve(Some(400.0), 70.0, 100.0);
        let mut aoa = Vec::new();
        let mut power = Vec::new();
        for sx in [40e6, 20e6, 10e6, 5e6] {
            let mut v = VehicleParams::default();
            v.primary.x.stiffness_n_per_m = sx;
            let r = run(&t, &sec, &perfect(), &v, None);
            let lead = r.load.wheelsets[0];
            aoa.push(lead.angle_of_attack_mrad.abs());
            let p: f64 = r
                .load
                .wheelsets
                .iter()
                .map(|d| {
                    d.left.tread_power_w
                        + d.left.flange_power_w
                        + d.right.tread_power_w
                        + d.right.flange_power_w
                })
                .sum();
            power.push(p);
        }
        assert!(
            aoa.windows(2).all(|w| w[1] < w[0]),
            "angle of attack {aoa:?}"
        );
        assert!(
            power.windows(2).all(|w| w[1] < w[0]),
            "wear power {power:?}"
        );
    }

    #[test]
    fn keeping_the_energy_ledger_changes_nothing_but_the_ledger() {
        // The ledger's powers and the full contact record of the unsampled steps are
        // left out of production runs; neither may reach the motion or the wear. A
        // flanging curve with irregularity, so that every branch of the contact runs.
        let t = table();
        let section = curve(Some(300.0), 60.0, 100.0);
        let mut settings = fixed_distance(150.0);
        let off = run(&t, &section, &settings, &VehicleParams::default(), None);
        settings.energy_ledger = true;
        let on = run(&t, &section, &settings, &VehicleParams::default(), None);
        let flanging = |w: &WheelsetDiagnostics| {
            w.left
                .flange_contact_share
                .max(w.right.flange_contact_share)
        };
        assert!(on.load.wheelsets.iter().any(|w| flanging(w) > 0.1));
        assert_eq!(off.load, on.load);
        assert_eq!(off.end_state, on.end_state);
        assert_eq!((off.energy_start_j, off.energy_end_j), (None, None));
        assert!(on.energy_start_j.is_some_and(f64::is_finite));
        assert!(on.energy_end_j.is_some_and(f64::is_finite));
        assert_eq!(off.ledger, EnergyLedger::default());
        assert!(
            on.ledger.friction_j > 0.0 && on.ledger.damping_j > 0.0,
            "{:?}",
            on.ledger
        );
    }

    #[test]
    fn frictional_work_equals_torque_drawbar_and_lateral_work_less_damping_and_energy_change() {
        let t = table();
        let mut settings = fixed_distance(300.0);
        settings.energy_ledger = true;
        let r = run(
            &t,
            &curve(Some(600.0), 80.0, 60.0),
            &settings,
            &VehicleParams::default(),
            None,
        );
        let l = r.ledger;
        let rhs = l.torque_j + l.drawbar_j + l.lateral_j
            - l.damping_j
            - (r.energy_end_j.unwrap() - r.energy_start_j.unwrap());
        assert!(l.friction_j > 0.0);
        let rel = (l.friction_j - rhs).abs() / l.friction_j;
        assert!(
            rel < 0.02,
            "friction {} J vs {rhs} J ({rel:e})",
            l.friction_j
        );
    }

    #[test]
    fn halving_the_time_step_changes_the_section_wear_mass_by_less_than_two_percent() {
        // The benchmark curve (flange contact a quarter of the time, measured 0.4 %) and
        // a tight one in permanent flange contact (measured 1.5 %), with irregularity.
        let t = table();
        let coarse = fixed_distance(400.0);
        let mut fine = coarse;
        fine.dynamics.time_step_s /= 2.0;
        let v = VehicleParams::default();
        for sec in [
            curve(Some(600.0), 80.0, 60.0),
            curve(Some(400.0), 60.0, 120.0),
        ] {
            let a = run(&t, &sec, &coarse, &v, None).load.total_mg_per_m();
            let b = run(&t, &sec, &fine, &v, None).load.total_mg_per_m();
            assert!(
                (a / b - 1.0).abs() < 0.02,
                "R {:?}: {a} vs {b}",
                sec.radius_m
            );
        }
    }

    /// The samples of a real table inside ±`reach_mm` of the centre; beyond, the
    /// wheel does not lie over its rail.
    struct Reaching {
        table: WheelsetContactTable,
        reach_mm: f64,
    }

    impl crate::contact::table::SampleSolver for Reaching {
        fn solve(&self, index: usize) -> Result<crate::contact::table::SolvedSample, String> {
            let shift = self.table.first_shift_mm() + index as f64 * self.table.step_mm();
            if shift.abs() > self.reach_mm {
                return Err(format!("no contact at {shift} mm"));
            }
            Ok(self.table.state(index).into())
        }
    }

    #[test]
    fn a_run_that_reads_a_sample_that_cannot_be_solved_fails_naming_it() {
        let full = table();
        let reaching = |reach_mm: f64| {
            WheelsetContactTable::lazy(
                full.first_shift_mm(),
                full.step_mm(),
                full.len(),
                Box::new(Reaching {
                    table: full.clone(),
                    reach_mm,
                }),
                vec![],
                0.0,
            )
            .unwrap()
        };
        // R 300 m at 80 km/h flanges: the leading wheelset runs out past 3 mm.
        let section = curve(Some(300.0), 80.0, 50.0);
        let vehicle = VehicleParams::default();
        let settings = fixed_distance(20.0);
        let short = reaching(3.0);
        let err =
            run_section(&input_of(&section, &short, &vehicle, 1), &settings, None).unwrap_err();
        let SectionError::Contact(why) = &err else {
            panic!("{err}");
        };
        // The outer (left) wheel of the right-hand curve: negative shifts.
        assert!(
            why.starts_with("contact sample at shift -") && why.contains("no contact at -"),
            "{why}"
        );
        assert!(err.to_string().starts_with("contact table: "), "{err}");
        // With every sample it reads within reach the run is the full table's.
        let wide = reaching(100.0);
        let a = run_section(&input_of(&section, &wide, &vehicle, 1), &settings, None).unwrap();
        let b = run_section(&input_of(&section, &full, &vehicle, 1), &settings, None).unwrap();
        assert_eq!(a.load, b.load);
        assert!(
            wide.solved_count() < wide.len() * 3 / 4,
            "{} read",
            wide.solved_count()
        );
    }

    /// The wheels and curves of the table-resolution tests: new S1002 (its tread contact
    /// jumps to the flange root) and one whose flank is worn 3 mm deep; the benchmark
    /// curve and a tight flanging one with irregularity.
    fn resolution_cases() -> ([crate::profile::Profile; 2], [Section; 2]) {
        let wheels = [
            crate::profile::Profile::s1002(),
            crate::contact::geometry::s1002_with_flank_cut(3.0, -38.0, 6.0),
        ];
        let sections = [
            curve(Some(600.0), 80.0, 60.0),
            curve(Some(400.0), 60.0, 120.0),
        ];
        (wheels, sections)
    }

    /// The table of a wheelset with two `wheel`s on UIC60 under `settings`.
    fn tables_on_uic60(
        wheel: &crate::profile::Profile,
        settings: crate::contact::geometry::TableSettings,
    ) -> WheelsetContactTable {
        let rail = crate::profile::Profile::uic60();
        let m = crate::contact::hertz::Material::default();
        let track = crate::contact::geometry::TrackGeometry::default();
        crate::contact::geometry::build_table(wheel, wheel, &rail, &track, &m, &settings).unwrap()
    }

    #[test]
    fn halving_the_table_step_moves_the_section_wear_by_less_than_1_5_percent() {
        // The wear loop's tables (`WEAR_TABLE_STEP_MM`, 0.1 mm) against 0.05 mm ones, on a
        // new wheelset (its tread contact jumps to the flange root) and on one whose flank
        // is worn 3 mm deep, on the benchmark curve and a tight flanging one with
        // irregularity, 400 m each. Measured 2026-12-21 (0.2 / 0.1 / 0.05 / 0.025 mm):
        // new R 600 m 0.1278 / 0.1245 / 0.1235 / 0.1245 mg/m, R 400 m 0.3534 / 0.3509 /
        // 0.3548 / 0.3522; worn 0.5699 / 0.5695 / 0.5693 / 0.5693 and 0.8640 / 0.8620 /
        // 0.8608 / 0.8599: below 0.1 mm what is left is the ≈ 0.5–1 % scatter of any
        // small change on a flanging curve.
        use crate::contact::geometry::{TableSettings, WEAR_TABLE_STEP_MM};
        let settings = fixed_distance(400.0);
        let v = VehicleParams::default();
        let (wheels, sections) = resolution_cases();
        for wheel in wheels {
            let [default, fine] = [WEAR_TABLE_STEP_MM, WEAR_TABLE_STEP_MM / 2.0].map(|step_mm| {
                tables_on_uic60(
                    &wheel,
                    TableSettings {
                        step_mm,
                        ..TableSettings::default()
                    },
                )
            });
            assert_eq!(fine.states().len(), 2 * default.states().len() - 1);
            for sec in &sections {
                let a = run(&default, sec, &settings, &v, None)
                    .load
                    .total_mg_per_m();
                let b = run(&fine, sec, &settings, &v, None).load.total_mg_per_m();
                assert!(
                    (a / b - 1.0).abs() < 0.015,
                    "{} R {:?}: {a} vs {b}",
                    wheel.name(),
                    sec.radius_m
                );
            }
        }
    }

    #[test]
    fn midpoint_samples_keep_the_section_wear_within_half_a_percent() {
        // The wear loop's tables (midpoints made from their neighbours where no contact
        // jumps, `WEAR_TABLE_MIDPOINT_TOLERANCE_MM`) against every sample solved, on the
        // cases of the table-step test: new S1002 (its tread contact jumps to the flange
        // root) and a flank worn 3 mm deep, on the benchmark curve and a tight flanging
        // one with irregularity, 400 m each. Measured 2026-12-25 (new R 600 m, R 400 m;
        // worn R 600 m, R 400 m): −0.060 / −0.001 / +0.013 / +0.004 %, with 32 of 119,
        // 36 of 143, 45 of 133 and 47 of 147 samples read made as midpoints. Without the
        // contact angle's part of the test (`MIDPOINT_TAN_ANGLE_CHANGE`) new S1002 wore
        // +1.46 % on the benchmark curve: two midpoints where its leading wheelset runs,
        // its tread contact steepening towards the flange root. The bound is a third of
        // the table step's own (1.5 %, the test above).
        use crate::contact::geometry::{TableSettings, WEAR_TABLE_MIDPOINT_TOLERANCE_MM};
        let settings = fixed_distance(400.0);
        let v = VehicleParams::default();
        let (wheels, sections) = resolution_cases();
        for wheel in wheels {
            for sec in &sections {
                // Fresh tables for each run: a table's midpoints are made as runs read it.
                let [mid, exact] = [WEAR_TABLE_MIDPOINT_TOLERANCE_MM, 0.0].map(|tolerance| {
                    tables_on_uic60(
                        &wheel,
                        TableSettings {
                            midpoint_tolerance_mm: tolerance,
                            ..TableSettings::default()
                        },
                    )
                });
                let a = run(&mid, sec, &settings, &v, None).load.total_mg_per_m();
                let b = run(&exact, sec, &settings, &v, None).load.total_mg_per_m();
                let (made, read) = (mid.midpoint_count(), mid.solved_count());
                assert!(
                    (a / b - 1.0).abs() < 0.005,
                    "{} R {:?}: {a} vs {b}",
                    wheel.name(),
                    sec.radius_m
                );
                assert_eq!(exact.midpoint_count(), 0);
                // A fifth of what the run read at least, never a jump's two sides.
                assert!(5 * made > read, "{made} of {read}");
            }
        }
    }

    #[test]
    fn reusing_the_jacobians_and_sampling_every_8_steps_keep_the_section_wear_within_one_percent() {
        // Against a Jacobian assembled and factorised every step and wear sampled every
        // step (measured: R 600 m 0.12448 vs 0.12421 mg/m, R 400 m 0.35102 vs 0.35152);
        // the flanging curve's scatter under rounding-level changes is ≈ 0.5 %.
        let t = table();
        let reused = fixed_distance(400.0);
        let mut exact = reused;
        exact.dynamics.jacobian_refresh_s = 0.0;
        exact.wear_sample_steps = 1;
        let v = VehicleParams::default();
        for sec in [
            curve(Some(600.0), 80.0, 60.0),
            curve(Some(400.0), 60.0, 120.0),
        ] {
            let ra = run(&t, &sec, &reused, &v, None);
            let rb = run(&t, &sec, &exact, &v, None);
            let (a, b) = (ra.load.total_mg_per_m(), rb.load.total_mg_per_m());
            assert!(
                (a / b - 1.0).abs() < 0.01,
                "R {:?}: {a} vs {b}",
                sec.radius_m
            );
            // The flange contact the wear comes from is the same.
            let (fa, fb) = (
                ra.load.wheelsets[0].left.flange_contact_share,
                rb.load.wheelsets[0].left.flange_contact_share,
            );
            assert!((fa - fb).abs() < 0.02, "R {:?}: {fa} vs {fb}", sec.radius_m);
        }
    }

    #[test]
    fn reversed_runs_map_back_to_the_vehicles_wheels() {
        assert_eq!(vehicle_wheel_index(0, true), 7);
        assert_eq!(vehicle_wheel_index(7, true), 0);
        assert_eq!(vehicle_wheel_index(3, true), 4);
        assert_eq!(vehicle_wheel_index(5, false), 5);
        let t = table();
        let r = run(
            &t,
            &curve(Some(600.0), 80.0, 60.0),
            &perfect(),
            &VehicleParams::default(),
            None,
        )
        .load;
        let back = r.clone().to_vehicle_order(true);
        assert_eq!(back.wear_mg_per_m[7], r.wear_mg_per_m[0]);
        assert_eq!(back.wheelsets[3].right, r.wheelsets[0].left);
        assert_eq!(back.to_vehicle_order(true), r);
    }

    #[test]
    fn the_same_seed_gives_the_same_wear_load() {
        let t = table();
        let sec = curve(Some(600.0), 80.0, 60.0);
        let v = VehicleParams::default();
        let a = run(&t, &sec, &fixed_distance(100.0), &v, None).load;
        let b = run(&t, &sec, &fixed_distance(100.0), &v, None).load;
        assert_eq!(a, b);
    }
}
