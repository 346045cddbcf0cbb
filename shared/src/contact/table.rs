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

use crate::contact::geometry::NO_FLANGE_GAP_MM;
use crate::contact::slopes::SlopeTable;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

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

/// A contact table: states sampled on an equidistant grid of lateral shifts.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WheelsetContactTable {
    first_shift_mm: f64,
    step_mm: f64,
    states: Vec<WheelsetContactState>,
    /// The interval slopes the dynamics reads, made on first use (a function of the
    /// samples, so not part of the table's value).
    #[serde(skip)]
    slopes: OnceLock<SlopeTable>,
}

impl PartialEq for WheelsetContactTable {
    fn eq(&self, other: &Self) -> bool {
        self.first_shift_mm == other.first_shift_mm
            && self.step_mm == other.step_mm
            && self.states == other.states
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
        if states.len() < 2 {
            return Err(TableError::TooFewSamples(states.len()));
        }
        if !(step_mm.is_finite() && step_mm > 0.0) {
            return Err(TableError::BadStep(step_mm));
        }
        Ok(Self {
            first_shift_mm,
            step_mm,
            states,
            slopes: OnceLock::new(),
        })
    }

    pub fn first_shift_mm(&self) -> f64 {
        self.first_shift_mm
    }

    pub fn last_shift_mm(&self) -> f64 {
        self.first_shift_mm + self.step_mm * (self.states.len() - 1) as f64
    }

    /// The table of the same wheelset with its two wheels exchanged (the left wheel's
    /// profile now on the right): on a track that is its own mirror image (both rails
    /// alike, as [`super::geometry`] builds it) that wheelset at shift s is this one at
    /// −s seen in a mirror, so its state is this table's state at −s with left and right
    /// exchanged and the roll reversed (positions, angles and curvatures are in each
    /// wheel's and rail's own coordinates and do not change sign). `None` unless the
    /// shifts are symmetric about zero. The reversed vehicle runs on such tables: half the
    /// builds.
    pub fn mirrored(&self) -> Option<Self> {
        let symmetric = (self.first_shift_mm + self.last_shift_mm()).abs() <= 1e-9 * self.step_mm;
        if !symmetric {
            return None;
        }
        let states = self
            .states
            .iter()
            .rev()
            .map(|s| WheelsetContactState {
                left: s.right,
                right: s.left,
                left_flange: s.right_flange,
                right_flange: s.left_flange,
                roll_rad: -s.roll_rad,
                rise_mm: s.rise_mm,
            })
            .collect();
        Some(Self {
            first_shift_mm: self.first_shift_mm,
            step_mm: self.step_mm,
            states,
            slopes: OnceLock::new(),
        })
    }

    pub fn step_mm(&self) -> f64 {
        self.step_mm
    }

    /// The slopes of every interval and the trigonometry of every sample, made on the
    /// first call: every section run of a wear step on this table reads the same ones.
    pub(crate) fn slopes(&self) -> &SlopeTable {
        self.slopes.get_or_init(|| SlopeTable::of(self))
    }

    pub fn states(&self) -> &[WheelsetContactState] {
        &self.states
    }

    /// The state at `shift_mm`, linearly interpolated between samples. Beyond the
    /// table's ends the contacts are held at the end sample and the flange gaps go on
    /// closing (and opening) with the shift ([`Self::flange_gaps_at`]).
    #[inline(always)]
    pub fn lookup(&self, shift_mm: f64) -> WheelsetContactState {
        let p = self.point(shift_mm);
        let mut s = self.interpolated(p, |s| *s, lerp_state);
        [s.left_flange.gap_mm, s.right_flange.gap_mm] = self.flange_gaps_at(p);
        s
    }

    /// Where `shift_mm` falls in the table, for the partial lookups below (the dynamics
    /// needs the flange contacts only while a flange is engaged).
    #[inline(always)]
    pub fn point(&self, shift_mm: f64) -> TablePoint {
        self.point_at(self.position(shift_mm), shift_mm)
    }

    /// Where `shift_mm` lies on the table's grid, in sample steps from the first
    /// sample (fractional; negative below it, NaN for a NaN shift).
    #[inline(always)]
    pub fn position(&self, shift_mm: f64) -> f64 {
        (shift_mm - self.first_shift_mm) / self.step_mm
    }

    /// [`Self::point`] from the shift's [`Self::position`] `u`, computed once for the
    /// lookups that need it (the dynamics reads slopes at the same position).
    #[inline(always)]
    pub fn point_at(&self, u: f64, shift_mm: f64) -> TablePoint {
        let last = self.states.len() - 1;
        if u.is_nan() {
            return TablePoint::Held(0, 0.0);
        }
        if u <= 0.0 {
            return TablePoint::Held(0, shift_mm - self.first_shift_mm);
        }
        let k = u as usize;
        if k >= last {
            return TablePoint::Held(last, shift_mm - self.last_shift_mm());
        }
        TablePoint::Between(k, u - k as f64)
    }

    /// The left and right tread contacts at a point (as [`Self::lookup`] gives them).
    #[inline(always)]
    pub fn treads_at(&self, p: TablePoint) -> [WheelContact; 2] {
        self.interpolated(
            p,
            |s| [s.left, s.right],
            |a, b, t| [lerp_wheel(&a[0], &b[0], t), lerp_wheel(&a[1], &b[1], t)],
        )
    }

    /// The left and right flange gaps at a point, mm. Beyond the table's ends a rigid
    /// shift of δ further right closes the right gap and opens the left one by δ (the
    /// roll is held there too): holding the gaps instead would hold the flange force
    /// at its end value, and a worn flange whose contact lies past the end could not
    /// stop the wheelset (it ran hundreds of mm off the track on a worn S1002 in an
    /// R 300 m curve). A side without a flange candidate keeps its no-flange gap.
    #[inline(always)]
    pub fn flange_gaps_at(&self, p: TablePoint) -> [f64; 2] {
        match p {
            TablePoint::Held(k, beyond_mm) => {
                let s = &self.states[k];
                let go_on = |gap: f64, closing_mm: f64| {
                    if gap >= NO_FLANGE_GAP_MM {
                        gap
                    } else {
                        gap - closing_mm
                    }
                };
                [
                    go_on(s.left_flange.gap_mm, -beyond_mm),
                    go_on(s.right_flange.gap_mm, beyond_mm),
                ]
            }
            TablePoint::Between(k, t) => {
                let (a, b) = (&self.states[k], &self.states[k + 1]);
                [
                    lerp(a.left_flange.gap_mm, b.left_flange.gap_mm, t),
                    lerp(a.right_flange.gap_mm, b.right_flange.gap_mm, t),
                ]
            }
        }
    }

    /// The flange contact of one side (0 left, 1 right) at a point.
    #[inline(always)]
    pub fn flange_at(&self, p: TablePoint, side: usize) -> WheelContact {
        self.interpolated(
            p,
            |s| {
                if side == 0 {
                    s.left_flange.contact
                } else {
                    s.right_flange.contact
                }
            },
            lerp_wheel,
        )
    }

    /// The part `get` of the state at `p`: the sample where held, else `mix` of the two
    /// neighbouring samples' parts.
    #[inline(always)]
    fn interpolated<T>(
        &self,
        p: TablePoint,
        get: impl Fn(&WheelsetContactState) -> T,
        mix: impl Fn(&T, &T, f64) -> T,
    ) -> T {
        match p {
            TablePoint::Held(k, _) => get(&self.states[k]),
            TablePoint::Between(k, t) => mix(&get(&self.states[k]), &get(&self.states[k + 1]), t),
        }
    }
}

/// A shift located in a table: held at sample k (at and beyond the ends; with how far
/// beyond, mm, negative below the first sample, 0 for a NaN shift), or between samples
/// k and k + 1 at fraction t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TablePoint {
    Held(usize, f64),
    Between(usize, f64),
}

#[inline(always)]
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

#[inline(always)]
fn lerp_wheel(a: &WheelContact, b: &WheelContact, t: f64) -> WheelContact {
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
fn lerp_state(a: &WheelsetContactState, b: &WheelsetContactState, t: f64) -> WheelsetContactState {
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
    fn the_slopes_are_made_once_from_the_samples_and_are_not_part_of_the_value() {
        let t = three_samples();
        let fresh = t.clone();
        let slopes = t.slopes();
        assert!(
            std::ptr::eq(slopes, t.slopes()),
            "made on the first call only"
        );
        // Interval k holds (r_{k+1} − r_k)/step of both wheels.
        assert_eq!(slopes.at(0.5).radius, [20.0, 10.0]);
        assert_eq!(slopes.at(1.5).radius, [40.0, 20.0]);
        assert_eq!(t, fresh, "a table with its slopes made equals one without");
        let json = serde_json::to_string(&t).unwrap();
        let back: WheelsetContactTable = serde_json::from_str(&json).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.slopes(), slopes, "made again from the same samples");
        let mirror = t.mirrored().unwrap();
        assert_eq!(mirror.slopes().at(0.5).radius, [-20.0, -40.0]);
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
