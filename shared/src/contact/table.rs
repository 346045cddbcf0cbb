//! Contact tables: the rigid contact geometry of one wheelset, sampled against its
//! lateral shift relative to the track, with the load-independent Hertz and Kalker
//! quantities attached. Built once per wear step (see [`super::geometry`]); looked up by
//! linear interpolation in the integrator's hot path.
//!
//! Conventions (used by every module that reads a table):
//! - Track axes: x in the direction of travel, y lateral positive to the **right** as
//!   seen in the direction of travel, z vertical positive **up**.
//! - The wheelset's lateral shift is positive towards the right rail.
//! - Each wheel reports positions in its own profile coordinates (mm from its tread
//!   datum, flange side negative), so a centred symmetric wheelset gives the same
//!   `wheel_y_mm` on both wheels; each rail likewise in its own coordinates (mm from
//!   its crown centre, gauge side negative).
//! - `contact_angle_rad` is positive when the contact plane rises towards the flange
//!   (tread ≈ 0.02–0.05 rad, flange flank ≈ 1.1–1.2 rad). The rail's normal force on
//!   the right wheel then has the lateral component −N·sin δ (towards the track
//!   centre) and on the left wheel +N·sin δ.
//! - Curvatures are transverse (in the y–z plane of the profile), in 1/mm, positive
//!   for a convex surface (rail crown, wheel flange root is concave: negative).

pub use crate::contact::slopes::TableAt;
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex, OnceLock};

use super::geometry::NO_FLANGE_GAP_MM;

/// Contact of one wheel on its rail at one lateral shift of the wheelset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WheelContact {
    /// Contact point on the wheel, mm in the wheel's own profile coordinates.
    pub wheel_y_mm: f64,
    /// Contact point on the rail, mm in the rail's own profile coordinates.
    pub rail_y_mm: f64,
    /// Rolling radius at the contact point, mm.
    pub rolling_radius_mm: f64,
    /// Contact angle, rad (sign convention in the module docs).
    pub contact_angle_rad: f64,
    /// Transverse curvature of the wheel profile at the contact, 1/mm (convex > 0).
    pub wheel_curvature_per_mm: f64,
    /// Transverse curvature of the rail profile at the contact, 1/mm (convex > 0).
    pub rail_curvature_per_mm: f64,
    /// Hertz semi-axis along the rolling direction for a normal load of 1 N, mm;
    /// the semi-axes scale with N^(1/3).
    pub a_mm_per_cbrt_n: f64,
    /// Hertz semi-axis across the rolling direction for 1 N, mm.
    pub b_mm_per_cbrt_n: f64,
    /// Where a conformal contact's band is centred on the wheel, relative to the
    /// contact point, mm (0 for a Hertz contact; see `TableSettings::
    /// conformal_penetration_share`).
    pub band_offset_mm: f64,
    /// Kalker's linear creep coefficients for this ellipse's a/b (dimensionless).
    pub c11: f64,
    pub c22: f64,
    pub c23: f64,
    pub c33: f64,
}

/// Flange contact candidate of one wheel: the point where its flange would touch the
/// gauge face, and how far it still is from touching.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FlangeContact {
    /// Lateral clearance left before the flange touches, mm; negative = penetration
    /// of the rigid profiles (the elastic flange connection then carries load).
    pub gap_mm: f64,
    /// The contact itself (position, angle, curvatures, Hertz and Kalker data).
    pub contact: WheelContact,
}

/// Everything the dynamics needs of the wheelset at one lateral shift.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WheelsetContactState {
    /// Tread contact of the left and right wheel.
    pub left: WheelContact,
    pub right: WheelContact,
    /// Flange candidates of the left and right wheel.
    pub left_flange: FlangeContact,
    pub right_flange: FlangeContact,
    /// Wheelset roll angle, rad, positive when the right wheel is raised.
    pub roll_rad: f64,
    /// Vertical rise of the wheelset centre against the centred position, mm.
    pub rise_mm: f64,
}

/// A contact table: states sampled on an equidistant grid of lateral shifts. A table
/// that [`super::geometry::build_table`] makes solves each sample when it is first read
/// (the section runs of a wear step read 40–58 % of them; of the flange contacts, which
/// only an engaged flange needs, fewer), and the value does not depend
/// on which were read before or by which thread: each sample is solved from the same
/// start whenever it is solved ([`super::geometry`]). Clones and the
/// [`Self::mirrored`] table share the solved samples.
#[derive(Clone)]
pub struct WheelsetContactTable {
    first_shift_mm: f64,
    step_mm: f64,
    /// 1/step_mm: every lookup multiplies by it (its position and slopes).
    inv_step_mm: f64,
    samples: Arc<Samples>,
    /// Reads sample n − 1 − i of `samples` for sample i, with left and right exchanged
    /// and the roll reversed (the swapped wheelset's table).
    mirrored: bool,
}

/// Solves the sample at a grid index of a lazily solved table.
pub(crate) trait SampleSolver: Send + Sync {
    fn solve(&self, index: usize) -> Result<SolvedSample, String>;

    /// The flange contact of side `side` (0 left, 1 right) that a solve left open.
    /// Only solvers that leave some open need it.
    fn flange_contact(&self, _side: usize, _open: &OpenFlanges) -> WheelContact {
        WheelContact::default()
    }

    /// Where the solve of sample `index` starts: its roll and right and left tread
    /// contact points, if it starts from another table's (None: from a scan).
    fn start(&self, _index: usize) -> Option<(f64, f64, f64)> {
        None
    }
}

/// A solved sample: its state, whose flange contacts (not their gaps) may be left to
/// [`SampleSolver::flange_contact`], made when a run first reads them. The dynamics
/// reads a flange contact only where the flange is engaged, a few samples in ten of
/// a table; the rest of the flange search (the gap) is needed at every sample.
pub(crate) struct SolvedSample {
    pub(crate) state: WheelsetContactState,
    pub(crate) open: Option<OpenFlanges>,
}

impl From<WheelsetContactState> for SolvedSample {
    fn from(state: WheelsetContactState) -> Self {
        Self { state, open: None }
    }
}

/// Where a solve left the flange contacts open: the wheelset's shift, roll and height
/// and each side's flange point (None: the side has no flange candidate), which is all
/// the contact is made from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct OpenFlanges {
    pub(crate) shift_mm: f64,
    pub(crate) roll_rad: f64,
    pub(crate) height_mm: f64,
    /// Left, right.
    pub(crate) wheel_y_mm: [Option<f64>; 2],
}

/// One sample as the dynamics reads it: the sides indexed (0 left, 1 right), with the
/// tangent and trigonometry of the tread contact angles made once.
#[derive(Debug)]
pub(crate) struct Sample {
    pub(crate) tread: [WheelContact; 2],
    /// The flange gaps, and the contacts unless `open` holds them
    /// ([`Self::flange_contact`]).
    pub(crate) flange: [FlangeContact; 2],
    open: Option<OpenFlanges>,
    opened: [OnceLock<WheelContact>; 2],
    pub(crate) roll_rad: f64,
    pub(crate) rise_mm: f64,
    /// tan δ of each tread contact (its interval slopes are their differences).
    pub(crate) tan_angle: [f64; 2],
    /// δ, sin δ, cos δ of each tread contact.
    pub(crate) trig: [[f64; 3]; 2],
}

impl Sample {
    fn of(solved: SolvedSample) -> Self {
        let SolvedSample { state: s, open } = solved;
        let s = &s;
        let trig = |d: f64| {
            let (sd, cd) = d.sin_cos();
            [d, sd, cd]
        };
        Self {
            tread: [s.left, s.right],
            flange: [s.left_flange, s.right_flange],
            open,
            opened: Default::default(),
            roll_rad: s.roll_rad,
            rise_mm: s.rise_mm,
            tan_angle: [
                s.left.contact_angle_rad.tan(),
                s.right.contact_angle_rad.tan(),
            ],
            trig: [
                trig(s.left.contact_angle_rad),
                trig(s.right.contact_angle_rad),
            ],
        }
    }

    /// A sample that could not be solved: NaN everywhere, so that a run reading it
    /// diverges at once and reports the table's failure.
    fn failed() -> Self {
        let nan = WheelContact {
            wheel_y_mm: f64::NAN,
            rail_y_mm: f64::NAN,
            rolling_radius_mm: f64::NAN,
            contact_angle_rad: f64::NAN,
            wheel_curvature_per_mm: f64::NAN,
            rail_curvature_per_mm: f64::NAN,
            a_mm_per_cbrt_n: f64::NAN,
            b_mm_per_cbrt_n: f64::NAN,
            band_offset_mm: f64::NAN,
            c11: f64::NAN,
            c22: f64::NAN,
            c23: f64::NAN,
            c33: f64::NAN,
        };
        let flange = FlangeContact {
            gap_mm: f64::NAN,
            contact: nan,
        };
        Self {
            tread: [nan; 2],
            flange: [flange; 2],
            open: None,
            opened: Default::default(),
            roll_rad: f64::NAN,
            rise_mm: f64::NAN,
            tan_angle: [f64::NAN; 2],
            trig: [[f64::NAN; 3]; 2],
        }
    }

    /// The flange contact of stored side `side`, made now by `solver` if the solve
    /// left it open and this is its first read.
    #[inline(always)]
    pub(crate) fn flange_contact(
        &self,
        side: usize,
        solver: Option<&dyn SampleSolver>,
    ) -> WheelContact {
        match (&self.open, solver) {
            (Some(open), Some(solver)) => {
                *self.opened[side].get_or_init(|| solver.flange_contact(side, open))
            }
            _ => self.flange[side].contact,
        }
    }

    /// The state, seen from the mirrored side where `flip` is 1 (its flange contacts
    /// made now where they were left open).
    pub(crate) fn state_seen(
        &self,
        flip: usize,
        solver: Option<&dyn SampleSolver>,
    ) -> WheelsetContactState {
        let flange = |side: usize| FlangeContact {
            gap_mm: self.flange[side].gap_mm,
            contact: self.flange_contact(side, solver),
        };
        WheelsetContactState {
            left: self.tread[flip],
            right: self.tread[1 - flip],
            left_flange: flange(flip),
            right_flange: flange(1 - flip),
            roll_rad: if flip == 1 {
                -self.roll_rad
            } else {
                self.roll_rad
            },
            rise_mm: self.rise_mm,
        }
    }
}

/// The samples of a table, solved once each.
struct Samples {
    cells: Box<[OnceLock<Sample>]>,
    solver: Option<Box<dyn SampleSolver>>,
    /// The lowest index whose sample could not be solved, and why.
    failure: Mutex<Option<(usize, String)>>,
    /// Which samples may be made from their neighbours instead of solved.
    midpoints: Midpoints,
    /// How many were.
    made_between: std::sync::atomic::AtomicUsize,
}

/// Samples at odd multiples of the step (counted from shift 0, so a table and its
/// mirror image agree) are the mean of their two neighbours where those two have their
/// contact points within `tolerance_mm` of each other on wheel and rail, tread and
/// flange (no contact jump between them), and their contact angles' tangents within
/// [`MIDPOINT_TAN_ANGLE_CHANGE`]: the table is then linear across both intervals, as a
/// table of twice the step would be there, while every jump and every steepening
/// contact keeps the full resolution. 0: every sample solved.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Midpoints {
    pub(crate) tolerance_mm: f64,
    /// 1 where storage index 0 lies at an odd multiple of the step, else 0.
    pub(crate) first_parity: usize,
}

/// Largest change of tan δ (the tread or flange contact angle) between a midpoint's
/// two neighbours. The rolling radius rises with the shift at tan δ, so across the two
/// intervals (2h) its slope changes by Δtan δ and the mean of the neighbours misses the
/// midpoint's radius by ≈ h·Δtan δ/4: 5e-4 mm on the 0.1 mm step, 1e-6 of the
/// longitudinal creepage. Without it the contact points' tolerance alone let new S1002
/// on the benchmark curve wear +1.5 % (its tread contact runs towards the flange root at
/// ≈ 2.5 mm per mm of shift, its angle steepening), with it −0.06 %.
const MIDPOINT_TAN_ANGLE_CHANGE: f64 = 0.02;

impl Midpoints {
    /// For a table whose first sample lies at `first_shift_mm` on a grid of `step_mm`.
    pub(crate) fn new(tolerance_mm: f64, first_shift_mm: f64, step_mm: f64) -> Self {
        let k = (first_shift_mm / step_mm).round();
        Self {
            tolerance_mm,
            first_parity: (k.rem_euclid(2.0) != 0.0) as usize,
        }
    }
}

impl Samples {
    /// Solves sample `j` (on its first read only; a thread reading it meanwhile waits).
    #[cold]
    #[inline(never)]
    fn solve(&self, j: usize) -> &Sample {
        self.cells[j].get_or_init(|| {
            if let Some(mid) = self.midpoint(j) {
                return mid;
            }
            let solved = match &self.solver {
                Some(s) => s.solve(j),
                None => Err("the table has no solver for unsolved samples".into()),
            };
            match solved {
                Ok(st) => Sample::of(st),
                Err(why) => {
                    // A poisoned lock only means another reader panicked; the record
                    // itself is a plain value.
                    let mut f = self.failure.lock().unwrap_or_else(|e| e.into_inner());
                    if f.as_ref().is_none_or(|(k, _)| j < *k) {
                        *f = Some((j, why));
                    }
                    Sample::failed()
                }
            }
        })
    }

    /// Sample j as the mean of its neighbours ([`Midpoints`]), if it is a midpoint and
    /// they allow it (their solves are made now where they have not been).
    fn midpoint(&self, j: usize) -> Option<Sample> {
        let m = self.midpoints;
        let odd = (j + m.first_parity) % 2 == 1;
        if !(m.tolerance_mm > 0.0 && odd && j > 0 && j + 1 < self.cells.len()) {
            return None;
        }
        self.solver.as_ref()?;
        let read = |i: usize| match self.cells[i].get() {
            Some(s) => s,
            None => self.solve(i),
        };
        let mid = Sample::between(read(j - 1), read(j + 1), m.tolerance_mm)?;
        self.made_between
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Some(mid)
    }
}

impl Sample {
    /// The mean of `a` and `b` where no contact point moves by more than `tol` mm
    /// between them on wheel or rail (tread and flange, each side) and no contact angle's
    /// tangent by more than [`MIDPOINT_TAN_ANGLE_CHANGE`], both were solved and
    /// their flange contacts are alike (both made, or both left open with a flange
    /// candidate on the same sides); else None.
    fn between(a: &Sample, b: &Sample, tol: f64) -> Option<Sample> {
        let near = |x: f64, y: f64| (x - y).abs() <= tol;
        let alike = |p: &WheelContact, q: &WheelContact| {
            near(p.wheel_y_mm, q.wheel_y_mm)
                && near(p.rail_y_mm, q.rail_y_mm)
                && (p.contact_angle_rad.tan() - q.contact_angle_rad.tan()).abs()
                    <= MIDPOINT_TAN_ANGLE_CHANGE
        };
        let no_flange = |x: &Sample, side: usize| x.flange[side].gap_mm >= NO_FLANGE_GAP_MM;
        for side in 0..2 {
            if !alike(&a.tread[side], &b.tread[side]) || no_flange(a, side) != no_flange(b, side) {
                return None;
            }
        }
        let open = match (&a.open, &b.open) {
            (Some(p), Some(q)) => {
                let mut wheel_y_mm = [None; 2];
                for (side, y) in wheel_y_mm.iter_mut().enumerate() {
                    *y = match (p.wheel_y_mm[side], q.wheel_y_mm[side]) {
                        (Some(u), Some(v)) if near(u, v) => Some(lerp(u, v, 0.5)),
                        (None, None) => None,
                        _ => return None,
                    };
                }
                Some(OpenFlanges {
                    shift_mm: lerp(p.shift_mm, q.shift_mm, 0.5),
                    roll_rad: lerp(p.roll_rad, q.roll_rad, 0.5),
                    height_mm: lerp(p.height_mm, q.height_mm, 0.5),
                    wheel_y_mm,
                })
            }
            (None, None) => {
                for side in 0..2 {
                    if !no_flange(a, side)
                        && !alike(&a.flange[side].contact, &b.flange[side].contact)
                    {
                        return None;
                    }
                }
                None
            }
            _ => return None,
        };
        // Both read as they are stored (flip 0); a midpoint's flange contacts left open
        // are made from its own mean placement when first read, like a solved sample's.
        let (sa, sb) = (a.state_seen(0, None), b.state_seen(0, None));
        let state = lerp_state(&sa, &sb, 0.5);
        Some(Sample::of(SolvedSample { state, open }))
    }
}

impl PartialEq for WheelsetContactTable {
    fn eq(&self, other: &Self) -> bool {
        self.first_shift_mm == other.first_shift_mm
            && self.step_mm == other.step_mm
            && self.states() == other.states()
    }
}

impl std::fmt::Debug for WheelsetContactTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WheelsetContactTable")
            .field("first_shift_mm", &self.first_shift_mm)
            .field("step_mm", &self.step_mm)
            .field("samples", &self.len())
            .field("solved", &self.solved_count())
            .field("mirrored", &self.mirrored)
            .finish()
    }
}

/// A table as it is written and read: every sample solved.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableData {
    first_shift_mm: f64,
    step_mm: f64,
    states: Vec<WheelsetContactState>,
}

impl Serialize for WheelsetContactTable {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        TableData {
            first_shift_mm: self.first_shift_mm,
            step_mm: self.step_mm,
            states: self.states(),
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for WheelsetContactTable {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let d = TableData::deserialize(deserializer)?;
        Self::from_samples(d.first_shift_mm, d.step_mm, d.states).map_err(serde::de::Error::custom)
    }
}

/// Why a table could not be assembled from samples.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TableError {
    #[error("a contact table needs at least 2 samples, got {0}")]
    TooFewSamples(usize),
    #[error("contact table step must be positive and finite, got {0} mm")]
    BadStep(f64),
}

impl WheelsetContactTable {
    /// Assembles a table from states sampled at `first_shift_mm + k·step_mm`.
    pub fn from_samples(
        first_shift_mm: f64,
        step_mm: f64,
        states: Vec<WheelsetContactState>,
    ) -> Result<Self, TableError> {
        let n = states.len();
        let known = states.into_iter().enumerate().collect();
        Self::assemble(first_shift_mm, step_mm, n, None, known, 0.0)
    }

    /// A table of `n` samples that `solver` solves when they are first read, with the
    /// `known` ones (index, state) already solved; with `midpoint_tolerance_mm` > 0 the
    /// samples at odd multiples of the step may be made from their neighbours instead
    /// ([`Midpoints`]).
    pub(crate) fn lazy(
        first_shift_mm: f64,
        step_mm: f64,
        n: usize,
        solver: Box<dyn SampleSolver>,
        known: Vec<(usize, WheelsetContactState)>,
        midpoint_tolerance_mm: f64,
    ) -> Result<Self, TableError> {
        Self::assemble(
            first_shift_mm,
            step_mm,
            n,
            Some(solver),
            known,
            midpoint_tolerance_mm,
        )
    }

    fn assemble(
        first_shift_mm: f64,
        step_mm: f64,
        n: usize,
        solver: Option<Box<dyn SampleSolver>>,
        known: Vec<(usize, WheelsetContactState)>,
        midpoint_tolerance_mm: f64,
    ) -> Result<Self, TableError> {
        if n < 2 {
            return Err(TableError::TooFewSamples(n));
        }
        if !(step_mm.is_finite() && step_mm > 0.0) {
            return Err(TableError::BadStep(step_mm));
        }
        let cells: Box<[OnceLock<Sample>]> = (0..n).map(|_| OnceLock::new()).collect();
        for (i, st) in known {
            if let Some(c) = cells.get(i) {
                let _ = c.set(Sample::of(st.into()));
            }
        }
        Ok(Self {
            first_shift_mm,
            step_mm,
            inv_step_mm: 1.0 / step_mm,
            samples: Arc::new(Samples {
                cells,
                solver,
                failure: Mutex::new(None),
                midpoints: Midpoints::new(midpoint_tolerance_mm, first_shift_mm, step_mm),
                made_between: Default::default(),
            }),
            mirrored: false,
        })
    }

    pub fn first_shift_mm(&self) -> f64 {
        self.first_shift_mm
    }

    pub fn last_shift_mm(&self) -> f64 {
        self.first_shift_mm + self.step_mm * (self.len() - 1) as f64
    }

    pub fn step_mm(&self) -> f64 {
        self.step_mm
    }

    /// Number of samples (solved or not).
    pub fn len(&self) -> usize {
        self.samples.cells.len()
    }

    /// Always false: a table has at least two samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// How many samples have been solved so far (by any table sharing them).
    pub fn solved_count(&self) -> usize {
        self.samples
            .cells
            .iter()
            .filter(|c| c.get().is_some())
            .count()
    }

    /// How many of the samples made so far are midpoints made from their neighbours
    /// ([`Midpoints`]) rather than solved.
    pub fn midpoint_count(&self) -> usize {
        self.samples
            .made_between
            .load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Why the first sample that could not be solved failed (a wheel that no longer
    /// lies over its rail at that shift), with its shift; None while all read samples
    /// were solved.
    pub fn failure(&self) -> Option<String> {
        let f = self
            .samples
            .failure
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        f.as_ref().map(|(j, why)| {
            let i = if self.mirrored {
                self.len() - 1 - j
            } else {
                *j
            };
            format!(
                "contact sample at shift {:.3} mm: {why}",
                self.first_shift_mm + i as f64 * self.step_mm
            )
        })
    }

    /// The table of the same wheelset with its two wheels exchanged (the left wheel's
    /// profile now on the right): on a track that is its own mirror image (both rails
    /// alike, as [`super::geometry`] builds it) that wheelset at shift s is this one at
    /// −s seen in a mirror, so its state is this table's state at −s with left and right
    /// exchanged and the roll reversed (positions, angles and curvatures are in each
    /// wheel's and rail's own coordinates and do not change sign). `None` unless the
    /// shifts are symmetric about zero. The reversed vehicle runs on such tables: half the
    /// builds, and the two share their solved samples.
    pub fn mirrored(&self) -> Option<Self> {
        let symmetric = (self.first_shift_mm + self.last_shift_mm()).abs() <= 1e-9 * self.step_mm;
        if !symmetric {
            return None;
        }
        Some(Self {
            mirrored: !self.mirrored,
            ..self.clone()
        })
    }

    /// Sample i, solved now if it has not been yet.
    #[inline(always)]
    pub(crate) fn sample(&self, i: usize) -> &Sample {
        let j = if self.mirrored { self.len() - 1 - i } else { i };
        match self.samples.cells[j].get() {
            Some(s) => s,
            None => self.samples.solve(j),
        }
    }

    /// 1 where this table reads its samples' sides exchanged.
    #[inline(always)]
    pub(crate) fn flip(&self) -> usize {
        self.mirrored as usize
    }

    /// The state of sample i (solved now if need be).
    pub fn state(&self, i: usize) -> WheelsetContactState {
        self.sample(i).state_seen(self.flip(), self.solver())
    }

    /// The roll and the right and left tread contact points of sample i if it has been
    /// solved (by any table sharing it): where a later table's solve may start.
    pub fn solved_start(&self, i: usize) -> Option<(f64, f64, f64)> {
        self.start_of(i, false)
    }

    /// [`Self::solved_start`], or where sample i's own solve would have started if it
    /// has not been solved. So a start is handed on over the steps in which no run read
    /// the sample: a step of the paper study runs only the lines its operation visited,
    /// and the shifts they reach move from step to step (37 % of the solves of its seed 1
    /// scanned from the centred roll without, 3 % with this and [`super::geometry`]'s
    /// solved neighbours).
    pub fn start_after(&self, i: usize) -> Option<(f64, f64, f64)> {
        self.start_of(i, true)
    }

    fn start_of(&self, i: usize, or_own: bool) -> Option<(f64, f64, f64)> {
        let j = if self.mirrored { self.len() - 1 - i } else { i };
        let (roll, right, left) = match self.samples.cells.get(j)?.get() {
            Some(s) => (s.roll_rad, s.tread[1].wheel_y_mm, s.tread[0].wheel_y_mm),
            None if or_own => self.solver()?.start(j)?,
            None => return None,
        };
        Some(if self.mirrored {
            (-roll, left, right)
        } else {
            (roll, right, left)
        })
    }

    /// The solver of the samples not solved yet and of the flange contacts left open.
    #[inline(always)]
    pub(crate) fn solver(&self) -> Option<&dyn SampleSolver> {
        self.samples.solver.as_deref()
    }

    /// Every sample's state, solving those not solved yet.
    pub fn states(&self) -> Vec<WheelsetContactState> {
        (0..self.len()).map(|i| self.state(i)).collect()
    }

    /// The state at `shift_mm`, linearly interpolated between samples. Beyond the
    /// table's ends the contacts are held at the end sample and the flange gaps go on
    /// closing (and opening) with the shift ([`TableAt::flange_gaps_mm`]).
    pub fn lookup(&self, shift_mm: f64) -> WheelsetContactState {
        self.at(shift_mm).state()
    }

    /// Where `shift_mm` lies on the table's grid, in sample steps from the first
    /// sample (fractional; negative below it, NaN for a NaN shift).
    #[inline(always)]
    pub fn position(&self, shift_mm: f64) -> f64 {
        (shift_mm - self.first_shift_mm) * self.inv_step_mm
    }

    /// What the dynamics reads of the table at `shift_mm`: the one or two samples
    /// around it (solved now if need be) and where between them it lies.
    #[inline(always)]
    pub fn at(&self, shift_mm: f64) -> TableAt<'_> {
        let u = self.position(shift_mm);
        let last = self.len() - 1;
        let held = |k: usize, beyond_mm: f64| {
            let s = self.sample(k);
            TableAt {
                a: s,
                b: s,
                t: 0.0,
                beyond_mm,
                held: true,
                flip: self.flip(),
                inv_step_mm: self.inv_step_mm,
                solver: self.solver(),
            }
        };
        if u.is_nan() {
            return held(0, 0.0);
        }
        if u <= 0.0 {
            return held(0, shift_mm - self.first_shift_mm);
        }
        let k = u as usize;
        if k >= last {
            return held(last, shift_mm - self.last_shift_mm());
        }
        TableAt {
            a: self.sample(k),
            b: self.sample(k + 1),
            t: u - k as f64,
            beyond_mm: 0.0,
            held: false,
            flip: self.flip(),
            inv_step_mm: self.inv_step_mm,
            solver: self.solver(),
        }
    }
}

#[inline(always)]
pub(crate) fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

#[inline(always)]
pub(crate) fn lerp_wheel(a: &WheelContact, b: &WheelContact, t: f64) -> WheelContact {
    WheelContact {
        wheel_y_mm: lerp(a.wheel_y_mm, b.wheel_y_mm, t),
        rail_y_mm: lerp(a.rail_y_mm, b.rail_y_mm, t),
        rolling_radius_mm: lerp(a.rolling_radius_mm, b.rolling_radius_mm, t),
        contact_angle_rad: lerp(a.contact_angle_rad, b.contact_angle_rad, t),
        wheel_curvature_per_mm: lerp(a.wheel_curvature_per_mm, b.wheel_curvature_per_mm, t),
        rail_curvature_per_mm: lerp(a.rail_curvature_per_mm, b.rail_curvature_per_mm, t),
        a_mm_per_cbrt_n: lerp(a.a_mm_per_cbrt_n, b.a_mm_per_cbrt_n, t),
        b_mm_per_cbrt_n: lerp(a.b_mm_per_cbrt_n, b.b_mm_per_cbrt_n, t),
        band_offset_mm: lerp(a.band_offset_mm, b.band_offset_mm, t),
        c11: lerp(a.c11, b.c11, t),
        c22: lerp(a.c22, b.c22, t),
        c23: lerp(a.c23, b.c23, t),
        c33: lerp(a.c33, b.c33, t),
    }
}

#[inline(always)]
fn lerp_flange(a: &FlangeContact, b: &FlangeContact, t: f64) -> FlangeContact {
    FlangeContact {
        gap_mm: lerp(a.gap_mm, b.gap_mm, t),
        contact: lerp_wheel(&a.contact, &b.contact, t),
    }
}

#[inline(always)]
pub(crate) fn lerp_state(
    a: &WheelsetContactState,
    b: &WheelsetContactState,
    t: f64,
) -> WheelsetContactState {
    WheelsetContactState {
        left: lerp_wheel(&a.left, &b.left, t),
        right: lerp_wheel(&a.right, &b.right, t),
        left_flange: lerp_flange(&a.left_flange, &b.left_flange, t),
        right_flange: lerp_flange(&a.right_flange, &b.right_flange, t),
        roll_rad: lerp(a.roll_rad, b.roll_rad, t),
        rise_mm: lerp(a.rise_mm, b.rise_mm, t),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state_with_radius(r: f64) -> WheelsetContactState {
        let mut s = WheelsetContactState::default();
        s.right.rolling_radius_mm = r;
        s.left.rolling_radius_mm = 2.0 * r;
        s
    }

    /// Radii 10, 20, 40 mm (right wheel; twice that on the left) at shifts −1, 0, 1 mm.
    fn three_samples() -> WheelsetContactTable {
        WheelsetContactTable::from_samples(
            -1.0,
            1.0,
            vec![
                state_with_radius(10.0),
                state_with_radius(20.0),
                state_with_radius(40.0),
            ],
        )
        .unwrap()
    }

    #[test]
    fn lookup_interpolates_linearly_and_holds_at_ends() {
        let t = three_samples();
        assert_eq!(t.lookup(-0.5).right.rolling_radius_mm, 15.0);
        assert_eq!(t.lookup(0.25).right.rolling_radius_mm, 25.0);
        assert_eq!(t.lookup(0.25).left.rolling_radius_mm, 50.0);
        assert_eq!(t.lookup(-7.0).right.rolling_radius_mm, 10.0);
        assert_eq!(t.lookup(9.0).right.rolling_radius_mm, 40.0);
        assert_eq!(t.lookup(f64::NAN).right.rolling_radius_mm, 10.0);
        assert_eq!(t.last_shift_mm(), 1.0);
    }

    #[test]
    fn the_slopes_are_the_intervals_differences_and_the_mirror_reads_them_reversed() {
        let t = three_samples();
        // Interval k holds (r_{k+1} − r_k)/step of both wheels.
        assert_eq!(t.at(-0.5).slopes().radius, [20.0, 10.0]);
        assert_eq!(t.at(0.5).slopes().radius, [40.0, 20.0]);
        // Held beyond the ends: contacts constant.
        assert_eq!(t.at(3.0).slopes().radius, [0.0, 0.0]);
        let json = serde_json::to_string(&t).unwrap();
        let back: WheelsetContactTable = serde_json::from_str(&json).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.at(0.5).slopes(), t.at(0.5).slopes());
        let mirror = t.mirrored().unwrap();
        assert_eq!(mirror.at(-0.5).slopes().radius, [-20.0, -40.0]);
        assert_eq!(mirror.lookup(-0.25).left.rolling_radius_mm, 25.0);
        assert_eq!(mirror.lookup(-0.25).right.rolling_radius_mm, 50.0);
        assert_eq!(mirror.mirrored().unwrap(), t);
    }

    /// Solves sample i as radius 10 + i mm (twice on the left) and fails from index
    /// `fail_from` on, counting its solves.
    struct Fixture {
        fail_from: usize,
        solves: Arc<std::sync::atomic::AtomicUsize>,
    }

    impl SampleSolver for Fixture {
        fn solve(&self, index: usize) -> Result<SolvedSample, String> {
            self.solves
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            if index >= self.fail_from {
                return Err("the wheel does not lie over the rail".into());
            }
            let mut s = state_with_radius(10.0 + index as f64);
            s.roll_rad = 1e-3 * index as f64;
            Ok(s.into())
        }
    }

    /// Eleven samples at −5 … 5 mm, none solved.
    fn lazy_table(fail_from: usize) -> (WheelsetContactTable, Arc<std::sync::atomic::AtomicUsize>) {
        let solves = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let solver = Fixture {
            fail_from,
            solves: Arc::clone(&solves),
        };
        let t = WheelsetContactTable::lazy(-5.0, 1.0, 11, Box::new(solver), vec![], 0.0).unwrap();
        (t, solves)
    }

    #[test]
    fn samples_are_solved_once_when_first_read_and_the_mirror_shares_them() {
        let (t, solves) = lazy_table(usize::MAX);
        let n = |s: &std::sync::atomic::AtomicUsize| s.load(std::sync::atomic::Ordering::Relaxed);
        assert_eq!((t.solved_count(), n(&solves)), (0, 0));
        // 0.5 mm lies between samples 5 and 6 (radius 15 and 16 mm on the right).
        assert_eq!(t.lookup(0.5).right.rolling_radius_mm, 15.5);
        assert_eq!((t.solved_count(), n(&solves)), (2, 2));
        assert_eq!(t.lookup(0.75).right.rolling_radius_mm, 15.75);
        assert_eq!(n(&solves), 2, "read again, not solved again");
        // The mirror at −0.5 mm is the table at +0.5 mm seen from the other side.
        let mirror = t.mirrored().unwrap();
        let m = mirror.lookup(-0.5);
        assert_eq!(m.left.rolling_radius_mm, 15.5);
        assert_eq!(m.right.rolling_radius_mm, 31.0);
        assert_eq!(m.roll_rad, -5.5e-3);
        assert_eq!(n(&solves), 2, "the mirror reads the same samples");
        let clone = t.clone();
        clone.lookup(-4.5);
        assert_eq!(
            (t.solved_count(), n(&solves)),
            (4, 4),
            "clones share them too"
        );
        assert_eq!(t.states().len(), 11);
        assert_eq!(n(&solves), 11);
        assert_eq!(t.failure(), None);
    }

    /// Leaves the flange contacts open: side k's contact at sample i has its rolling
    /// radius 100·(k + 1) + i mm; counts the contacts made.
    struct OpenFixture {
        made: Arc<std::sync::atomic::AtomicUsize>,
    }

    impl SampleSolver for OpenFixture {
        fn solve(&self, index: usize) -> Result<SolvedSample, String> {
            let mut state = state_with_radius(10.0 + index as f64);
            state.left_flange.gap_mm = 5.0 - index as f64;
            state.right_flange.gap_mm = index as f64;
            let open = OpenFlanges {
                shift_mm: index as f64,
                roll_rad: 0.0,
                height_mm: 0.0,
                wheel_y_mm: [Some(-30.0), Some(-30.0)],
            };
            Ok(SolvedSample {
                state,
                open: Some(open),
            })
        }

        fn flange_contact(&self, side: usize, open: &OpenFlanges) -> WheelContact {
            self.made.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            WheelContact {
                rolling_radius_mm: 100.0 * (side + 1) as f64 + open.shift_mm,
                ..Default::default()
            }
        }
    }

    #[test]
    fn flange_contacts_left_open_are_made_once_when_first_read() {
        let made = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let solver = OpenFixture {
            made: Arc::clone(&made),
        };
        // Samples 0 … 5 at −2.5 … 2.5 mm.
        let t = WheelsetContactTable::lazy(-2.5, 1.0, 6, Box::new(solver), vec![], 0.0).unwrap();
        let n = || made.load(std::sync::atomic::Ordering::Relaxed);
        // Contacts and gaps without the flange contacts: 0 mm lies halfway between
        // samples 2 and 3.
        let at = t.at(0.0);
        assert_eq!(at.flange_gaps_mm(), [2.5, 2.5]);
        assert_eq!(at.treads()[1].rolling_radius_mm, 12.5);
        assert_eq!(n(), 0, "no flange contact made for the gaps");
        // The right flange there: the two samples' contacts, made once.
        assert_eq!(at.flange(1).rolling_radius_mm, 202.5);
        assert_eq!(t.at(0.25).flange(1).rolling_radius_mm, 202.75);
        assert_eq!(n(), 2);
        // The mirror's left flange at −0.25 mm is the same two contacts.
        let mirror = t.mirrored().unwrap();
        assert_eq!(mirror.at(-0.25).flange(0).rolling_radius_mm, 202.75);
        assert_eq!(n(), 2, "the mirror shares the contacts made");
        // A whole state makes the contacts it reads that were not made yet.
        let st = t.lookup(0.0);
        assert_eq!(st.left_flange.contact.rolling_radius_mm, 102.5);
        assert_eq!(st.right_flange.contact.rolling_radius_mm, 202.5);
        assert_eq!(st.right_flange.gap_mm, 2.5);
        assert_eq!(n(), 4);
        assert_eq!(t.states()[4].left_flange.contact.rolling_radius_mm, 104.0);
        assert_eq!(n(), 12, "every sample's two contacts, each once");
    }

    /// Contacts that move 0.2 mm per 1 mm sample on the right tread, with a 5 mm jump
    /// between samples 6 and 7 and the left tread's angle stepping from 0.1 to 0.2 rad
    /// between samples 1 and 2; radius 10 + i mm on the right as in [`Fixture`].
    struct Smooth {
        solves: Arc<std::sync::atomic::AtomicUsize>,
    }

    impl SampleSolver for Smooth {
        fn solve(&self, index: usize) -> Result<SolvedSample, String> {
            self.solves
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let mut s = state_with_radius(10.0 + index as f64);
            let i = index as f64;
            s.right.wheel_y_mm = 0.2 * i + if index >= 7 { 5.0 } else { 0.0 };
            s.right.rail_y_mm = 0.1 * i;
            s.left.contact_angle_rad = if index >= 2 { 0.2 } else { 0.1 };
            s.roll_rad = 1e-3 * i;
            Ok(s.into())
        }
    }

    #[test]
    fn midpoints_are_their_neighbours_mean_where_no_contact_jumps_and_solved_elsewhere() {
        let solves = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let solver = Smooth {
            solves: Arc::clone(&solves),
        };
        // Shifts −4 … 4 mm: the odd indices lie at odd multiples of the step.
        let t = WheelsetContactTable::lazy(-4.0, 1.0, 9, Box::new(solver), vec![], 0.5).unwrap();
        let n = || solves.load(std::sync::atomic::Ordering::Relaxed);
        // Sample 3 (shift −1 mm) from samples 2 and 4: both solved, it is not.
        let mid = t.state(3);
        assert_eq!((n(), t.midpoint_count(), t.solved_count()), (2, 1, 3));
        assert_eq!(mid.right.rolling_radius_mm, 13.0);
        assert!((mid.right.wheel_y_mm - 0.6).abs() < 1e-12);
        assert!((mid.roll_rad - 3e-3).abs() < 1e-15);
        // Sample 5 lies between 4 and 6, also smooth.
        assert_eq!(t.state(5).right.rolling_radius_mm, 15.0);
        assert_eq!((n(), t.midpoint_count()), (3, 2));
        // Sample 7's neighbours straddle the jump of the contact point: solved.
        t.state(7);
        assert_eq!((n(), t.midpoint_count()), (5, 2), "8, then 7 solved");
        // Sample 1's neighbours differ in tan δ by 0.10 (> 0.02): solved too.
        t.state(1);
        assert_eq!((n(), t.midpoint_count()), (7, 2), "0, then 1 solved");
        // Even samples are always solved; the mirror reads the same cells.
        let mirror = t.mirrored().unwrap();
        assert_eq!(
            mirror.state(5).left.rolling_radius_mm,
            13.0,
            "sample 3 mirrored"
        );
        assert_eq!(n(), 7);
        // Anchored at shift 0: a table whose first sample lies at an odd multiple of its
        // step makes its even storage indices the midpoints, so every table on the same
        // grid agrees on which shifts they are.
        assert_eq!(Midpoints::new(0.5, -4.0, 1.0).first_parity, 0);
        assert_eq!(Midpoints::new(0.5, -3.0, 1.0).first_parity, 1);
        assert_eq!(Midpoints::new(0.5, -12.1, 0.1).first_parity, 1);
        assert_eq!(Midpoints::new(0.5, -30.0, 0.1).first_parity, 0);
        // Tolerance 0: every sample solved.
        let solves0 = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let exact = WheelsetContactTable::lazy(
            -4.0,
            1.0,
            9,
            Box::new(Smooth {
                solves: Arc::clone(&solves0),
            }),
            vec![],
            0.0,
        )
        .unwrap();
        assert_eq!(exact.state(3).right.rolling_radius_mm, 13.0);
        assert_eq!(exact.midpoint_count(), 0);
        assert_eq!(solves0.load(std::sync::atomic::Ordering::Relaxed), 1);
    }

    #[test]
    fn a_sample_that_cannot_be_solved_reads_as_nan_and_the_table_says_where() {
        let (t, _) = lazy_table(8);
        assert!(t.lookup(1.5).right.rolling_radius_mm.is_finite());
        assert_eq!(t.failure(), None);
        // Samples 8 and 9 (3 and 4 mm) fail; the lower index is the one reported.
        assert!(t.lookup(3.5).right.rolling_radius_mm.is_nan());
        let why = t.failure().unwrap();
        assert!(
            why.contains("shift 3.000 mm") && why.contains("does not lie over the rail"),
            "{why}"
        );
        assert!(
            t.lookup(2.5).right.rolling_radius_mm.is_nan(),
            "sample 8 is read again"
        );
        // The mirror names its own shift for the same sample.
        let why = t.mirrored().unwrap().failure().unwrap();
        assert!(why.contains("shift -3.000 mm"), "{why}");
    }

    #[test]
    fn degenerate_tables_are_refused() {
        assert_eq!(
            WheelsetContactTable::from_samples(0.0, 1.0, vec![]),
            Err(TableError::TooFewSamples(0))
        );
        assert_eq!(
            WheelsetContactTable::from_samples(0.0, 0.0, vec![Default::default(); 2]),
            Err(TableError::BadStep(0.0))
        );
    }
}
