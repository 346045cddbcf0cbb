//! Rigid contact geometry of a wheelset on its track: for every lateral shift the tread
//! contact of both wheels (both wheels touching: roll and rise solved), the flange
//! clearance and flange contact point of each wheel, and the load-independent Hertz
//! and Kalker data, gathered into a [`WheelsetContactTable`].
//!
//! Method. The right rail profile is inclined by the rail inclination (its running
//! surface normal tilted towards the track centre) and placed so that its gauge face,
//! `gauge_depth_mm` below its highest point, lies at +gauge/2; the left rail is its
//! mirror image. Both are resampled once per build as height functions Z(Y) of the
//! track's lateral coordinate. The wheels sit on the axle with their tread datums
//! `back_to_back/2 + wheel_datum_from_flange_back_mm` from the wheelset centre. For a
//! shift s and roll φ the vertical gap between each wheel and its rail is minimised
//! over the wheel's profile (grid scan, then the root of the gap's slope on the
//! splines, or the end of the wheel's part it falls towards); the roll is the root of
//! "left minimum gap = right minimum gap" (safeguarded Newton, the derivative from the
//! envelope theorem) and the rise is minus that common gap. The flange clearance is
//! minimised the same way.
//!
//! Tread / flange split. Each wheel profile is cut at its *flange root*: the first point,
//! going from the tread datum towards the flange, where the profile's tangent angle
//! reaches `TableSettings::flange_split_angle_rad` (default 0.5 rad). The tread entry
//! (`left`/`right`) is the lowest-gap point on the field side of that cut, so it stays
//! on the tread (and smooth) even when the rigid flange would already penetrate. The
//! flange entry (`left_flange`/`right_flange`) looks at the part between the flange tip
//! and the cut: `gap_mm` is the smallest horizontal distance from that part of the
//! wheel to the rail's gauge side, with the wheelset held where its treads put it
//! (negative: the rigid flange overlaps the rail by that much), and its contact is the
//! point where that distance is smallest (there the two surfaces are parallel).
//!
//! Yaw. With `yaw_rad_per_mm ≠ 0` the wheelset is yawed by ψ = yaw_rad_per_mm·shift
//! (the `inspect contact --yaw-mrad-per-mm` option): each rolling circle then touches
//! the (straight) rail at the angle θ = atan(tan δ·sin ψ) ahead of or behind the axle,
//! which moves it towards the rail by R·sin θ·sin ψ and up by R(1 − cos θ), while the
//! circle's lateral place contracts by cos ψ (Wickens, *Fundamentals of Rail Vehicle
//! Dynamics*, §2: the contact-point lead of a yawed wheelset). tan δ is taken from the
//! wheel profile's own slope, equal to the rail's at the contact. The dynamics' tables
//! use zero yaw.

use serde::{Deserialize, Serialize};
use std::sync::Arc;

use super::hertz::{Material, hertz_ellipse};
use super::kalker::creep_coefficients;
use super::table::{
    FlangeContact, OpenFlanges, SampleSolver, SolvedSample, TableError, WheelContact,
    WheelsetContactState, WheelsetContactTable,
};
use crate::profile::{Profile, ProfileError, ProfileKind};

/// The track and wheelset dimensions that position the profiles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackGeometry {
    /// Track gauge between the gauge faces, mm. Default 1435 (standard gauge).
    pub gauge_mm: f64,
    /// Depth below the top of rail at which the gauge is measured, mm. Default 14
    /// (EN 13848-1).
    pub gauge_depth_mm: f64,
    /// Rail inclination towards the track centre, tan of the angle. Default 1/40.
    pub rail_inclination: f64,
    /// Distance between the wheels' inner faces, mm. Default 1360 (UIC standard).
    pub back_to_back_mm: f64,
    /// Wheel radius at the measuring circle, mm. Default 460 (Manchester benchmark
    /// vehicle, physics.md §7).
    pub nominal_radius_mm: f64,
}

impl Default for TrackGeometry {
    fn default() -> Self {
        Self {
            gauge_mm: 1435.0,
            gauge_depth_mm: 14.0,
            rail_inclination: 1.0 / 40.0,
            back_to_back_mm: 1360.0,
            nominal_radius_mm: 460.0,
        }
    }
}

/// Numerical knobs of the table build.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TableSettings {
    /// First lateral shift of the table, mm. Default -12.
    pub first_shift_mm: f64,
    /// Last lateral shift, mm. Default +12 (beyond the flange clearance of new
    /// S1002/UIC60, so the elastic flange connection always finds its data).
    pub last_shift_mm: f64,
    /// Shift step, mm. Default 0.1: linear interpolation between samples then errs
    /// by < 0.01 mm in rolling radius; larger steps smear contact jumps.
    pub step_mm: f64,
    /// Wheelset yaw per mm of shift, rad/mm. Default 0 (the dynamics' tables).
    pub yaw_rad_per_mm: f64,
    /// Distance of the tread datum from the flange back, mm. Default 70 (EN 13715).
    pub wheel_datum_from_flange_back_mm: f64,
    /// Tangent angle at which the tread part of a wheel ends and its flange part begins
    /// (module docs), rad. Default 0.5 (≈29°, inside the S1002 flange root arc):
    /// smaller moves root contacts to the flange entry, larger lets the tread entry
    /// climb the root.
    pub flange_split_angle_rad: f64,
    /// A tread contact point that moves by more than this between neighbouring shifts
    /// (and by more than `jump_slope` times the step) is reported as a jump, mm.
    /// Default 1.
    pub jump_min_mm: f64,
    /// See `jump_min_mm`; mm of contact travel per mm of shift. Default 10.
    pub jump_slope: f64,
    /// Grid step of the rails resampled in track coordinates, mm. Default 0.05.
    pub rail_grid_mm: f64,
    /// Widen the table (symmetrically, up to `max_shift_mm`) until each flange is engaged
    /// at least this deep at the table's end on its side, mm; default 3. Thinned flanges
    /// touch the rail further out than new ones (S1002 on UIC60: 5–8 mm, engaged 5.7 mm
    /// deep at ±12 mm), and past the table's ends the contacts are only held (the gaps
    /// extrapolated), so a worn wheelset gets a table that holds its flange contact
    /// itself. 0 keeps the range as given; tables with yaw keep it too.
    pub flange_engagement_mm: f64,
    /// Widest shift a widened table reaches, mm; default 30.
    pub max_shift_mm: f64,
    /// Conformal contacts: share ε of the Hertz approach below which the undeformed
    /// surfaces count as touching (virtual penetration, Piotrowski & Kik, Vehicle
    /// System Dynamics 46 (2008) 27–48: ε = 0.55); default 0.55, 0 = pure Hertz.
    /// Where the relative transverse curvature at the contact point nearly vanishes
    /// (a worn flange root hugging the rail's gauge corner; on new S1002 the tread point
    /// at the flange root while the flange carries) Hertz's ellipse grows without bound
    /// (36 mm and 235 mm semi-axes measured there); if the band in which the surfaces are
    /// closer than ε times the approach is narrower, the lateral semi-axis is cut to its
    /// half-width, the longitudinal one grown to keep the area, and the wear is
    /// deposited at the band's middle (`WheelContact::band_offset_mm`).
    pub conformal_penetration_share: f64,
    /// Samples at odd multiples of `step_mm` are made as the mean of their neighbours
    /// where those have every contact point (tread and flange, both wheels, on wheel and
    /// rail) within this of each other, mm; elsewhere, across every contact jump, they
    /// are solved, and where their tread or flange contact angles differ by more than
    /// 0.02 in tan δ. Default 0: every sample solved (the wear loop's tables take
    /// [`ContactSettings::table_midpoint_tolerance_mm`], 0.5 mm). At most 1 mm.
    pub midpoint_tolerance_mm: f64,
    /// Normal load at which the conformal band is measured, N; default 56 000 (the
    /// benchmark coach's static wheel load is 54.5 kN; the band's width follows the
    /// approach, ∝ N^(2/3), so 3 % in load is ≈ 1 % in width). Semi-axes are stored per
    /// N^(1/3) as Hertz's scale.
    pub reference_load_n: f64,
}

impl Default for TableSettings {
    fn default() -> Self {
        Self {
            first_shift_mm: -12.0,
            last_shift_mm: 12.0,
            step_mm: WEAR_TABLE_STEP_MM,
            yaw_rad_per_mm: 0.0,
            wheel_datum_from_flange_back_mm: 70.0,
            flange_split_angle_rad: 0.5,
            jump_min_mm: 1.0,
            jump_slope: 10.0,
            rail_grid_mm: 0.05,
            flange_engagement_mm: 3.0,
            max_shift_mm: 30.0,
            conformal_penetration_share: 0.55,
            midpoint_tolerance_mm: 0.0,
            reference_load_n: 56_000.0,
        }
    }
}

/// Default shift step of the contact tables, mm ([`TableSettings`]' default and the
/// scenario's `[contact] table_step_mm`). Converged: halving it moves a section's wear
/// mass by ≤ 1.5 % (test `halving_the_table_step_moves_the_section_wear_by_less_than_
/// 1_5_percent`). 0.2 mm halves the tables' time (13 % of a line realization, ≈ 30 % of
/// a paper one, 2026-12-21), but the dynamics reads a table between samples, so a
/// contact jump (new S1002 on UIC60: tread to flange root) is smeared over twice the
/// shift: +2.6 % of a section's wear on the benchmark curve with new wheels against
/// 0.1 mm (worn flanks ≤ 0.3 %), while μ stayed within the realizations' scatter
/// (−0.20 ± 0.84 %, paper realizations seeds 1–32; +0.93 ± 1.02 %, the built-in line
/// seeds 0–7).
pub const WEAR_TABLE_STEP_MM: f64 = 0.1;

/// The scenario's `[contact]` table: the conformal cut of the contact tables (see
/// [`TableSettings::conformal_penetration_share`] and `reference_load_n`) and the
/// wear loop's table step ([`WEAR_TABLE_STEP_MM`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactSettings {
    pub conformal_penetration_share: f64,
    pub reference_load_n: f64,
    /// Shift step of the contact tables, mm; default [`WEAR_TABLE_STEP_MM`].
    pub table_step_mm: f64,
    /// [`TableSettings::midpoint_tolerance_mm`] of the wear loop's tables, mm; default
    /// [`WEAR_TABLE_MIDPOINT_TOLERANCE_MM`].
    pub table_midpoint_tolerance_mm: f64,
}

/// Default midpoint tolerance of the wear loop's contact tables, mm
/// ([`TableSettings::midpoint_tolerance_mm`]). Measured (model revision 13 otherwise,
/// 2026-12-25): on the built-in line 34 % fewer sample solves; a section's wear mass
/// (`inspect curving`, new S1002) moved by −0.24 % on the benchmark curve (R 600 m,
/// 80 km/h) and ≤ 0.01 % on R 300, 400 and 1200 m against every sample solved; 1 mm
/// moved the benchmark curve by +23 %, as the tread's fast run towards the flange root
/// then lies between a midpoint's neighbours; 0.3 mm ≤ 0.01 % everywhere for half the
/// saving.
pub const WEAR_TABLE_MIDPOINT_TOLERANCE_MM: f64 = 0.5;

impl Default for ContactSettings {
    fn default() -> Self {
        let t = TableSettings::default();
        Self {
            conformal_penetration_share: t.conformal_penetration_share,
            reference_load_n: t.reference_load_n,
            table_step_mm: WEAR_TABLE_STEP_MM,
            table_midpoint_tolerance_mm: WEAR_TABLE_MIDPOINT_TOLERANCE_MM,
        }
    }
}

impl ContactSettings {
    /// The table settings with these values.
    pub fn applied_to(&self, t: &TableSettings) -> TableSettings {
        TableSettings {
            conformal_penetration_share: self.conformal_penetration_share,
            reference_load_n: self.reference_load_n,
            step_mm: self.table_step_mm,
            midpoint_tolerance_mm: self.table_midpoint_tolerance_mm,
            ..t.clone()
        }
    }

    /// ε in [0, 1), a positive finite load and a table step in (0, 1] mm; the error
    /// names the field.
    pub fn check(&self) -> Result<(), GeometryError> {
        let share = self.conformal_penetration_share;
        if !(share.is_finite() && (0.0..1.0).contains(&share)) {
            return Err(GeometryError::BadSetting {
                field: "conformal_penetration_share",
                value: share,
                reason: "must lie in [0, 1) (0: pure Hertz)",
            });
        }
        if !(self.reference_load_n.is_finite() && self.reference_load_n > 0.0) {
            return Err(GeometryError::BadSetting {
                field: "reference_load_n",
                value: self.reference_load_n,
                reason: "must be positive and finite",
            });
        }
        let step = self.table_step_mm;
        if !(step.is_finite() && step > 0.0 && step <= 1.0) {
            return Err(GeometryError::BadSetting {
                field: "table_step_mm",
                value: step,
                reason: "must lie in (0, 1] mm (coarser steps smear contact jumps over the \
                         wear band)",
            });
        }
        let tol = self.table_midpoint_tolerance_mm;
        if !(tol.is_finite() && (0.0..=1.0).contains(&tol)) {
            return Err(GeometryError::BadSetting {
                field: "table_midpoint_tolerance_mm",
                value: tol,
                reason: "must lie in [0, 1] mm (0: every sample solved; 1 mm already cuts \
                         across the tread's run to the flange root)",
            });
        }
        Ok(())
    }
}

/// Why a contact table could not be built.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    #[error("{name} is a {found:?} profile where a {expected:?} profile is needed")]
    WrongKind {
        name: String,
        expected: ProfileKind,
        found: ProfileKind,
    },
    #[error("bad table setting {field} = {value}: {reason}")]
    BadSetting {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error(transparent)]
    Profile(#[from] ProfileError),
    #[error(
        "no contact between {wheel} and {rail} at shift {shift_mm} mm: the wheel does not \
         lie over the rail (check gauge and back-to-back)"
    )]
    NoContact {
        wheel: String,
        rail: String,
        shift_mm: f64,
    },
    #[error(transparent)]
    Table(#[from] TableError),
    #[error("{0}")]
    Unsolved(String),
}

/// Left or right wheel (as seen in the direction of travel).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

/// A discontinuity of a wheel's tread contact point between two neighbouring shifts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactJump {
    pub side: Side,
    pub from_shift_mm: f64,
    pub to_shift_mm: f64,
    pub from_wheel_y_mm: f64,
    pub to_wheel_y_mm: f64,
}

/// What the build found besides the table: contact jumps and where each flange
/// reaches its rail (two-point contact: tread and flange at once).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GeometryReport {
    pub jumps: Vec<ContactJump>,
    /// Shift at which the left flange's clearance first reaches zero (searching from
    /// the centred position towards negative shifts), mm; None inside the table range.
    pub left_flange_contact_shift_mm: Option<f64>,
    /// Same for the right flange towards positive shifts, mm.
    pub right_flange_contact_shift_mm: Option<f64>,
    /// Wheelset centre height above its centred position at each end of the table, mm.
    pub rise_at_ends_mm: [f64; 2],
}

/// Gap reported when a wheel profile has no flange part at all (e.g. a pure cone), mm.
pub const NO_FLANGE_GAP_MM: f64 = 1.0e3;

/// Builds the contact table of a wheelset with the given wheel profiles on two rails
/// of profile `rail` (mirrored for the left side). The samples are solved when first
/// read (see [`WheelsetContactTable`]); the centred one and the two ends are solved here,
/// the ends to decide the widening (`TableSettings::flange_engagement_mm`).
pub fn build_table(
    left_wheel: &Profile,
    right_wheel: &Profile,
    rail: &Profile,
    track: &TrackGeometry,
    material: &Material,
    settings: &TableSettings,
) -> Result<WheelsetContactTable, GeometryError> {
    build_table_after(
        left_wheel,
        right_wheel,
        rail,
        track,
        material,
        settings,
        None,
    )
}

/// [`build_table`] for profiles that a little wear has made of those of `previous` (the
/// same wheelset's table of the last wear step): each sample's solve starts from the
/// roll and contact points of the previous table's sample at the same shift where that
/// one was solved or had a start itself ([`WheelsetContactTable::start_after`]), else
/// from a solved neighbour's within 0.2 mm (a few near searches instead of scans from
/// the centred roll). Each
/// solve ends on a scan for the lowest contact at its roll, so the start decides only
/// where a flat, conformal gap leaves the minimiser ill-determined (a flank cut hugging
/// the gauge corner in deep flange overlap: 5 of 241 samples, ≤ 0.05 mm, test
/// `a_table_solves_its_samples_when_read_and_the_order_and_threads_change_no_bit`).
/// `previous` must no longer be read: which of its samples were solved is then
/// settled, so the table does not depend on the order of the reads or their threads.
pub fn build_table_after(
    left_wheel: &Profile,
    right_wheel: &Profile,
    rail: &Profile,
    track: &TrackGeometry,
    material: &Material,
    settings: &TableSettings,
    previous: Option<&WheelsetContactTable>,
) -> Result<WheelsetContactTable, GeometryError> {
    let rails = TrackRails::new(rail, track, settings)?;
    build_table_on(
        &rails,
        left_wheel,
        right_wheel,
        material,
        settings,
        previous,
    )
}

/// The rails of a track as its contact tables see them: the rail profile resampled as
/// height over track coordinates (placed and inclined), which depends on neither the
/// wheels nor the wear. Made once for a realization and shared by all its tables
/// ([`build_table_on`]); resampling it for every table was ≈ 3 % of a realization.
pub struct TrackRails {
    rail: Profile,
    track: TrackGeometry,
    grid_mm: f64,
    placed: TrackRail,
}

impl TrackRails {
    /// `rail` (the right rail; the left is its mirror) placed on `track`, resampled on
    /// `settings.rail_grid_mm`.
    pub fn new(
        rail: &Profile,
        track: &TrackGeometry,
        settings: &TableSettings,
    ) -> Result<Arc<Self>, GeometryError> {
        check_inputs(&[], rail, track, settings)?;
        Ok(Arc::new(Self {
            rail: rail.clone(),
            track: track.clone(),
            grid_mm: settings.rail_grid_mm,
            placed: TrackRail::new(rail, track, settings.rail_grid_mm)?,
        }))
    }
}

/// [`build_table_after`] on rails made once ([`TrackRails`]); `settings` must keep the
/// rail grid they were resampled on.
pub fn build_table_on(
    rails: &Arc<TrackRails>,
    left_wheel: &Profile,
    right_wheel: &Profile,
    material: &Material,
    settings: &TableSettings,
    previous: Option<&WheelsetContactTable>,
) -> Result<WheelsetContactTable, GeometryError> {
    let (rail, track) = (&rails.rail, &rails.track);
    check_inputs(&[left_wheel, right_wheel], rail, track, settings)?;
    if settings.rail_grid_mm != rails.grid_mm {
        return Err(GeometryError::BadSetting {
            field: "rail_grid_mm",
            value: settings.rail_grid_mm,
            reason: "differs from the grid the track's rails were resampled on",
        });
    }
    let solver = Solver::new(left_wheel, right_wheel, rails.clone(), material, settings);
    let centred = solver.solve(0.0, Start::Roll(0.0))?;
    let count = |s: &TableSettings| {
        ((s.last_shift_mm - s.first_shift_mm) / s.step_mm + 1e-9).floor() as usize + 1
    };
    let mut sampler = TableSolver {
        solver,
        origin_mm: settings.first_shift_mm,
        step_mm: settings.step_mm,
        index_of_origin: 0,
        roll_guess_rad: centred.roll_rad,
        centred_rise_mm: centred.rise_mm,
        starts: Vec::new(),
    };
    let n = count(settings);
    let first = sampler.solve_at(0)?;
    let last = sampler.solve_at(n - 1)?;
    // Shifts are `origin + j·step` for whole j in the given range and its widening alike:
    // the solved ends are samples of the wider table too.
    let (settings, k) = match widened(first.left_flange.gap_mm, last.right_flange.gap_mm, settings)
    {
        Some(wider) => {
            check_inputs(&[left_wheel, right_wheel], rail, track, &wider)?;
            let k = ((settings.first_shift_mm - wider.first_shift_mm) / settings.step_mm).round();
            (wider, k as usize)
        }
        None => (settings.clone(), 0),
    };
    let n_all = count(&settings);
    sampler.index_of_origin = k as i64;
    if let Some(p) = previous {
        // Sample i of the previous table at the same shift, if there is one.
        let same_shift = |i: usize| {
            let u = p.position(sampler.shift_of(i));
            let j = u.round();
            ((u - j).abs() < 1e-6 && j >= 0.0 && (j as usize) < p.len()).then_some(j as usize)
        };
        let finite = |s: (f64, f64, f64)| s.0.is_finite() && s.1.is_finite() && s.2.is_finite();
        let own: Vec<Option<usize>> = (0..n_all).map(same_shift).collect();
        let solved: Vec<Option<(f64, f64, f64)>> = own
            .iter()
            .map(|j| j.and_then(|j| p.solved_start(j)).filter(|&s| finite(s)))
            .collect();
        sampler.starts = own
            .iter()
            .enumerate()
            .map(|(i, j)| {
                j.and_then(|j| p.start_after(j))
                    .filter(|&s| finite(s))
                    .or_else(|| neighbour_start(&solved, i))
            })
            .collect();
    }
    let known = vec![(k, first), (k + n - 1, last)];
    Ok(WheelsetContactTable::lazy(
        settings.first_shift_mm,
        settings.step_mm,
        n_all,
        Box::new(sampler),
        known,
        settings.midpoint_tolerance_mm,
    )?)
}

/// Samples of a previous table that a sample of the new one may start from where its
/// own shift was not solved there, each way (0.2 mm on the 0.1 mm step).
const NEIGHBOUR_STARTS: usize = 2;

/// The start of sample i from the nearest sample within [`NEIGHBOUR_STARTS`] that the
/// previous table solved (`solved`, per sample of the new table; the lower one where two
/// are as near), for a sample that has no start of its own: one no run has read yet,
/// beside one that was (the shifts the runs reach move with the wear and the lines
/// run). It then starts with near searches from the neighbour's roll and contact points
/// instead of a scan from the centred roll, and still ends on a scan. Only solved
/// neighbours count, not their handed-on starts, so a start is never more than
/// [`NEIGHBOUR_STARTS`] samples from the shift it was solved at.
fn neighbour_start(solved: &[Option<(f64, f64, f64)>], i: usize) -> Option<(f64, f64, f64)> {
    (1..=NEIGHBOUR_STARTS).find_map(|d| {
        let below = i.checked_sub(d).and_then(|j| solved[j]);
        below.or_else(|| solved.get(i + d).copied().flatten())
    })
}

/// [`build_table`] with every sample solved, also returning the jumps and flange
/// contact shifts it found.
pub fn build_table_with_report(
    left_wheel: &Profile,
    right_wheel: &Profile,
    rail: &Profile,
    track: &TrackGeometry,
    material: &Material,
    settings: &TableSettings,
) -> Result<(WheelsetContactTable, GeometryReport), GeometryError> {
    let table = build_table(left_wheel, right_wheel, rail, track, material, settings)?;
    let states = table.states();
    if let Some(why) = table.failure() {
        return Err(GeometryError::Unsolved(why));
    }
    let report = report(&states, table.first_shift_mm(), settings);
    Ok((table, report))
}

/// Solves sample i of a table at shift `origin + (i − index_of_origin)·step`.
struct TableSolver {
    solver: Solver,
    origin_mm: f64,
    step_mm: f64,
    index_of_origin: i64,
    /// Where no `starts` entry is: start from this roll with a scan of every node.
    roll_guess_rad: f64,
    /// The rise of the centred wheelset, which every sample's rise is measured from.
    centred_rise_mm: f64,
    /// Per sample (or empty): roll and right and left wheel contact points to start
    /// from ([`build_table_after`]).
    starts: Vec<Option<(f64, f64, f64)>>,
}

impl TableSolver {
    fn shift_of(&self, i: usize) -> f64 {
        self.origin_mm + (i as i64 - self.index_of_origin) as f64 * self.step_mm
    }

    fn solve_at(&self, i: usize) -> Result<WheelsetContactState, GeometryError> {
        let (mut st, open) = self.solve_open(i)?;
        let contact = |side: usize| self.solver.flange_contact_from(side, &open);
        st.left_flange.contact = contact(0);
        st.right_flange.contact = contact(1);
        Ok(st)
    }

    /// [`Self::solve_at`] with the flange contacts left open.
    fn solve_open(&self, i: usize) -> Result<(WheelsetContactState, OpenFlanges), GeometryError> {
        let start = match self.starts.get(i) {
            Some(Some((roll, right, left))) => Start::Near(*roll, *right, *left),
            _ => Start::Roll(self.roll_guess_rad),
        };
        let (mut st, open) = self.solver.solve_open(self.shift_of(i), start)?;
        st.rise_mm -= self.centred_rise_mm;
        Ok((st, open))
    }
}

/// Where a roll solve starts.
#[derive(Clone, Copy)]
enum Start {
    /// From a roll, scanning every node of both treads.
    Roll(f64),
    /// From a roll and the right and left wheels' contact points near which to search.
    Near(f64, f64, f64),
}

impl SampleSolver for TableSolver {
    fn solve(&self, index: usize) -> Result<SolvedSample, String> {
        let (state, open) = self.solve_open(index).map_err(|e| e.to_string())?;
        Ok(SolvedSample {
            state,
            open: Some(open),
        })
    }

    fn flange_contact(&self, side: usize, open: &OpenFlanges) -> WheelContact {
        self.solver.flange_contact_from(side, open)
    }

    fn start(&self, index: usize) -> Option<(f64, f64, f64)> {
        self.starts.get(index).copied().flatten()
    }
}

/// The range to build instead when a flange is engaged less than
/// `settings.flange_engagement_mm` deep at the end of the table on its side, given the
/// left flange's gap at its first sample and the right one's at its last (None when it
/// is, when there is no room left or when widening is off); the wider settings do not
/// widen again.
fn widened(
    first_left_gap_mm: f64,
    last_right_gap_mm: f64,
    settings: &TableSettings,
) -> Option<TableSettings> {
    let need = settings.flange_engagement_mm;
    if need <= 0.0 || settings.yaw_rad_per_mm != 0.0 {
        return None;
    }
    // How far each end's flange falls short of being engaged `need` deep; the gap closes
    // at 0.95–1 mm per mm of shift once engaged, hence the 1 mm allowance.
    let short = |gap: f64| {
        if gap >= NO_FLANGE_GAP_MM {
            0.0
        } else {
            gap + need
        }
    };
    let shortfall = short(first_left_gap_mm).max(short(last_right_gap_mm));
    let room = settings.max_shift_mm - settings.last_shift_mm.max(-settings.first_shift_mm);
    let grow = (shortfall + 1.0).min(room);
    if shortfall <= 0.0 || grow <= 0.0 {
        return None;
    }
    // Whole steps on both sides: the inner samples stay on the grid, and a symmetric
    // table stays symmetric (its swapped wheelset is still its mirror image).
    let k = (grow / settings.step_mm).ceil();
    Some(TableSettings {
        first_shift_mm: settings.first_shift_mm - k * settings.step_mm,
        last_shift_mm: settings.last_shift_mm + k * settings.step_mm,
        flange_engagement_mm: 0.0,
        ..settings.clone()
    })
}

fn check_inputs(
    wheels: &[&Profile],
    rail: &Profile,
    track: &TrackGeometry,
    settings: &TableSettings,
) -> Result<(), GeometryError> {
    let kinds = wheels.iter().map(|w| (*w, ProfileKind::Wheel));
    for (p, expected) in kinds.chain([(rail, ProfileKind::Rail)]) {
        if p.kind() != expected {
            return Err(GeometryError::WrongKind {
                name: p.name().into(),
                expected,
                found: p.kind(),
            });
        }
    }
    let bad = |field, value, reason| {
        Err(GeometryError::BadSetting {
            field,
            value,
            reason,
        })
    };
    if !(settings.step_mm.is_finite() && settings.step_mm > 0.0) {
        return bad("step_mm", settings.step_mm, "must be positive");
    }
    if !(settings.first_shift_mm.is_finite()
        && settings.last_shift_mm.is_finite()
        && settings.last_shift_mm > settings.first_shift_mm)
    {
        return bad(
            "last_shift_mm",
            settings.last_shift_mm,
            "must exceed first_shift_mm",
        );
    }
    if (settings.last_shift_mm - settings.first_shift_mm) / settings.step_mm > 1.0e6 {
        return bad("step_mm", settings.step_mm, "more than a million samples");
    }
    if !(settings.rail_grid_mm.is_finite() && settings.rail_grid_mm > 0.0) {
        return bad("rail_grid_mm", settings.rail_grid_mm, "must be positive");
    }
    if !(settings.flange_engagement_mm.is_finite() && settings.flange_engagement_mm >= 0.0) {
        return bad(
            "flange_engagement_mm",
            settings.flange_engagement_mm,
            "must be finite and ≥ 0 (0: keep the range)",
        );
    }
    if !settings.max_shift_mm.is_finite() {
        return bad("max_shift_mm", settings.max_shift_mm, "must be finite");
    }
    // The conformal cut's two fields and the midpoints' tolerance (the step was checked
    // above, unbounded).
    ContactSettings {
        conformal_penetration_share: settings.conformal_penetration_share,
        reference_load_n: settings.reference_load_n,
        table_midpoint_tolerance_mm: settings.midpoint_tolerance_mm,
        ..ContactSettings::default()
    }
    .check()?;
    if !settings.yaw_rad_per_mm.is_finite()
        || (settings.yaw_rad_per_mm * settings.first_shift_mm).abs() > 0.2
        || (settings.yaw_rad_per_mm * settings.last_shift_mm).abs() > 0.2
    {
        return bad(
            "yaw_rad_per_mm",
            settings.yaw_rad_per_mm,
            "yaw beyond 0.2 rad in the table range",
        );
    }
    if !(track.nominal_radius_mm.is_finite() && track.nominal_radius_mm > 100.0) {
        return bad(
            "nominal_radius_mm",
            track.nominal_radius_mm,
            "must exceed 100 mm",
        );
    }
    if !(track.rail_inclination.is_finite() && track.rail_inclination.abs() < 0.2) {
        return bad(
            "rail_inclination",
            track.rail_inclination,
            "must be a small slope",
        );
    }
    if !(track.gauge_mm.is_finite() && track.gauge_mm > 500.0) {
        return bad("gauge_mm", track.gauge_mm, "must exceed 500 mm");
    }
    if !(track.back_to_back_mm.is_finite() && track.back_to_back_mm > 400.0) {
        return bad(
            "back_to_back_mm",
            track.back_to_back_mm,
            "must exceed 400 mm",
        );
    }
    Ok(())
}

/// A rail resampled as height Z(Y) in track coordinates (right rail; the left is its
/// mirror), relative to its placement offset.
struct TrackRail {
    /// Track Y of the rail's own origin, mm.
    offset_mm: f64,
    z: crate::profile::spline::GridSpline,
    /// Own rail coordinate at each grid node, mm.
    own_y: Vec<f64>,
    /// Grid index of the highest point (gauge side lies below it).
    i_top: usize,
    /// Gauge-side search start per band of a uniform height grid over [z_0, z_top]: the
    /// first node at or above the band's lower edge.
    gauge_start: Vec<usize>,
    /// Height of one band, mm (0 when the gauge side has no height), and its inverse.
    gauge_band_mm: f64,
    inv_band_per_mm: f64,
    /// 1/(Z_k − Z_{k−1}) on the gauge side (0 where flat, and at k = 0), 1/mm.
    inv_rise: Vec<f64>,
}

impl TrackRail {
    fn new(rail: &Profile, track: &TrackGeometry, grid_mm: f64) -> Result<Self, GeometryError> {
        let beta = track.rail_inclination.atan();
        let (sb, cb) = beta.sin_cos();
        // Own (y, z down) → track (Y, Z up), inclined towards the track centre.
        let to_track = |y: f64| {
            let zd = rail.height_at(y);
            (y * cb + zd * sb, y * sb - zd * cb)
        };
        let g = rail.gauge_point_mm(-beta, track.gauge_depth_mm)?;
        let offset = 0.5 * track.gauge_mm - (g[0] * cb + g[1] * sb);
        let (y_lo, y_hi) = (rail.y0_mm(), rail.y_end_mm());
        let (yt_lo, yt_hi) = (to_track(y_lo).0, to_track(y_hi).0);
        let y0 = (yt_lo / grid_mm).ceil() * grid_mm;
        let n = ((yt_hi - y0) / grid_mm).floor() as usize + 1;
        let mut z = Vec::with_capacity(n);
        let mut own = Vec::with_capacity(n);
        let mut y_own = y_lo;
        for i in 0..n {
            let yt = y0 + i as f64 * grid_mm;
            // Newton on Y(y_own) = yt; dY/dy = cos β + z' sin β > 0 for the kept slopes.
            for _ in 0..30 {
                let (zd, dzd) = rail.spline().eval2(y_own);
                let f = y_own * cb + zd * sb - yt;
                let step = f / (cb + dzd * sb);
                y_own = (y_own - step).clamp(y_lo, y_hi);
                if step.abs() < 1e-12 {
                    break;
                }
            }
            own.push(y_own);
            z.push(to_track(y_own).1);
        }
        let i_top = z
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i)
            .unwrap_or(0);
        // Four bands per node keep the forward scan of `gauge_y_at` to a node or two
        // where the head flattens (many nodes per height band).
        let bands = 4 * (i_top + 1);
        let rise = z[i_top] - z[0];
        let gauge_band_mm = if rise > 0.0 { rise / bands as f64 } else { 0.0 };
        let gauge_start = (0..bands)
            .map(|b| z[..=i_top].partition_point(|&v| v < z[0] + b as f64 * gauge_band_mm))
            .collect();
        let inv_rise = (0..=i_top)
            .map(|k| match k {
                0 => 0.0,
                _ if z[k] > z[k - 1] => 1.0 / (z[k] - z[k - 1]),
                _ => 0.0,
            })
            .collect();
        Ok(Self {
            offset_mm: offset,
            z: crate::profile::spline::GridSpline::new(y0, grid_mm, z),
            own_y: own,
            i_top,
            gauge_start,
            gauge_band_mm,
            inv_band_per_mm: if rise > 0.0 { 1.0 / gauge_band_mm } else { 0.0 },
            inv_rise,
        })
    }

    /// First node k ≤ i_top with Z_k ≥ z (Z rises along [0, i_top]): the index a binary
    /// search gives, from the band's start and a short scan (the flange search asks
    /// this at every evaluation; the binary search's branches were 11 % of a table).
    fn first_node_at_or_above(&self, z: f64) -> usize {
        let zs = self.z.values();
        let top = self.i_top;
        let mut k = if self.gauge_band_mm > 0.0 {
            let b = ((z - zs[0]) * self.inv_band_per_mm).max(0.0) as usize;
            self.gauge_start[b.min(self.gauge_start.len() - 1)]
        } else {
            0
        };
        // Either way the scans end at the binary search's index, also where the band's
        // edge rounds above z.
        while k > 0 && zs[k - 1] >= z {
            k -= 1;
        }
        while k <= top && zs[k] < z {
            k += 1;
        }
        k
    }

    fn y_range(&self) -> (f64, f64) {
        (
            self.z.x0() + self.offset_mm,
            self.z.x_end() + self.offset_mm,
        )
    }

    /// Height and slope dZ/dY at track Y of the right rail.
    #[inline(always)]
    fn eval(&self, y_track: f64) -> (f64, f64) {
        self.z.eval2(y_track - self.offset_mm)
    }

    /// Height, slope and second derivative at track Y of the right rail.
    #[inline(always)]
    fn eval3(&self, y_track: f64) -> (f64, f64, f64) {
        self.z.eval3(y_track - self.offset_mm)
    }

    fn own_y_at(&self, y_track: f64) -> f64 {
        let u = (y_track - self.offset_mm - self.z.x0()) / self.z.step();
        let k = (u.max(0.0) as usize).min(self.own_y.len() - 2);
        let t = u - k as f64;
        self.own_y[k] + t * (self.own_y[k + 1] - self.own_y[k])
    }

    /// Track Y of the gauge side at height Z (right rail), if the gauge side spans it.
    fn gauge_y_at(&self, z: f64) -> Option<f64> {
        self.gauge_point_at(z).map(|(y, _)| y)
    }

    /// [`Self::gauge_y_at`] and the rail's slope dZ/dY there.
    fn gauge_point_at(&self, z: f64) -> Option<(f64, f64)> {
        let zs = self.z.values();
        if z > zs[self.i_top] || z < zs[0] {
            return None;
        }
        // zs is increasing on [0, i_top]: the bracketing nodes, the chord between them,
        // then one Newton step. On the 0.05 mm grid the chord is off the curve by
        // ≈ h²κ/8 ≈ 2e-5 mm at the gauge corner (κ ≈ 1/13 mm), the Newton step leaves
        // ≈ κ·(2e-5)² ≈ 1e-10 mm: a second step only chased rounding. The slope is the
        // Newton step's, taken 2e-5 mm away: ≈ 2e-6 off, below what the flange
        // search resolves.
        let k = self.first_node_at_or_above(z).clamp(1, self.i_top.max(1));
        let t = (z - zs[k - 1]) * self.inv_rise[k];
        let y = self.z.x0() + (k as f64 - 1.0 + t) * self.z.step();
        let (v, d) = self.z.eval2(y);
        let y = if d > 1e-9 { y - (v - z) / d } else { y };
        Some((y + self.offset_mm, d))
    }
}

/// One wheel as the solver sees it.
struct WheelSide {
    profile: Profile,
    /// +1 right wheel, −1 left: wheelset lateral u = sign·(datum + y_w).
    sign: f64,
    datum_mm: f64,
    r0_mm: f64,
    /// Tread part y ∈ [tread_lo, tread_hi], flange part [flange_lo, tread_lo].
    tread_lo: f64,
    tread_hi: f64,
    flange_lo: Option<f64>,
}

/// Owns its profiles: a table keeps its solver to solve samples when they are first read.
struct Solver {
    rails: Arc<TrackRails>,
    left: WheelSide,
    right: WheelSide,
    yaw_rad_per_mm: f64,
    hertz: HertzData,
}

/// What the Hertz and Kalker data of a contact need.
#[derive(Clone, Copy)]
struct HertzData {
    e_star_pa: f64,
    poisson: f64,
    share: f64,
    load_n: f64,
}

/// A wheel point placed in track coordinates.
#[derive(Clone, Copy)]
struct Placed {
    y: f64,
    z: f64,
    /// dY/dy_w, dZ/dy_w (of the unyawed wheel).
    dy_dw: f64,
    dz_dw: f64,
    /// dY/dφ, dZ/dφ.
    dy_phi: f64,
    dz_phi: f64,
}

impl Solver {
    fn new(
        left: &Profile,
        right: &Profile,
        rails: Arc<TrackRails>,
        material: &Material,
        settings: &TableSettings,
    ) -> Self {
        let track = &rails.track;
        let hertz = HertzData {
            e_star_pa: material.e_star_pa(),
            poisson: material.poisson,
            share: settings.conformal_penetration_share,
            load_n: settings.reference_load_n,
        };
        let datum = 0.5 * track.back_to_back_mm + settings.wheel_datum_from_flange_back_mm;
        let side = |p: &Profile, sign: f64| {
            let (lo, flange) = split_point(p, settings.flange_split_angle_rad);
            WheelSide {
                profile: p.clone(),
                sign,
                datum_mm: datum,
                r0_mm: track.nominal_radius_mm,
                tread_lo: lo,
                tread_hi: p.y_end_mm(),
                flange_lo: flange,
            }
        };
        Self {
            left: side(left, -1.0),
            right: side(right, 1.0),
            yaw_rad_per_mm: settings.yaw_rad_per_mm,
            hertz,
            rails,
        }
    }

    /// Places wheel point y_w for shift s, roll φ and yaw ψ (centre height 0).
    #[inline(always)]
    fn place(
        &self,
        w: &WheelSide,
        s: f64,
        sin_phi: f64,
        cos_phi: f64,
        yaw: f64,
        y_w: f64,
    ) -> Placed {
        let (f, df) = w.profile.spline().eval2(y_w);
        let r = w.r0_mm + f;
        let (u, v) = if yaw == 0.0 {
            (w.sign * (w.datum_mm + y_w), -r)
        } else {
            // Yawed wheel (module docs): on the rolling circle of radius R the lowest
            // point against a rail of slope tan δ lies at the angle θ = atan(tan δ·sin ψ)
            // ahead of the axle; the wheel's own slope stands in for the rail's (they are
            // equal at the contact). The circle's lateral position is (datum + y)·cos ψ.
            let (sy, cy) = yaw.sin_cos();
            let slope_track = -w.sign * df;
            let theta = (slope_track * sy).atan();
            let (st, ct) = theta.sin_cos();
            (w.sign * (w.datum_mm + y_w) * cy + r * st * sy, -r * ct)
        };
        let (du, dv) = (w.sign, -df);
        Placed {
            y: s + u * cos_phi - v * sin_phi,
            z: u * sin_phi + v * cos_phi,
            dy_dw: du * cos_phi - dv * sin_phi,
            dz_dw: du * sin_phi + dv * cos_phi,
            dy_phi: -u * sin_phi - v * cos_phi,
            dz_phi: u * cos_phi - v * sin_phi,
        }
    }

    /// Rail height and slope under track Y for a side (left rail mirrored).
    #[inline(always)]
    fn rail_at(&self, sign: f64, y: f64) -> Option<(f64, f64)> {
        let (lo, hi) = self.rails.placed.y_range();
        let yr = sign * y;
        if yr < lo || yr > hi {
            return None;
        }
        let (z, dz) = self.rails.placed.eval(yr);
        Some((z, sign * dz))
    }

    #[inline(always)]
    fn gap(&self, w: &WheelSide, s: f64, sp: f64, cp: f64, yaw: f64, y_w: f64) -> f64 {
        let p = self.place(w, s, sp, cp, yaw, y_w);
        self.vertical_gap(w, p.y, p.z)
    }

    /// Vertical gap of a wheel point placed at track (y, z) above its rail (infinite
    /// beyond the rail).
    #[inline(always)]
    fn vertical_gap(&self, w: &WheelSide, y: f64, z: f64) -> f64 {
        match self.rail_at(w.sign, y) {
            Some((zr, _)) => z - zr,
            None => f64::INFINITY,
        }
    }

    /// Horizontal distance from a wheel point placed at track (y, z) to its rail's gauge
    /// side, the wheelset at height h (infinite where the gauge side does not reach).
    #[inline(always)]
    fn gauge_clearance(&self, w: &WheelSide, y: f64, z: f64, h: f64) -> f64 {
        // Gauge side of this side's rail, in the right rail's mirror frame.
        match self.rails.placed.gauge_y_at(z + h) {
            Some(yg) => yg - w.sign * y,
            None => f64::INFINITY,
        }
    }

    /// [`Self::gauge_clearance`] of wheel point y_w placed for shift s, roll and yaw.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn flange_clearance(
        &self,
        w: &WheelSide,
        s: f64,
        sp: f64,
        cp: f64,
        yaw: f64,
        h: f64,
        y_w: f64,
    ) -> f64 {
        let pl = self.place(w, s, sp, cp, yaw, y_w);
        self.gauge_clearance(w, pl.y, pl.z, h)
    }

    /// Track (Y, Z) of wheel profile node k. Without yaw the wheel's height there is the
    /// grid value the spline passes through, read instead of evaluated: the scans of
    /// every table sample visit each node of both wheels.
    #[inline]
    fn node_point(
        &self,
        w: &WheelSide,
        s: f64,
        sp: f64,
        cp: f64,
        yaw: f64,
        k: usize,
    ) -> (f64, f64) {
        let y_w = w.profile.y0_mm() + k as f64 * w.profile.dy_mm();
        if yaw != 0.0 {
            let p = self.place(w, s, sp, cp, yaw, y_w);
            return (p.y, p.z);
        }
        let f = match w.profile.z_mm().get(k) {
            Some(&z) => z,
            None => w.profile.height_at(y_w),
        };
        let r = w.r0_mm + f;
        let (u, v) = (w.sign * (w.datum_mm + y_w), -r);
        (s + u * cp - v * sp, u * sp + v * cp)
    }

    /// [`Self::gap`] at wheel profile node k.
    #[inline]
    fn gap_at_node(&self, w: &WheelSide, s: f64, sp: f64, cp: f64, yaw: f64, k: usize) -> f64 {
        let (y, z) = self.node_point(w, s, sp, cp, yaw, k);
        self.vertical_gap(w, y, z)
    }

    /// Lowest vertical gap of the tread part: (y_w, gap, d gap/dφ). With `near` (the
    /// minimiser at a slightly different roll of the same shift) only its neighbourhood
    /// is searched; without it the whole tread is scanned, which is what finds jumps.
    fn tread_min(
        &self,
        w: &WheelSide,
        s: f64,
        phi: f64,
        yaw: f64,
        near: Option<f64>,
    ) -> Option<(f64, f64, f64)> {
        let (sp, cp) = phi.sin_cos();
        let p = &w.profile;
        let (dy, y0) = (p.dy_mm(), p.y0_mm());
        // The minimiser near yk with its gap and the gap's rate with the roll, from one
        // placement (None where no rail lies under it).
        let refined = |yk: f64, follow: bool| {
            let bracket = ((yk - dy).max(w.tread_lo), (yk + dy).min(w.tread_hi));
            let y = self.refine_tread(w, s, sp, cp, yaw, bracket, yk, follow);
            let pl = self.place(w, s, sp, cp, yaw, y);
            let (zr, dzr) = self.rail_at(w.sign, pl.y)?;
            Some((y, pl.z - zr, pl.dz_phi - dzr * pl.dy_phi))
        };
        let scan = || {
            // Between the nodes the gap can dip below them by up to 0.1–0.2 mm
            // where the rail's gauge corner is steep under the wheel (its height
            // curves by ≈ 2 /mm there), so the lowest node need not be next to the
            // lowest point: every node that is lowest among its neighbours within
            // that of the lowest is refined, and the part's ends, which lie between
            // nodes (a worn flange root falling towards the gauge corner has its
            // lowest point at the tread part's end), are candidates too (test
            // `tread_contacts_are_the_lowest_points_of_a_dense_scan`).
            const DIP_MM: f64 = 0.25;
            let k_lo = ((w.tread_lo - y0) / dy).ceil() as usize;
            let k_hi = ((w.tread_hi - y0) / dy).floor() as usize;
            let node = |k: usize| (self.gap_at_node(w, s, sp, cp, yaw, k), y0 + k as f64 * dy);
            let mut lowest = f64::INFINITY;
            // The lowest few candidates (gap, y), unsorted.
            let mut candidates = [(f64::INFINITY, 0.0); 6];
            let mut keep = |c: (f64, f64)| {
                let worst = (0..candidates.len())
                    .max_by(|&i, &j| candidates[i].0.total_cmp(&candidates[j].0))
                    .unwrap_or(0);
                if c.0 < candidates[worst].0 {
                    candidates[worst] = c;
                }
            };
            let (mut before, mut here) = ((f64::INFINITY, 0.0), node(k_lo));
            for k in k_lo..=k_hi {
                let after = if k < k_hi {
                    node(k + 1)
                } else {
                    (f64::INFINITY, 0.0)
                };
                if here.0 <= before.0 && here.0 <= after.0 {
                    keep(here);
                }
                lowest = lowest.min(here.0);
                (before, here) = (here, after);
            }
            for end in [w.tread_lo, w.tread_hi] {
                let g = self.gap(w, s, sp, cp, yaw, end);
                keep((g, end));
                lowest = lowest.min(g);
            }
            if !lowest.is_finite() {
                return None;
            }
            candidates
                .iter()
                .filter(|c| c.0 <= lowest + DIP_MM)
                .filter_map(|c| refined(c.1, false))
                .fold(None, |a: Option<(f64, f64, f64)>, b| match a {
                    Some(a) if a.1 <= b.1 => Some(a),
                    _ => Some(b),
                })
        };
        match near {
            // A start handed on from another profile's table can lie beyond this one's
            // tread part (wear moves the tread-to-flange split outwards), where the
            // bracket around it would be empty.
            Some(y) if y + dy >= w.tread_lo && y - dy <= w.tread_hi => {
                // A minimum that the search near the last one finds only on its
                // bracket's edge lies farther off (the contact point runs over a node's
                // spacing between two rolls): scan for it instead of following it a
                // node per roll step.
                let found = refined(y, true)?;
                let (a, b) = ((y - dy).max(w.tread_lo), (y + dy).min(w.tread_hi));
                let on_edge = (found.0 == a && a > w.tread_lo) || (found.0 == b && b < w.tread_hi);
                if on_edge { scan() } else { Some(found) }
            }
            _ => scan(),
        }
    }

    /// Minimiser of the vertical gap in [a, b] around `centre` ([`refine_min`]; a
    /// yawed wheel's slope is not available in closed form: Brent's search). With
    /// `follow` (`centre` is the minimiser at a nearby roll) Newton's method on the
    /// gap's slope from it first ([`newton_min`]): it follows that minimum, where a
    /// flat, conformal gap (a worn flange root on a gauge corner) can hold two within
    /// a node's spacing, of which the regula falsi from the bracket's ends may take
    /// either; so a scan's node is refined by the regula falsi alone, and the solve's
    /// result, which ends on a scan, is the same either way.
    #[allow(clippy::too_many_arguments)]
    fn refine_tread(
        &self,
        w: &WheelSide,
        s: f64,
        sp: f64,
        cp: f64,
        yaw: f64,
        (a, b): (f64, f64),
        centre: f64,
        follow: bool,
    ) -> f64 {
        let gap = |y: f64| self.gap(w, s, sp, cp, yaw, y);
        if yaw != 0.0 {
            return bracketed_min(gap, a, b);
        }
        // The slope d(gap)/dy_w and its derivative, from the unyawed placement
        // ([`Self::place`]): Y' = sign·cos φ + F'·sin φ, Z' = sign·sin φ − F'·cos φ.
        let slope_and_rate = |y: f64| {
            let (f, df, ddf) = w.profile.spline().eval3(y);
            let r = w.r0_mm + f;
            let u = w.sign * (w.datum_mm + y);
            let y_track = s + u * cp + r * sp;
            let (dy_dw, dz_dw) = (w.sign * cp + df * sp, w.sign * sp - df * cp);
            let (lo, hi) = self.rails.placed.y_range();
            let yr = w.sign * y_track;
            if yr < lo || yr > hi {
                return (f64::NAN, f64::NAN);
            }
            let (_, dz, ddz) = self.rails.placed.eval3(yr);
            let dzr = w.sign * dz;
            (
                dz_dw - dzr * dy_dw,
                -ddf * cp - ddz * dy_dw * dy_dw - dzr * ddf * sp,
            )
        };
        if let Some(y) = follow
            .then(|| newton_min(slope_and_rate, (a, b), centre))
            .flatten()
        {
            return y;
        }
        let slope = |y: f64| {
            let p = self.place(w, s, sp, cp, yaw, y);
            match self.rail_at(w.sign, p.y) {
                Some((_, dzr)) => p.dz_dw - dzr * p.dy_dw,
                None => f64::NAN,
            }
        };
        refine_min(gap, slope, (a, b), centre)
    }

    /// Minimiser of the flange's horizontal clearance in [a, b] around `centre`
    /// ([`refine_min`]: where the flange is clear of the rail the clearance is least
    /// at the flange root, the end of the flange part; Brent alone took ~34
    /// evaluations to close in on it).
    #[allow(clippy::too_many_arguments)]
    fn refine_flange(
        &self,
        w: &WheelSide,
        s: f64,
        sp: f64,
        cp: f64,
        yaw: f64,
        h: f64,
        (a, b): (f64, f64),
        centre: f64,
    ) -> f64 {
        let lateral = |y_w: f64| self.flange_clearance(w, s, sp, cp, yaw, h, y_w);
        if yaw != 0.0 {
            return bracketed_min(lateral, a, b);
        }
        // d(clearance)/dy_w = dY_gauge/dZ·dZ/dy_w − sign·dY/dy_w.
        let slope = |y_w: f64| {
            let p = self.place(w, s, sp, cp, yaw, y_w);
            match self.rails.placed.gauge_point_at(p.z + h) {
                Some((_, dz)) if dz > 1e-9 => p.dz_dw / dz - w.sign * p.dy_dw,
                _ => f64::NAN,
            }
        };
        refine_min(lateral, slope, (a, b), centre)
    }

    /// Solves the wheelset position at shift s.
    fn solve(&self, s: f64, start: Start) -> Result<WheelsetContactState, GeometryError> {
        let (mut st, open) = self.solve_open(s, start)?;
        st.left_flange.contact = self.flange_contact_from(0, &open);
        st.right_flange.contact = self.flange_contact_from(1, &open);
        Ok(st)
    }

    /// The flange contact of side `side` (0 left, 1 right) that [`Self::solve_open`]
    /// left open.
    fn flange_contact_from(&self, side: usize, open: &OpenFlanges) -> WheelContact {
        let w = if side == 0 { &self.left } else { &self.right };
        let Some(y) = open.wheel_y_mm[side] else {
            return WheelContact::default();
        };
        let s = open.shift_mm;
        let (sp, cp) = open.roll_rad.sin_cos();
        let yaw = self.yaw_rad_per_mm * s;
        self.flange_contact(w, s, sp, cp, yaw, open.height_mm, y)
    }

    /// [`Self::solve`] with the flange contacts (not their gaps) left open.
    fn solve_open(
        &self,
        s: f64,
        start: Start,
    ) -> Result<(WheelsetContactState, OpenFlanges), GeometryError> {
        let yaw = self.yaw_rad_per_mm * s;
        let no_contact = |w: &WheelSide| GeometryError::NoContact {
            wheel: w.profile.name().into(),
            rail: self.rails.rail.name().into(),
            shift_mm: s,
        };
        type Solved = ((f64, f64, f64), (f64, f64, f64));
        let eval = |phi: f64, near: Option<(f64, f64)>| -> Result<Solved, GeometryError> {
            let r = self
                .tread_min(&self.right, s, phi, yaw, near.map(|n| n.0))
                .ok_or_else(|| no_contact(&self.right))?;
            let l = self
                .tread_min(&self.left, s, phi, yaw, near.map(|n| n.1))
                .ok_or_else(|| no_contact(&self.left))?;
            Ok((r, l))
        };
        // f(φ) = right gap − left gap increases with φ (raising the right wheel).
        let (mut lo, mut hi) = (-0.1, 0.1);
        let (phi_guess, near) = match start {
            Start::Roll(phi) => (phi, None),
            Start::Near(phi, right, left) => (phi, Some((right, left))),
        };
        let mut phi = phi_guess.clamp(lo, hi);
        let mut sol = eval(phi, near)?;
        // Whether `sol` comes from scanning every node (else from refining near the last
        // minimisers, which follows a local minimum as the roll moves).
        let mut scanned = near.is_none();
        // The last solutions with f < 0 and f > 0, for a bracket that closes on a jump.
        let (mut below, mut above) = (None, None);
        // Whether a scan found the contacts that the searches near the last ones had.
        let same_contacts = |a: &Solved, b: &Solved| {
            let same = |x: f64, y: f64, w: &WheelSide| (x - y).abs() <= 0.5 * w.profile.dy_mm();
            same(a.0.0, b.0.0, &self.right) && same(a.1.0, b.1.0, &self.left)
        };
        // Where a scan undercut them, the bracket and the sides of the balance were
        // those of the undercut contacts: start them again, else the bracket closes on
        // the old balance and keeps the undercut contact (a worn flange root whose end
        // is the lowest point, test `tread_contacts_are_the_lowest_points_of_a_dense_
        // scan`); and scan at every roll from then on, since a search near the last
        // contacts can follow the undercut one back. With every gap the lowest of a
        // scan the balance rises with the roll, and the bracket closes on it.
        let mut scan_always = false;
        let restart = |lo: &mut f64, hi: &mut f64, below: &mut Option<_>, above: &mut Option<_>| {
            (*lo, *hi) = (-0.1, 0.1);
            (*below, *above) = (None, None);
        };
        for _ in 0..60 {
            let (r, l) = sol;
            let f = r.1 - l.1;
            let mut converged = f.abs() < 1e-10;
            let mut next = phi;
            if !converged {
                if f > 0.0 {
                    hi = phi;
                    above = Some((phi, sol));
                } else {
                    lo = phi;
                    below = Some((phi, sol));
                }
                let df = r.2 - l.2;
                next = if df > 0.0 { phi - f / df } else { f64::NAN };
                if !(next > lo && next < hi) {
                    next = 0.5 * (lo + hi);
                }
                converged = (hi - lo) < 1e-15;
                if converged {
                    // A jump of a contact point between two rolls 1e-15 apart: a
                    // two-point contact. The side whose gaps differ less, so that the
                    // mirrored wheelset lands on the mirrored side (the last iterate's
                    // side is a matter of rounding).
                    let gap = |x: &(f64, Solved)| (x.1.0.1 - x.1.1.1).abs();
                    if let (Some(b), Some(a)) = (below, above) {
                        (phi, sol) = if gap(&b) <= gap(&a) { b } else { a };
                    }
                }
            }
            if converged {
                if scanned {
                    break;
                }
                // The roll has moved since the last scan, and the lowest contact with
                // it: a minimiser that another one has undercut (a jump of the contact
                // point) is not the contact. Go on from the scan's if it found another.
                let full = eval(phi, None)?;
                scanned = true;
                // The scan's minimisers either way: refined from the scan's nodes they
                // depend on the roll alone, not on the path of the iterations (a flat,
                // conformal gap leaves a minimiser refined from elsewhere a little off).
                let found_again = same_contacts(&full, &sol);
                sol = full;
                if found_again {
                    break;
                }
                restart(&mut lo, &mut hi, &mut below, &mut above);
                scan_always = true;
                continue;
            }
            // Roll steps after the first are small: search near the minimisers. A step
            // this small leaves the balance within the tolerance (Newton's error is
            // quadratic): scan at once instead of confirming it near first.
            let last_step = next - phi;
            phi = next;
            scanned = scan_always || last_step.abs() < 1e-8;
            let before = sol;
            sol = eval(phi, (!scanned).then_some((sol.0.0, sol.1.0)))?;
            if scanned && !scan_always && !same_contacts(&sol, &before) {
                restart(&mut lo, &mut hi, &mut below, &mut above);
                scan_always = true;
            }
        }
        let (r, l) = sol;
        // The wheel that reaches its rail first carries the wheelset (the other's gap
        // is left where a jump keeps f from closing).
        let h = -r.1.min(l.1);
        let (sp, cp) = phi.sin_cos();
        let right = self.contact_at(&self.right, s, sp, cp, yaw, r.0);
        let left = self.contact_at(&self.left, s, sp, cp, yaw, l.0);
        let (right_gap, right_y) = self.flange_gap(&self.right, s, sp, cp, yaw, h);
        let (left_gap, left_y) = self.flange_gap(&self.left, s, sp, cp, yaw, h);
        let gap = |gap_mm| FlangeContact {
            gap_mm,
            contact: WheelContact::default(),
        };
        let state = WheelsetContactState {
            left,
            right,
            left_flange: gap(left_gap),
            right_flange: gap(right_gap),
            roll_rad: phi,
            rise_mm: h,
        };
        let open = OpenFlanges {
            shift_mm: s,
            roll_rad: phi,
            height_mm: h,
            wheel_y_mm: [left_y, right_y],
        };
        Ok((state, open))
    }

    fn contact_at(
        &self,
        w: &WheelSide,
        s: f64,
        sp: f64,
        cp: f64,
        yaw: f64,
        y_w: f64,
    ) -> WheelContact {
        let pl = self.place(w, s, sp, cp, yaw, y_w);
        let (_, dzr) = self.rail_at(w.sign, pl.y).unwrap_or((0.0, 0.0));
        let rail_y = self.rails.placed.own_y_at(w.sign * pl.y);
        let mut c = WheelContact {
            wheel_y_mm: y_w,
            rail_y_mm: rail_y,
            rolling_radius_mm: w.r0_mm + w.profile.height_at(y_w),
            // Rising towards the flange: towards −Y on the right wheel, +Y on the left.
            contact_angle_rad: (w.sign * dzr).atan(),
            wheel_curvature_per_mm: w.profile.surface_curvature_at(y_w),
            rail_curvature_per_mm: self.rails.rail.surface_curvature_at(rail_y),
            ..Default::default()
        };
        // The vertical gap seen along the normal of a contact inclined by δ.
        let g0 = self.gap(w, s, sp, cp, yaw, y_w);
        let cos = c.contact_angle_rad.cos().abs();
        let rise = |y: f64| (self.gap(w, s, sp, cp, yaw, y) - g0) * cos;
        attach_hertz_kalker(&mut c, &self.hertz, rise, &w.profile);
        c
    }

    /// Horizontal clearance of the flange part to the gauge side, wheelset at height h,
    /// and the flange point where it is least (None: no flange candidate).
    fn flange_gap(
        &self,
        w: &WheelSide,
        s: f64,
        sp: f64,
        cp: f64,
        yaw: f64,
        h: f64,
    ) -> (f64, Option<f64>) {
        let Some(flange_lo) = w.flange_lo else {
            return (NO_FLANGE_GAP_MM, None);
        };
        let p = &w.profile;
        let (dy, y0) = (p.dy_mm(), p.y0_mm());
        let k_lo = ((flange_lo - y0) / dy).ceil() as usize;
        let k_hi = ((w.tread_lo - y0) / dy).floor() as usize;
        let mut best = (f64::INFINITY, y0 + k_lo as f64 * dy);
        for k in k_lo..=k_hi {
            let (y, z) = self.node_point(w, s, sp, cp, yaw, k);
            let g = self.gauge_clearance(w, y, z, h);
            if g < best.0 {
                best = (g, y0 + k as f64 * dy);
            }
        }
        // The part's ends too, between nodes (as the tread scan's).
        for end in [flange_lo, w.tread_lo] {
            let g = self.flange_clearance(w, s, sp, cp, yaw, h, end);
            if g < best.0 {
                best = (g, end);
            }
        }
        if !best.0.is_finite() {
            return (NO_FLANGE_GAP_MM, None);
        }
        let yk = best.1;
        let bracket = ((yk - dy).max(flange_lo), (yk + dy).min(w.tread_lo));
        let y = self.refine_flange(w, s, sp, cp, yaw, h, bracket, yk);
        let pl = self.place(w, s, sp, cp, yaw, y);
        let gap = self
            .rails
            .placed
            .gauge_y_at(pl.z + h)
            .map_or(f64::INFINITY, |yg| yg - w.sign * pl.y);
        (gap, Some(y))
    }

    /// The flange contact at flange point y ([`Self::flange_gap`]'s), with its Hertz
    /// and Kalker data.
    #[allow(clippy::too_many_arguments)]
    fn flange_contact(
        &self,
        w: &WheelSide,
        s: f64,
        sp: f64,
        cp: f64,
        yaw: f64,
        h: f64,
        y: f64,
    ) -> WheelContact {
        let lateral = |y_w: f64| self.flange_clearance(w, s, sp, cp, yaw, h, y_w);
        let p = &w.profile;
        // The clearance at y and its gauge point from one placement and one lookup
        // (`flange_clearance` would repeat both).
        let pl = self.place(w, s, sp, cp, yaw, y);
        let gauge = self.rails.placed.gauge_y_at(pl.z + h);
        let gap = gauge.map_or(f64::INFINITY, |yg| yg - w.sign * pl.y);
        let yg = gauge.unwrap_or(w.sign * pl.y);
        let rail_y = self.rails.placed.own_y_at(yg);
        let (_, dzr) = self.rails.placed.eval(yg);
        let mut contact = WheelContact {
            wheel_y_mm: y,
            rail_y_mm: rail_y,
            rolling_radius_mm: w.r0_mm + p.height_at(y),
            contact_angle_rad: dzr.atan(),
            wheel_curvature_per_mm: p.surface_curvature_at(y),
            rail_curvature_per_mm: self.rails.rail.surface_curvature_at(rail_y),
            ..Default::default()
        };
        // The horizontal gap seen along the normal of a flank inclined by δ.
        let sin = contact.contact_angle_rad.sin().abs();
        let rise = |yy: f64| (lateral(yy) - gap) * sin;
        attach_hertz_kalker(&mut contact, &self.hertz, rise, p);
        contact
    }
}

/// Flange root of a wheel profile (module docs) and the flange tip below which the
/// flange back begins; a profile that never gets that steep has no flange part.
fn split_point(p: &Profile, angle_rad: f64) -> (f64, Option<f64>) {
    let slope = angle_rad.tan();
    let ys = p.y_mm();
    let start = ys.iter().rposition(|&y| y <= 0.0).unwrap_or(0);
    for k in (0..start).rev() {
        // Rising towards the flange means F falls with y.
        if -p.slope_at(ys[k]) >= slope {
            // Refine between the nodes by bisection.
            let (mut a, mut b) = (ys[k], ys[k + 1]);
            for _ in 0..50 {
                let m = 0.5 * (a + b);
                if -p.slope_at(m) >= slope {
                    a = m;
                } else {
                    b = m;
                }
            }
            let tip = ys[..=k]
                .iter()
                .zip(p.z_mm())
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map(|(y, _)| *y)
                .unwrap_or(ys[0]);
            return (b, Some(tip));
        }
    }
    (p.y0_mm(), None)
}

/// Minimiser of `value` in [a, b], a bracket around `centre` from a grid scan or an
/// earlier minimiser, given its exact `slope`: the root of the slope by Illinois regula
/// falsi where the slope brackets one (the common case, a few evaluations); the end the
/// value falls towards where it falls (or rises) all the way across, if no higher there
/// than at `centre` (a minimum on the edge of a wheel's part, which Brent would close
/// in on in ~34 evaluations); else Brent's bracketed search (kinks, no rail under a
/// point).
fn refine_min(
    value: impl Fn(f64) -> f64,
    slope: impl Fn(f64) -> f64,
    (a, b): (f64, f64),
    centre: f64,
) -> f64 {
    let (f_a, f_b) = (slope(a), slope(b));
    if f_a < 0.0 && f_b > 0.0 {
        if let Some(x) = illinois_root(slope, a, b, f_a, f_b) {
            return x;
        }
    } else {
        let end = if f_a < 0.0 && f_b <= 0.0 {
            Some(b)
        } else if f_a >= 0.0 && f_b > 0.0 {
            Some(a)
        } else {
            None
        };
        if let Some(end) = end.filter(|&e| value(e) <= value(centre)) {
            return end;
        }
    }
    bracketed_min(value, a, b)
}

/// Minimiser in (a, b) by Newton's method on its `slope_and_rate` (the slope and the
/// slope's derivative) from `centre`, to a slope of 1e-11 or a step of 1e-9 mm (as
/// [`illinois_root`]): 2–3 evaluations from a grid node or the minimiser at a nearby
/// roll, against ~8 of the regula falsi. None where it cannot vouch for the result
/// (a step leaving the bracket its iterates keep, a gap not convex there, no rail
/// under a point): the caller then takes [`refine_min`], which also finds minima on
/// the bracket's ends.
fn newton_min(
    slope_and_rate: impl Fn(f64) -> (f64, f64),
    (a, b): (f64, f64),
    centre: f64,
) -> Option<f64> {
    let (mut lo, mut hi) = (a, b);
    let mut y = centre.clamp(a, b);
    for _ in 0..12 {
        let (g, rate) = slope_and_rate(y);
        if !(g.is_finite() && rate.is_finite()) {
            return None;
        }
        if g.abs() < 1e-11 {
            return Some(y);
        }
        if g < 0.0 {
            lo = y;
        } else {
            hi = y;
        }
        if rate <= 0.0 {
            return None;
        }
        let next = y - g / rate;
        if !(next > lo && next < hi) {
            return None;
        }
        if (next - y).abs() < 1e-9 {
            return Some(next);
        }
        y = next;
    }
    None
}

/// Root of `slope` in [lo, hi] given slope(lo) < 0 < slope(hi): Illinois regula
/// falsi, to a slope of 1e-11 or a bracket of 1e-9 mm (at a gap curvature ≥ 1e-3 /mm:
/// position within 1e-8 mm). None when the slope turns NaN (no rail under a point).
fn illinois_root(
    slope: impl Fn(f64) -> f64,
    mut lo: f64,
    mut hi: f64,
    mut f_lo: f64,
    mut f_hi: f64,
) -> Option<f64> {
    let mut last_side = 0;
    let mut c = 0.5 * (lo + hi);
    for _ in 0..60 {
        c = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        let fc = slope(c);
        if fc.is_nan() {
            return None;
        }
        if fc.abs() < 1e-11 || hi - lo < 1e-9 {
            break;
        }
        if fc < 0.0 {
            lo = c;
            f_lo = fc;
            if last_side == -1 {
                f_hi *= 0.5;
            }
            last_side = -1;
        } else {
            hi = c;
            f_hi = fc;
            if last_side == 1 {
                f_lo *= 0.5;
            }
            last_side = 1;
        }
    }
    Some(c)
}

/// Minimiser of `f` on [a, b] to within 5e-7 mm: Brent's method (parabolic steps
/// through the three best points, golden-section steps where a parabola would leave
/// the bracket or shrink it too slowly; Brent, *Algorithms for Minimization without
/// Derivatives*, 1973, ch. 5). The flange search of every table sample runs it; golden
/// section alone took ~33 evaluations per search, Brent ~10 on the smooth flank.
/// Non-finite values (no gauge side below a wheel point) only ever take golden steps.
fn bracketed_min(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    // (3 − √5)/2: the golden section's smaller share.
    const CG: f64 = 0.381_966_011_250_105_1;
    // Absolute tolerance, mm. The gaps are differences of track coordinates of
    // ~750 mm (rounding ~1e-13 mm), which hide a minimum of curvature 0.05/mm within
    // ±√(1e-13/0.05) ≈ 1.4e-6 mm: a tighter search only chases rounding (with golden
    // steps, as parabolas through rounding fail).
    const TOL: f64 = 2.5e-7;
    let mut x = a + CG * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    // The last step and the one before it.
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let tol2 = 2.0 * TOL;
        if (x - m).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut parabolic = false;
        if e.abs() > TOL {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let before_last = e;
            // Accept the parabola's step only if it is less than half the step before
            // last and stays inside the bracket (false for NaN too).
            if p.abs() < (0.5 * q * before_last).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = TOL.copysign(m - x);
                }
                parabolic = true;
            }
        }
        if !parabolic {
            e = if x >= m { a - x } else { b - x };
            d = CG * e;
        }
        let u = if d.abs() >= TOL {
            x + d
        } else {
            x + TOL.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    x
}

/// Fills the Hertz semi-axes per N^(1/3) and Kalker's coefficients of a contact;
/// `rise(y)` is the normal separation of the undeformed surfaces at wheel point y
/// relative to the contact point, mm (for the conformal cut, `HertzData::share`).
fn attach_hertz_kalker(
    c: &mut WheelContact,
    h: &HertzData,
    rise: impl Fn(f64) -> f64,
    wheel: &Profile,
) {
    if c.rolling_radius_mm <= 0.0 {
        return;
    }
    // Along x: the wheel's rolling circle seen in the contact plane (R/cos δ); the rail is
    // straight. Across: the two transverse curvatures (convex positive).
    let a_curv = 0.5 * c.contact_angle_rad.cos() / (c.rolling_radius_mm * 1e-3);
    let b_raw = 0.5 * (c.wheel_curvature_per_mm + c.rail_curvature_per_mm) * 1e3;
    // At a true gap minimum B ≥ 0; conformal contacts (B → 0) get the flattest ellipse
    // the Hertz solution admits rather than an error, and then the conformal cut.
    let b_curv = b_raw.max(1e-4 * a_curv);
    let Ok(e) = hertz_ellipse(1.0, a_curv, b_curv, h.e_star_pa) else {
        return;
    };
    let (mut a_mm, mut b_mm) = (e.a_m * 1e3, e.b_m * 1e3);
    if h.share > 0.0 && h.load_n > 0.0 {
        // Hertz at the reference load from the unit-load solution: the semi-axes grow
        // with N^(1/3), the approach with N^(2/3).
        let cbrt_load = h.load_n.cbrt();
        let cos = c.contact_angle_rad.cos().abs().max(1e-3);
        let depth = h.share * e.approach_m * 1e3 * cbrt_load * cbrt_load;
        let hertz_half_y = b_mm * cbrt_load * cos;
        let (lo, hi) = (wheel.y0_mm(), wheel.y_end_mm());
        let reach =
            |dir: f64| conformal_reach(&rise, c.wheel_y_mm, dir, depth, hertz_half_y, lo, hi);
        // Only a band closed on both sides inside Hertz's ellipse is cut: an ordinary
        // contact's surfaces part beyond it (by ≈ √(ε/0.5) on a sphere), and one open
        // side means the ellipse does not overreach there.
        if let (Some(l), Some(r)) = (reach(-1.0), reach(1.0)) {
            // The band [y − l, y + r].
            let half_y = 0.5 * (l + r);
            if half_y < hertz_half_y {
                let ratio = half_y / hertz_half_y;
                b_mm *= ratio;
                a_mm /= ratio;
                c.band_offset_mm = 0.5 * (r - l);
            }
        }
    }
    c.a_mm_per_cbrt_n = a_mm;
    c.b_mm_per_cbrt_n = b_mm;
    let k = creep_coefficients(a_mm / b_mm, h.poisson);
    c.c11 = k.c11;
    c.c22 = k.c22;
    c.c23 = k.c23;
    c.c33 = k.c33;
}

/// Distance from `y0` in direction `dir` at which the surfaces part by more than
/// `depth`, mm; `None` when they stay closer out to `limit` (Hertz's own half-width:
/// no cut). The profile's ends bound the band. Scanned in 0.5 mm steps (the 1 mm wheel
/// grid's half), the crossing bisected to 1/128 mm: the same points as 0.25 mm steps
/// bisected once less, which gave the same bits in 394 cut contacts of three hollowed
/// profiles' tables, at 7 % more of a table build.
fn conformal_reach(
    rise: &impl Fn(f64) -> f64,
    y0: f64,
    dir: f64,
    depth: f64,
    limit: f64,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    const STEP_MM: f64 = 0.5;
    let mut inside = 0.0;
    let mut d = STEP_MM;
    while d <= limit {
        let y = y0 + dir * d;
        if y < lo || y > hi {
            return Some(d.min((if dir < 0.0 { y0 - lo } else { hi - y0 }).max(0.0)));
        }
        if rise(y) > depth {
            // Bisect the crossing to 1/64 of the step.
            let mut out = d;
            for _ in 0..6 {
                let m = 0.5 * (inside + out);
                if rise(y0 + dir * m) > depth {
                    out = m;
                } else {
                    inside = m;
                }
            }
            return Some(0.5 * (inside + out));
        }
        inside = d;
        d += STEP_MM;
    }
    None
}

fn report(
    states: &[WheelsetContactState],
    first_shift_mm: f64,
    settings: &TableSettings,
) -> GeometryReport {
    let mut jumps = Vec::new();
    let limit = settings
        .jump_min_mm
        .max(settings.jump_slope * settings.step_mm);
    let shift = |i: usize| first_shift_mm + i as f64 * settings.step_mm;
    for (i, w) in states.windows(2).enumerate() {
        for (side, a, b) in [
            (Side::Left, w[0].left.wheel_y_mm, w[1].left.wheel_y_mm),
            (Side::Right, w[0].right.wheel_y_mm, w[1].right.wheel_y_mm),
        ] {
            if (b - a).abs() > limit {
                jumps.push(ContactJump {
                    side,
                    from_shift_mm: shift(i),
                    to_shift_mm: shift(i + 1),
                    from_wheel_y_mm: a,
                    to_wheel_y_mm: b,
                });
            }
        }
    }
    let crossing = |gap: &dyn Fn(&WheelsetContactState) -> f64, forward: bool| -> Option<f64> {
        let idx: Vec<usize> = if forward {
            (0..states.len()).collect()
        } else {
            (0..states.len()).rev().collect()
        };
        let mut prev: Option<(usize, f64)> = None;
        for i in idx {
            if (shift(i) < -1e-9 && forward) || (shift(i) > 1e-9 && !forward) {
                continue;
            }
            let g = gap(&states[i]);
            if let Some((j, gp)) = prev
                && gp > 0.0
                && g <= 0.0
            {
                let t = gp / (gp - g);
                return Some(shift(j) + t * (shift(i) - shift(j)));
            }
            prev = Some((i, g));
        }
        None
    };
    GeometryReport {
        jumps,
        left_flange_contact_shift_mm: crossing(&|s| s.left_flange.gap_mm, false),
        right_flange_contact_shift_mm: crossing(&|s| s.right_flange.gap_mm, true),
        rise_at_ends_mm: [
            states.first().map_or(0.0, |s| s.rise_mm),
            states.last().map_or(0.0, |s| s.rise_mm),
        ],
    }
}

/// S1002 with its flank cut back by a smooth (Gaussian) band `depth_mm` deep at y =
/// `at_mm`, of width `width_mm` (a worn flank with two-point contact, for tests).
#[cfg(test)]
pub(crate) fn s1002_with_flank_cut(depth_mm: f64, at_mm: f64, width_mm: f64) -> Profile {
    let w = Profile::s1002();
    let z: Vec<f64> = w
        .y_mm()
        .iter()
        .zip(w.z_mm())
        .map(|(y, z)| z - depth_mm * (-((y - at_mm) / width_mm).powi(2)).exp())
        .collect();
    w.with_heights(z)
        .expect("a smooth cut keeps the profile valid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::conicity::{equivalent_conicity, rolling_radius_difference_mm};
    use crate::profile::ProfileSettings;

    fn standard() -> (WheelsetContactTable, GeometryReport) {
        s1002_on_uic60(&TableSettings::default())
    }

    /// New S1002 wheels on UIC60 rails, standard track.
    fn s1002_on_uic60(settings: &TableSettings) -> (WheelsetContactTable, GeometryReport) {
        on_uic60(&Profile::s1002(), settings)
    }

    /// The table of two wheels of profile `w` on UIC60 rails, standard track.
    fn on_uic60(w: &Profile, settings: &TableSettings) -> (WheelsetContactTable, GeometryReport) {
        build_table_with_report(
            w,
            w,
            &Profile::uic60(),
            &TrackGeometry::default(),
            &Material::default(),
            settings,
        )
        .unwrap()
    }

    #[test]
    fn the_bracketed_search_finds_minimisers_inside_and_on_the_edge_in_few_evaluations() {
        use std::cell::Cell;
        let count = Cell::new(0usize);
        // (function, bracket, true minimiser)
        type Case<'a> = (&'a dyn Fn(f64) -> f64, f64, f64, f64);
        let cases: [Case; 6] = [
            (&|x| (x - 0.3).powi(2), -1.0, 1.0, 0.3),
            (
                &|x| (x + 29.4).powi(4) + 0.1 * (x + 29.4).powi(2),
                -31.0,
                -28.0,
                -29.4,
            ),
            // A flank-like gap: steep on one side, flat on the other.
            (&|x| (3.0 * x).exp() - 3.0 * x, -1.0, 2.0, 0.0),
            // Kink (two contact points meeting).
            (&|x| (x - 0.7).abs(), 0.0, 1.0, 0.7),
            // Minimum on the bracket's edge.
            (&|x| x, 2.0, 3.0, 2.0),
            // No gauge side below part of the bracket.
            (
                &|x| {
                    if x < -0.5 {
                        f64::INFINITY
                    } else {
                        (x - 0.1).powi(2)
                    }
                },
                -1.0,
                1.0,
                0.1,
            ),
        ];
        for (k, (f, a, b, want)) in cases.into_iter().enumerate() {
            count.set(0);
            let x = bracketed_min(
                |x| {
                    count.set(count.get() + 1);
                    f(x)
                },
                a,
                b,
            );
            assert!((x - want).abs() < 6e-7, "case {k}: {x} vs {want}");
            assert!(count.get() <= 60, "case {k}: {} evaluations", count.get());
            if k < 3 {
                // Smooth minima: parabolic steps, well under golden section's ~40.
                assert!(count.get() <= 15, "case {k}: {} evaluations", count.get());
            }
        }
    }

    #[test]
    fn the_slope_guided_search_finds_inner_and_end_minima_in_few_evaluations() {
        use std::cell::Cell;
        let count = Cell::new(0usize);
        // (value, slope, bracket, centre, true minimiser, most evaluations)
        type Case<'a> = (
            &'a dyn Fn(f64) -> f64,
            &'a dyn Fn(f64) -> f64,
            (f64, f64),
            f64,
            f64,
            usize,
        );
        let cases: [Case; 4] = [
            // Inner minimum: the slope's root.
            (
                &|x| (3.0 * x).exp() - 3.0 * x,
                &|x| 3.0 * (3.0 * x).exp() - 3.0,
                (-1.0, 2.0),
                0.0,
                0.0,
                20,
            ),
            // Falling all the way: the flange of a wheel clear of its rail, least at the
            // end of the flange part.
            (&|x| -x, &|_| -1.0, (-33.3, -32.3), -33.0, -32.3, 4),
            // Rising all the way: the other end.
            (&|x| x * x, &|x| 2.0 * x, (0.5, 1.5), 1.0, 0.5, 4),
            // A kink between the ends' slopes of one sign (the far end is worse than the
            // centre): Brent's search.
            (
                &|x| (x - 0.7).abs() - 0.5 * x,
                &|x| (x - 0.7).signum() - 0.5,
                (0.0, 1.0),
                0.7,
                0.7,
                80,
            ),
        ];
        for (k, (value, slope, bracket, centre, want, most)) in cases.into_iter().enumerate() {
            count.set(0);
            let counted = |f: &dyn Fn(f64) -> f64, x: f64| {
                count.set(count.get() + 1);
                f(x)
            };
            let x = refine_min(
                |x| counted(value, x),
                |x| counted(slope, x),
                bracket,
                centre,
            );
            assert!((x - want).abs() < 6e-7, "case {k}: {x} vs {want}");
            assert!(count.get() <= most, "case {k}: {} evaluations", count.get());
        }
    }

    #[test]
    fn a_start_beyond_the_tread_part_solves_as_a_scan_does() {
        // A start handed on from a table of other profiles: contact points a node's
        // spacing or more outside this wheel's tread part (found on a worn wheel of
        // paper realization 1 whose split had moved 1 mm outwards; the bracket around
        // such a point was empty and the search panicked).
        let w = Profile::s1002();
        let settings = TableSettings::default();
        let rails =
            TrackRails::new(&Profile::uic60(), &TrackGeometry::default(), &settings).unwrap();
        let solver = Solver::new(&w, &w, rails, &Material::default(), &settings);
        let dy = w.dy_mm();
        for shift in [0.0, 3.0, 6.0] {
            let scanned = solver.solve(shift, Start::Roll(0.0)).unwrap();
            for (right, left) in [
                (
                    solver.right.tread_lo - 1.5 * dy,
                    solver.left.tread_lo - 1.5 * dy,
                ),
                (
                    solver.right.tread_hi + 2.0 * dy,
                    solver.left.tread_hi + 2.0 * dy,
                ),
            ] {
                let near = solver.solve(shift, Start::Near(0.0, right, left)).unwrap();
                // Both end on the roll iteration's tolerance, from different first
                // iterates.
                assert!(
                    (near.roll_rad - scanned.roll_rad).abs() < 1e-9,
                    "shift {shift}: roll {} against {}",
                    near.roll_rad,
                    scanned.roll_rad
                );
                for (a, b) in [(&near.right, &scanned.right), (&near.left, &scanned.left)] {
                    assert!(
                        (a.wheel_y_mm - b.wheel_y_mm).abs() < 1e-6,
                        "shift {shift}: contact at {} against {}",
                        a.wheel_y_mm,
                        b.wheel_y_mm
                    );
                }
            }
        }
    }

    #[test]
    fn flange_gaps_and_contacts_are_the_least_clearance_of_a_dense_scan() {
        // The table's flange entry against the least horizontal clearance over the
        // flange part sampled every micrometre, for a new flange (clear of the rail the
        // least clearance lies at the flange root, the end of the flange part) and one
        // hollowed 3 mm deep on its flank (least inside the flank at every shift).
        let w = Profile::s1002();
        let worn = s1002_with_flank_cut(3.0, -38.0, 6.0);
        let rail = Profile::uic60();
        let settings = TableSettings::default();
        // Least clearances at the flange root and inside the flank.
        let (mut at_root, mut inside) = (0, 0);
        for wheel in [&w, &worn] {
            let rails = TrackRails::new(&rail, &TrackGeometry::default(), &settings).unwrap();
            let solver = Solver::new(wheel, wheel, rails, &Material::default(), &settings);
            let side = &solver.right;
            let flange_lo = side.flange_lo.unwrap();
            for shift in [-10.0, -4.0, 0.0, 3.0, 5.5, 7.0, 9.0, 12.0] {
                let st = solver.solve(shift, Start::Roll(0.0)).unwrap();
                let (sp, cp) = st.roll_rad.sin_cos();
                let h = st.rise_mm;
                let n = ((side.tread_lo - flange_lo) / 1e-3) as usize;
                let (least, at) = (0..=n)
                    .map(|i| flange_lo + i as f64 * 1e-3)
                    .chain([side.tread_lo])
                    .map(|y| (solver.flange_clearance(side, shift, sp, cp, 0.0, h, y), y))
                    .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
                let got = st.right_flange;
                // The scan's micrometre spacing misses a minimum of curvature ≤ 1/mm by
                // ≤ 1.3e-7 mm, so the table's gap may be smaller by that; it may be larger
                // only by the gauge point's precision (one Newton step: ~1e-8 mm where
                // the gauge side flattens towards the rail's top).
                assert!(
                    got.gap_mm <= least + 1e-7 && got.gap_mm > least - 1e-6,
                    "shift {shift}: gap {} against the scan's {least}",
                    got.gap_mm
                );
                assert!(
                    (got.contact.wheel_y_mm - at).abs() < 0.02,
                    "shift {shift}: contact at {} against {at}",
                    got.contact.wheel_y_mm
                );
                if got.contact.wheel_y_mm == side.tread_lo {
                    at_root += 1;
                } else {
                    inside += 1;
                }
            }
        }
        // New S1002 clear of the rail up to ≈ 6 mm; the hollowed flank everywhere inside.
        assert!(
            at_root >= 4 && inside >= 8,
            "root {at_root}, inside {inside}"
        );
    }

    #[test]
    fn the_gauge_side_search_finds_the_binary_searchs_node_at_every_height() {
        // Heights on the band edges (where rounding could start the scan too high), on
        // the nodes, between them and at the ends, on both the standard and a coarse grid.
        for grid_mm in [0.1, 0.7] {
            let r = TrackRail::new(&Profile::uic60(), &TrackGeometry::default(), grid_mm).unwrap();
            let zs = r.z.values();
            let top = r.i_top;
            assert!(top > 20 && r.gauge_band_mm > 0.0, "top {top}");
            let mut heights: Vec<f64> = zs[..=top].to_vec();
            heights.extend((0..r.gauge_start.len()).map(|b| zs[0] + b as f64 * r.gauge_band_mm));
            heights.extend(zs[..top].windows(2).map(|p| 0.5 * (p[0] + p[1])));
            heights.extend([zs[0], zs[top], zs[0] - 1.0, zs[top] + 1.0]);
            for z in heights {
                let want = zs[..=top].partition_point(|&v| v < z);
                assert_eq!(r.first_node_at_or_above(z), want, "z = {z}, grid {grid_mm}");
            }
        }
    }

    fn state_at(t: &WheelsetContactTable, shift_mm: f64) -> WheelsetContactState {
        let i = ((shift_mm - t.first_shift_mm()) / t.step_mm()).round() as usize;
        t.states()[i]
    }

    #[test]
    fn centred_contact_lies_on_the_tread_and_flange_is_reached_between_5_and_8_mm() {
        let (t, r) = standard();
        let c = state_at(&t, 0.0);
        // On the tread: within 10 mm of the datum, shallow contact angle.
        assert!(c.right.wheel_y_mm.abs() < 10.0, "{}", c.right.wheel_y_mm);
        assert!(c.right.contact_angle_rad.abs() < 0.06);
        assert!(c.right.rail_y_mm.abs() < 10.0);
        assert!(c.right_flange.gap_mm > 3.0);
        let right = r.right_flange_contact_shift_mm.unwrap();
        let left = r.left_flange_contact_shift_mm.unwrap();
        assert!((5.0..=8.0).contains(&right), "right flange at {right} mm");
        assert!((-8.0..=-5.0).contains(&left), "left flange at {left} mm");
    }

    #[test]
    fn beyond_the_table_the_flange_gaps_close_with_the_shift_as_the_geometry_does() {
        // A table that ends at ±8 mm, where the flange on the side the wheelset moves to
        // already touches (it does from 5–8 mm), against the full ±12 mm table: past its
        // end the gaps go on closing mm for mm, as a rigid shift with the held roll and
        // tread contact makes them. The geometry itself closes the engaged gap at
        // 0.95–1 mm per mm there (the roll still changes a little), so the two agree to a
        // few hundredths of a mm over 4 mm; held gaps would be off by the whole shift
        // past the end, and a flange that touches only there would carry no more load
        // however far the wheelset went.
        let (full, _) = standard();
        let narrow_to = |end_mm: f64| {
            s1002_on_uic60(&TableSettings {
                first_shift_mm: -end_mm,
                last_shift_mm: end_mm,
                flange_engagement_mm: 0.0,
                ..TableSettings::default()
            })
            .0
        };
        let narrow = narrow_to(8.0);
        let mut worst: f64 = 0.0;
        for s in [8.5, 9.0, 10.0, 11.0, 12.0] {
            for shift in [s, -s] {
                let (a, b) = (narrow.lookup(shift), full.lookup(shift));
                let end = narrow.lookup(8.0_f64.copysign(shift));
                // The engaged side (right when moving right) against the geometry.
                let (closing, geometry, opening, end_opening) = if shift > 0.0 {
                    (
                        a.right_flange.gap_mm,
                        b.right_flange.gap_mm,
                        a.left_flange.gap_mm,
                        end.left_flange.gap_mm,
                    )
                } else {
                    (
                        a.left_flange.gap_mm,
                        b.left_flange.gap_mm,
                        a.right_flange.gap_mm,
                        end.right_flange.gap_mm,
                    )
                };
                worst = worst.max((closing - geometry).abs());
                assert!(opening > end_opening, "shift {shift}: the far gap opens");
                // The held contacts are the end sample's.
                assert_eq!(a.right.wheel_y_mm, end.right.wheel_y_mm);
                assert_eq!(a.roll_rad, end.roll_rad);
                // The gaps move by exactly the shift past the end.
                let past = shift - 8.0_f64.copysign(shift);
                assert!((a.right_flange.gap_mm - (end.right_flange.gap_mm - past)).abs() < 1e-12);
                assert!((a.left_flange.gap_mm - (end.left_flange.gap_mm + past)).abs() < 1e-12);
            }
        }
        assert!(worst < 0.05, "extrapolated engaged gaps off by {worst} mm");
        // A table ending before the flange touches still engages it past its end.
        let short = narrow_to(4.0);
        assert!(short.lookup(8.0).right_flange.gap_mm < 0.0);
        assert!(short.lookup(-8.0).left_flange.gap_mm < 0.0);
        assert!(short.lookup(f64::NAN).right_flange.gap_mm.is_finite());
    }

    /// A worn pair with two-point contacts: S1002 with a 3 mm flank cut on the left,
    /// new on the right, on UIC60.
    fn worn_pair_table(previous: Option<&WheelsetContactTable>) -> WheelsetContactTable {
        build_table_after(
            &s1002_with_flank_cut(3.0, -38.0, 6.0),
            &Profile::s1002(),
            &Profile::uic60(),
            &TrackGeometry::default(),
            &Material::default(),
            &TableSettings::default(),
            previous,
        )
        .unwrap()
    }

    #[test]
    fn a_table_solves_its_samples_when_read_and_the_order_and_threads_change_no_bit() {
        let reference = worn_pair_table(None);
        assert_eq!(
            reference.solved_count(),
            2,
            "the ends only, for the widening"
        );
        let all = reference.states();
        assert_eq!(reference.solved_count(), reference.len());
        // Read from the far end inwards on two threads at once, lookups between samples.
        let other = worn_pair_table(None);
        let n = other.len();
        std::thread::scope(|sc| {
            for t in 0..2 {
                let other = &other;
                sc.spawn(move || {
                    for i in (0..n - 1).rev().filter(|i| i % 2 == t) {
                        let shift = other.first_shift_mm() + (i as f64 + 0.5) * other.step_mm();
                        other.lookup(shift);
                    }
                });
            }
        });
        assert_eq!(other.states(), all, "bit for bit");
        // Started from a table of other profiles (every sample's roll and contact
        // points a step of wear away): the same samples, except where a flat, conformal
        // gap leaves the minimiser ill-determined (this flank cut hugging the gauge
        // corner in deep flange overlap beyond −11 mm: ≤ 0.05 mm in contact points and
        // gaps, 4e-5 rad in roll).
        let from = build_table(
            &s1002_with_flank_cut(2.9, -38.0, 6.0),
            &Profile::s1002(),
            &Profile::uic60(),
            &TrackGeometry::default(),
            &Material::default(),
            &TableSettings::default(),
        )
        .unwrap();
        from.states();
        let started = worn_pair_table(Some(&from));
        let (mut worst_mm, mut worst_rad, mut same) = (0.0f64, 0.0f64, 0);
        for (p, q) in started.states().iter().zip(&all) {
            let mm = [
                (p.left.wheel_y_mm, q.left.wheel_y_mm),
                (p.right.wheel_y_mm, q.right.wheel_y_mm),
                (p.left.rolling_radius_mm, q.left.rolling_radius_mm),
                (p.right_flange.gap_mm, q.right_flange.gap_mm),
                (p.left_flange.gap_mm, q.left_flange.gap_mm),
            ]
            .iter()
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
            let rad = (p.roll_rad - q.roll_rad).abs();
            same += usize::from(mm < 1e-6 && rad < 1e-9);
            worst_mm = worst_mm.max(mm);
            worst_rad = worst_rad.max(rad);
        }
        assert!(
            worst_mm < 0.1 && worst_rad < 1e-4,
            "{worst_mm} mm, {worst_rad} rad"
        );
        assert!(same * 10 > 9 * all.len(), "{same} of {} samples", all.len());
    }

    #[test]
    fn a_start_is_handed_on_over_tables_that_did_not_solve_its_sample() {
        // Table a solves samples 100..=110 (and its ends, for the widening); b is built
        // after a and solves none of the middle; c after b.
        let a = worn_pair_table(None);
        let n = a.len();
        for i in 100..=110 {
            a.state(i);
        }
        let b = worn_pair_table(Some(&a));
        let c = worn_pair_table(Some(&b));
        assert_eq!((b.len(), c.len()), (n, n));
        for i in 3..n - 3 {
            let solved_by_a = (100..=110).contains(&i);
            assert_eq!(a.solved_start(i).is_some(), solved_by_a, "sample {i}");
            // b's own start: a's solution at the same shift, else at the nearest solved
            // shift within two samples (the lower where two are as near).
            let expected = match i {
                100..=110 => a.solved_start(i),
                98 | 99 => a.solved_start(100),
                111 | 112 => a.solved_start(110),
                _ => None,
            };
            assert_eq!(b.solved_start(i), None, "b solved sample {i}");
            assert_eq!(b.start_after(i), expected, "sample {i}");
            // c inherits b's starts as they are: a start is never handed on to a shift
            // farther than two samples from the one it was solved at.
            assert_eq!(c.start_after(i), expected, "sample {i} of c");
        }
        // And a solve from a handed-on start is the solve from a's own (the same
        // roll and points), bit for bit: b's and c's sample 105 are a's table's
        // started from a.
        let from_a = worn_pair_table(Some(&a));
        assert_eq!(c.state(105), from_a.state(105));
        assert_eq!(c.state(112), from_a.state(112));
        // The mirror image hands on the mirrored start.
        let m = b.mirrored().expect("the pair's table is symmetric");
        let (roll, right, left) = b.start_after(105).unwrap();
        assert_eq!(m.start_after(n - 1 - 105), Some((-roll, left, right)));
    }

    #[test]
    fn a_table_widens_until_thinned_flanges_are_engaged_at_its_ends() {
        // New S1002: engaged 5.7 mm deep at ±12 mm, the range stays.
        let (new, _) = standard();
        assert_eq!((new.first_shift_mm(), new.last_shift_mm()), (-12.0, 12.0));
        // Both flanks cut back by a smooth band up to 12 mm deep at y = −40 mm (the
        // radius decrement of a flank near the end of its life, README Fig. 8), which
        // thins the flange by a few mm: its contact moves out past 12 mm.
        let thin = s1002_with_flank_cut(12.0, -40.0, 5.0);
        let build = |settings: &TableSettings| on_uic60(&thin, settings).0;
        let kept = build(&TableSettings {
            flange_engagement_mm: 0.0,
            ..TableSettings::default()
        });
        let end = kept.states()[kept.states().len() - 1];
        assert!(
            end.right_flange.gap_mm > -3.0,
            "{}",
            end.right_flange.gap_mm
        );
        let wide = build(&TableSettings::default());
        let last = wide.last_shift_mm();
        assert!(last > 12.0 && last <= 30.0, "{last}");
        assert!((wide.first_shift_mm() + last).abs() < 1e-9, "symmetric");
        let (lo, hi) = (wide.states()[0], wide.states()[wide.states().len() - 1]);
        assert!(hi.right_flange.gap_mm <= -3.0, "{}", hi.right_flange.gap_mm);
        assert!(lo.left_flange.gap_mm <= -3.0, "{}", lo.left_flange.gap_mm);
        // Inside the old range the widening keeps the samples it has solved, bit for bit.
        let k = ((-12.0 - wide.first_shift_mm()) / wide.step_mm()).round() as usize;
        assert_eq!(&wide.states()[k..k + kept.states().len()], kept.states());
        // And the samples it adds are those of a table built over the wide range at once
        // (to the rounding of the shifts, origin + j·step against first + i·step).
        let direct = build(&TableSettings {
            first_shift_mm: wide.first_shift_mm(),
            last_shift_mm: last,
            flange_engagement_mm: 0.0,
            ..TableSettings::default()
        });
        assert_eq!(direct.states().len(), wide.states().len());
        for (a, b) in wide.states().iter().zip(direct.states()) {
            for (x, y) in [
                (a.right.wheel_y_mm, b.right.wheel_y_mm),
                (a.left.rolling_radius_mm, b.left.rolling_radius_mm),
                (a.right_flange.gap_mm, b.right_flange.gap_mm),
                (a.left_flange.gap_mm, b.left_flange.gap_mm),
                (a.roll_rad * 1e3, b.roll_rad * 1e3),
                (a.rise_mm, b.rise_mm),
            ] {
                assert!((x - y).abs() < 1e-6, "{x} vs {y}");
            }
        }
        assert!(wide.mirrored().is_some());
    }

    #[test]
    fn contact_point_is_where_wheel_and_rail_slopes_match() {
        // Rigid tangency: the contact angle (rail slope in track axes) equals the wheel
        // profile's slope turned by the wheelset roll.
        let (t, _) = standard();
        let w = Profile::s1002();
        for s in [-4.0, -1.0, 0.0, 2.5, 4.0] {
            let st = state_at(&t, s);
            let wheel_angle = (-w.slope_at(st.right.wheel_y_mm)).atan() + st.roll_rad;
            assert!(
                (st.right.contact_angle_rad - wheel_angle).abs() < 2e-3,
                "shift {s}: contact angle {} wheel {}",
                st.right.contact_angle_rad,
                wheel_angle
            );
            let r = 460.0 + w.height_at(st.right.wheel_y_mm);
            assert!((st.right.rolling_radius_mm - r).abs() < 1e-9);
        }
    }

    #[test]
    fn tables_are_mirror_symmetric_left_at_s_equals_right_at_minus_s() {
        let (t, r) = standard();
        let tol = 1e-4;
        for k in 0..=120 {
            let s = k as f64 * 0.1;
            let (p, m) = (state_at(&t, s), state_at(&t, -s));
            for (a, b) in [
                (p.left.wheel_y_mm, m.right.wheel_y_mm),
                (p.left.rail_y_mm, m.right.rail_y_mm),
                (p.left.rolling_radius_mm, m.right.rolling_radius_mm),
                (p.left.contact_angle_rad, m.right.contact_angle_rad),
                (p.left_flange.gap_mm, m.right_flange.gap_mm),
                (
                    p.left_flange.contact.contact_angle_rad,
                    m.right_flange.contact.contact_angle_rad,
                ),
                (p.roll_rad, -m.roll_rad),
                (p.rise_mm, m.rise_mm),
            ] {
                assert!((a - b).abs() < tol, "shift {s}: {a} vs {b}");
            }
        }
        assert!(
            (r.left_flange_contact_shift_mm.unwrap() + r.right_flange_contact_shift_mm.unwrap())
                .abs()
                < 1e-3
        );
    }

    /// Per sample of a table built for `left` and `right` on UIC60: how far (mm) the
    /// gap at each reported tread contact lies above the lowest gap of a 5 µm scan
    /// of its tread part at the sample's roll, and how far those lowest gaps of the
    /// two wheels are from balancing; the worst of each over the table, with its shift.
    fn tread_contacts_against_a_dense_scan(
        left: &Profile,
        right: &Profile,
    ) -> ((f64, f64), (f64, f64)) {
        let rail = Profile::uic60();
        let settings = TableSettings::default();
        let track = TrackGeometry::default();
        let table =
            build_table(left, right, &rail, &track, &Material::default(), &settings).unwrap();
        let rails = TrackRails::new(&rail, &track, &settings).unwrap();
        let solver = Solver::new(left, right, rails, &Material::default(), &settings);
        let (mut above, mut unbalanced) = ((0.0f64, 0.0), (0.0f64, 0.0));
        for (i, st) in table.states().iter().enumerate() {
            let s = table.first_shift_mm() + i as f64 * table.step_mm();
            let (sp, cp) = st.roll_rad.sin_cos();
            let lowest = |w: &WheelSide| {
                let n = ((w.tread_hi - w.tread_lo) / 0.005).floor() as usize;
                (0..=n)
                    .map(|k| solver.gap(w, s, sp, cp, 0.0, w.tread_lo + k as f64 * 0.005))
                    .fold(f64::INFINITY, f64::min)
            };
            let (lr, ll) = (lowest(&solver.right), lowest(&solver.left));
            let gr = solver.gap(&solver.right, s, sp, cp, 0.0, st.right.wheel_y_mm);
            let gl = solver.gap(&solver.left, s, sp, cp, 0.0, st.left.wheel_y_mm);
            let worst = (gr - lr).max(gl - ll);
            if worst > above.0 {
                above = (worst, s);
            }
            if (lr - ll).abs() > unbalanced.0 {
                unbalanced = ((lr - ll).abs(), s);
            }
        }
        (above, unbalanced)
    }

    #[test]
    fn tread_contacts_are_the_lowest_points_of_a_dense_scan() {
        // Worn wheels of the built-in line (`simulate --line --profiles-out`, model
        // revision 9: the leading right wheel after 30 steps, the leading left one
        // after 60), as a pair and each beside a new wheel. Their flange roots fall
        // towards the gauge corner, where the gap dips between the scan's 1 mm nodes;
        // revision 9 reported contacts 0.14–0.17 mm above the lowest point there.
        let worn = [
            (
                "line_step30_ws0_right",
                include_str!("testdata/line_step30_ws0_right.csv"),
            ),
            (
                "line_step60_ws0_left",
                include_str!("testdata/line_step60_ws0_left.csv"),
            ),
        ];
        for (name, text) in worn {
            let w = crate::profile::readers::parse_csv(
                name,
                text,
                ProfileKind::Wheel,
                &Default::default(),
            )
            .unwrap();
            for (left, right) in [(&w, &w), (&w, &Profile::s1002())] {
                let ((above, at), (unbalanced, at_b)) =
                    tread_contacts_against_a_dense_scan(left, right);
                // The solver's tolerances are ~1e-9 mm; a flat, conformal gap leaves
                // two lowest points within ~2e-4 mm of each other.
                assert!(
                    above < 1e-3,
                    "{name}: contact {above} mm above the lowest at {at} mm"
                );
                assert!(
                    unbalanced < 1e-3,
                    "{name}: lowest gaps {unbalanced} mm apart at {at_b} mm"
                );
            }
        }
    }

    #[test]
    fn tables_on_rails_made_once_are_the_tables_that_resample_their_own() {
        let rail = Profile::uic60();
        let track = TrackGeometry::default();
        let settings = TableSettings::default();
        let material = Material::default();
        let rails = TrackRails::new(&rail, &track, &settings).unwrap();
        let new = Profile::s1002();
        let worn = s1002_with_flank_cut(3.0, -38.0, 6.0);
        for (l, r) in [(&new, &new), (&new, &worn), (&worn, &new)] {
            let own = build_table(l, r, &rail, &track, &material, &settings).unwrap();
            let shared = build_table_on(&rails, l, r, &material, &settings, None).unwrap();
            // Equality of tables compares every sample's state, bit for bit.
            assert_eq!(own, shared);
        }
        // Tables on another rail grid than the rails were resampled on are refused.
        let finer = TableSettings {
            rail_grid_mm: 0.025,
            ..settings.clone()
        };
        let e = build_table_on(&rails, &new, &new, &material, &finer, None).unwrap_err();
        assert!(e.to_string().contains("rail_grid_mm"), "{e}");
        // A wheel where the rail belongs is refused as before.
        let e = TrackRails::new(&new, &track, &settings).err().unwrap();
        assert!(e.to_string().contains("s1002"), "{e}");
    }

    #[test]
    fn the_swapped_wheelsets_table_is_the_mirror_image_of_the_built_one() {
        // Two different wheels: S1002 and one with a 0.4 mm hollow on its tread. The
        // reversed vehicle needs (b, a) for every (a, b); the mirror must give it.
        let a = Profile::s1002();
        let z: Vec<f64> = (0..a.len())
            .map(|i| {
                let u = (a.y0_mm() + i as f64 * a.dy_mm() - 5.0) / 12.0;
                a.z_mm()[i]
                    - if u.abs() < 1.0 {
                        0.4 * (1.0 - u * u).powi(2)
                    } else {
                        0.0
                    }
            })
            .collect();
        let b = a.with_heights(z).unwrap();
        let build = |l: &Profile, r: &Profile| {
            build_table(
                l,
                r,
                &Profile::uic60(),
                &TrackGeometry::default(),
                &Material::default(),
                &TableSettings::default(),
            )
            .unwrap()
        };
        let (ab, ba) = (build(&a, &b), build(&b, &a));
        let m = ab.mirrored().unwrap();
        assert_eq!(m.mirrored().unwrap(), ab, "mirroring twice is the identity");
        assert_eq!(
            (m.first_shift_mm(), m.step_mm()),
            (ba.first_shift_mm(), ba.step_mm())
        );
        // The solver itself is left/right symmetric to the tolerance of the symmetry
        // test above (its iterations start from mirrored guesses).
        let tol = 1e-4;
        let mut worst = 0.0f64;
        for (p, q) in m.states().iter().zip(ba.states()) {
            for (x, y) in [
                (p.left.wheel_y_mm, q.left.wheel_y_mm),
                (p.right.wheel_y_mm, q.right.wheel_y_mm),
                (p.left.rolling_radius_mm, q.left.rolling_radius_mm),
                (p.right.contact_angle_rad, q.right.contact_angle_rad),
                (p.left.b_mm_per_cbrt_n, q.left.b_mm_per_cbrt_n),
                (p.left_flange.gap_mm, q.left_flange.gap_mm),
                (
                    p.right_flange.contact.wheel_y_mm,
                    q.right_flange.contact.wheel_y_mm,
                ),
                (p.roll_rad, q.roll_rad),
                (p.rise_mm, q.rise_mm),
            ] {
                worst = worst.max((x - y).abs());
            }
        }
        assert!(worst < tol, "largest difference {worst}");
        // The conformal bands' middles too, to the reach's bisection (0.008 mm): the
        // mirror keeps them in each wheel's own coordinates.
        let mut offsets = 0.0f64;
        let mut cut = 0;
        for (p, q) in m.states().iter().zip(ba.states()) {
            for (x, y) in [
                (p.left.band_offset_mm, q.left.band_offset_mm),
                (p.right.band_offset_mm, q.right.band_offset_mm),
            ] {
                offsets = offsets.max((x - y).abs());
                cut += usize::from(y != 0.0);
            }
        }
        assert!(cut > 0, "no conformal band to compare");
        assert!(offsets < 0.01, "band middles differ by {offsets} mm");
        // And the two wheels really differ, so the test can tell a swap from none.
        let centred = |t: &WheelsetContactTable| state_at(t, 0.0);
        assert!((centred(&ab).left.wheel_y_mm - centred(&ab).right.wheel_y_mm).abs() > 0.5);
        // An asymmetric shift range has no mirror on the same grid.
        let lopsided = TableSettings {
            first_shift_mm: -10.0,
            ..TableSettings::default()
        };
        let t = build_table(
            &a,
            &b,
            &Profile::uic60(),
            &TrackGeometry::default(),
            &Material::default(),
            &lopsided,
        )
        .unwrap();
        assert!(t.mirrored().is_none());
    }

    #[test]
    fn flange_contact_sits_on_the_70_degree_flank_once_the_flange_overlaps() {
        let (t, _) = standard();
        let st = state_at(&t, 9.0);
        assert!(st.right_flange.gap_mm < 0.0);
        // S1002 flank section E: slope 2.7475, atan = 1.2218 rad; roll adds ~1 mrad.
        let d = st.right_flange.contact.contact_angle_rad;
        assert!((d - 1.2218).abs() < 0.03, "flange contact angle {d}");
        assert!(st.right_flange.contact.wheel_y_mm < -38.0);
        // The tread entry stays on the tread side of the flange root.
        assert!(st.right.wheel_y_mm > -34.0 && st.right.contact_angle_rad < 0.5);
        // Rising the wheelset towards the flange: rise grows, right wheel raised.
        assert!(st.rise_mm > 0.5 && st.roll_rad > 0.0);
    }

    #[test]
    fn contact_jumps_of_s1002_on_uic60_are_reported_symmetrically() {
        let (_, r) = standard();
        assert!(!r.jumps.is_empty());
        let right: Vec<_> = r.jumps.iter().filter(|j| j.side == Side::Right).collect();
        let left: Vec<_> = r.jumps.iter().filter(|j| j.side == Side::Left).collect();
        assert_eq!(right.len(), left.len());
        for j in right {
            // A jump of the tread contact towards the flange as the shift grows.
            assert!(j.to_wheel_y_mm < j.from_wheel_y_mm - 1.0);
        }
    }

    #[test]
    fn hertz_and_kalker_data_are_attached_to_every_tread_contact() {
        let (t, _) = standard();
        for st in t.states() {
            for c in [st.left, st.right] {
                assert!(c.a_mm_per_cbrt_n > 0.0 && c.b_mm_per_cbrt_n > 0.0);
                assert!(c.c11 > 2.0 && c.c22 > 2.0 && c.c23 > 0.0);
            }
        }
        // Centred: wheel R 460, rail crown convex, tread slightly concave — Hertz with
        // the same curvatures directly.
        let c = state_at(&t, 0.0).right;
        let a = 0.5 * c.contact_angle_rad.cos() / (c.rolling_radius_mm * 1e-3);
        let b = 0.5 * (c.wheel_curvature_per_mm + c.rail_curvature_per_mm) * 1e3;
        let e = hertz_ellipse(1.0, a, b, Material::default().e_star_pa()).unwrap();
        assert!((e.a_m * 1e3 - c.a_mm_per_cbrt_n).abs() < 1e-12);
    }

    fn hertz_data(share: f64) -> HertzData {
        let m = Material::default();
        HertzData {
            e_star_pa: m.e_star_pa(),
            poisson: m.poisson,
            share,
            load_n: 56e3,
        }
    }

    /// A tread contact at y = 0 whose wheel is the rail crown's mirror (R 300 mm).
    fn conformal_contact() -> WheelContact {
        WheelContact {
            rolling_radius_mm: 460.0,
            wheel_curvature_per_mm: -1.0 / 300.0,
            rail_curvature_per_mm: 1.0 / 300.0,
            ..Default::default()
        }
    }

    #[test]
    fn a_conformal_contact_is_cut_to_the_band_where_the_surfaces_touch() {
        // The wheel hugs the R 300 mm crown over ±10 mm and runs on along its tangents,
        // which part from the circle by d²/(2R) at d mm past the band's edge; so the
        // surfaces are closer than the depth ε·δ out to 10 + √(2R·ε·δ) mm on each side.
        // Hertz alone (B → 0) spreads the contact over metres.
        let rise = |y: f64| {
            let d = (y.abs() - 10.0).max(0.0);
            d * d / 600.0
        };
        let wheel = Profile::s1002();
        let mut hertz = conformal_contact();
        attach_hertz_kalker(&mut hertz, &hertz_data(0.0), rise, &wheel);
        let mut cut = conformal_contact();
        attach_hertz_kalker(&mut cut, &hertz_data(0.55), rise, &wheel);
        let n13 = 56e3f64.cbrt();
        let a_curv = 0.5 / 0.46;
        let e =
            hertz_ellipse(56e3, a_curv, 1e-4 * a_curv, Material::default().e_star_pa()).unwrap();
        let expected = 10.0 + (600.0 * 0.55 * e.approach_m * 1e3).sqrt();
        let got = cut.b_mm_per_cbrt_n * n13;
        assert!(
            (got - expected).abs() < 0.02,
            "cut half-width {got} mm, expected {expected}"
        );
        assert!(hertz.b_mm_per_cbrt_n * n13 > 20.0 * expected);
        // Same area: the load is carried by the same mean pressure.
        let area = |c: &WheelContact| c.a_mm_per_cbrt_n * c.b_mm_per_cbrt_n;
        assert!((area(&cut) / area(&hertz) - 1.0).abs() < 1e-12);
        // Kalker's coefficients follow the new, far less slender shape.
        let shape = |c: &WheelContact| c.a_mm_per_cbrt_n / c.b_mm_per_cbrt_n;
        assert!(shape(&cut) > 100.0 * shape(&hertz));
        assert!(cut.c11 > hertz.c11);
        assert_eq!(cut.band_offset_mm, 0.0);
        // A band hugging the crown only on the contact's +y side (out to 8 mm) is
        // centred there: [y − √(2Rεδ), y + 8 + √(2Rεδ)].
        let one_sided = |y: f64| {
            let d = if y < 0.0 { -y } else { (y - 8.0).max(0.0) };
            d * d / 600.0
        };
        let mut c = conformal_contact();
        attach_hertz_kalker(&mut c, &hertz_data(0.55), one_sided, &wheel);
        let edge = expected - 10.0;
        let half = c.b_mm_per_cbrt_n * n13;
        assert!((half - (edge + 4.0)).abs() < 0.02, "{half}");
        assert!(
            (c.band_offset_mm - 4.0).abs() < 0.02,
            "{}",
            c.band_offset_mm
        );
    }

    #[test]
    fn a_non_conformal_contact_keeps_its_hertz_ellipse() {
        // A flat tread on the R 300 mm crown: the gap is y²/600 mm, the surfaces are
        // closer than ε·δ only inside Hertz's own ellipse, so nothing is cut.
        let rise = |y: f64| y * y / 600.0;
        let c0 = WheelContact {
            rolling_radius_mm: 460.0,
            rail_curvature_per_mm: 1.0 / 300.0,
            ..Default::default()
        };
        let (mut hertz, mut cut) = (c0, c0);
        attach_hertz_kalker(&mut hertz, &hertz_data(0.0), rise, &Profile::s1002());
        attach_hertz_kalker(&mut cut, &hertz_data(0.55), rise, &Profile::s1002());
        assert_eq!(hertz, cut);
        assert!(hertz.b_mm_per_cbrt_n > 0.0);
    }

    #[test]
    fn new_s1002_keeps_its_hertz_contacts_except_the_tread_point_at_the_flange_root() {
        let cut = standard().0;
        let hertz = s1002_on_uic60(&TableSettings {
            conformal_penetration_share: 0.0,
            ..Default::default()
        })
        .0;
        let n13 = 56e3f64.cbrt();
        for (i, (c, h)) in cut.states().iter().zip(hertz.states()).enumerate() {
            let shift = cut.first_shift_mm() + i as f64 * cut.step_mm();
            assert_eq!(c.right_flange, h.right_flange, "flange at {shift} mm");
            assert_eq!(c.left_flange, h.left_flange, "flange at {shift} mm");
            if shift.abs() <= 8.5 {
                assert_eq!((c.left, c.right), (h.left, h.right), "treads at {shift} mm");
            }
        }
        // With the flange on the rail the right tread contact sits at the flange root,
        // where the root's concave arc meets the rail's crown nearly conformally: Hertz
        // spreads it over ±200 mm, the surfaces touch over ±12 mm.
        let (c, h) = (state_at(&cut, 10.0).right, state_at(&hertz, 10.0).right);
        assert!(c.wheel_y_mm < -32.0);
        assert!(h.b_mm_per_cbrt_n * n13 > 100.0, "{h:?}");
        let half = c.b_mm_per_cbrt_n * n13 * c.contact_angle_rad.cos();
        assert!(half > 3.0 && half < 15.0, "{c:?}");
    }

    #[test]
    fn pure_cone_conicity_is_its_slope_plus_the_roll_effect() {
        // A cone F = −tan λ·y: the wheel contact moves by the shift plus r0·φ (the
        // contact points lie r0 below the rolling axle) with φ ≈ λ·y/l, so
        // Δr = 2λy·(1 + r0·λ/l) (Wickens, Fundamentals of Rail Vehicle Dynamics §2.4,
        // knife-edge limit); the R80 rail shoulder adds its own ≈2 % contact travel.
        let tan_l = 0.05;
        let pts: Vec<[f64; 2]> = (0..=130)
            .map(|i| {
                let y = -70.0 + i as f64;
                [y, -tan_l * y]
            })
            .collect();
        let cone = Profile::from_points(
            ProfileKind::Wheel,
            "cone",
            &pts,
            &ProfileSettings::default(),
        )
        .unwrap();
        let settings = TableSettings {
            first_shift_mm: -6.0,
            last_shift_mm: 6.0,
            ..Default::default()
        };
        let (t, r) = build_table_with_report(
            &cone,
            &cone,
            &Profile::uic60(),
            &TrackGeometry::default(),
            &Material::default(),
            &settings,
        )
        .unwrap();
        let knife_edge = tan_l * (1.0 + 460.0 * tan_l / 750.0);
        for a in [1.0, 3.0, 5.0] {
            let l = equivalent_conicity(&t, a).unwrap();
            assert!((l - knife_edge).abs() < 0.03 * tan_l, "amplitude {a}: {l}");
        }
        assert!(r.jumps.is_empty());
        assert_eq!(state_at(&t, 0.0).right_flange.gap_mm, NO_FLANGE_GAP_MM);
        // Without a flange there is nothing to close past the table's ends either.
        assert_eq!(t.lookup(30.0).right_flange.gap_mm, NO_FLANGE_GAP_MM);
        assert_eq!(t.lookup(-30.0).left_flange.gap_mm, NO_FLANGE_GAP_MM);
        let _ = rolling_radius_difference_mm(&t, 1.0);
    }

    #[test]
    fn s1002_on_uic60_conicity_at_3_mm_is_in_the_published_range() {
        // Published equivalent conicities of new S1002 on UIC60 1:40 at 1435 mm lie
        // around 0.15–0.2 for 3 mm (e.g. Polach, VSD 44 (2006)); the bound allows the
        // spread between contact models.
        let (t, _) = standard();
        let l = equivalent_conicity(&t, 3.0).unwrap();
        assert!((0.1..=0.25).contains(&l), "conicity {l}");
        assert!(equivalent_conicity(&t, 13.0).is_err());
    }

    #[test]
    fn yaw_moves_the_flange_by_its_lead_less_the_axle_contraction() {
        let w = Profile::s1002();
        let rail = Profile::uic60();
        let k = 1e-3;
        let mk = |k: f64| {
            build_table(
                &w,
                &w,
                &rail,
                &TrackGeometry::default(),
                &Material::default(),
                &TableSettings {
                    first_shift_mm: 0.0,
                    last_shift_mm: 9.0,
                    step_mm: 0.5,
                    yaw_rad_per_mm: k,
                    ..Default::default()
                },
            )
            .unwrap()
        };
        let (straight, yawed) = (mk(0.0), mk(k));
        let s = 8.0;
        let f = straight.lookup(s).right_flange;
        let psi: f64 = k * s;
        // The flank contact leads by x = R·tan δ·ψ: there the circle sits R·tan δ·ψ²
        // nearer the rail but R·tan²δ·ψ²/2 higher, where the 70° gauge face is
        // R·tan δ·ψ²/2 further: net R·tan δ·ψ²/2. The flange circle's lateral place
        // contracts by (datum + y)(1 − cos ψ).
        let lead =
            0.5 * f.contact.rolling_radius_mm * f.contact.contact_angle_rad.tan() * psi * psi;
        let contraction = (750.0 + f.contact.wheel_y_mm) * (1.0 - psi.cos());
        let expected = lead - contraction;
        let change = f.gap_mm - yawed.lookup(s).right_flange.gap_mm;
        assert!(expected > 0.01);
        assert!(
            (change - expected).abs() < 0.3 * expected,
            "gap change {change} expected {expected}"
        );
    }

    #[test]
    fn wheels_and_rails_in_the_wrong_places_are_refused() {
        let w = Profile::s1002();
        let r = Profile::uic60();
        let e = build_table(
            &r,
            &w,
            &r,
            &TrackGeometry::default(),
            &Material::default(),
            &TableSettings::default(),
        );
        assert!(matches!(e, Err(GeometryError::WrongKind { .. })));
        let e = build_table(
            &w,
            &w,
            &r,
            &TrackGeometry::default(),
            &Material::default(),
            &TableSettings {
                step_mm: 0.0,
                ..Default::default()
            },
        );
        assert!(matches!(
            e,
            Err(GeometryError::BadSetting {
                field: "step_mm",
                ..
            })
        ));
    }
}
