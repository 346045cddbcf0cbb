//! What the dynamics reads of a contact table at one shift: the interpolated contacts,
//! the slopes of the interval (rolling radius, tangent of the contact angle, flange
//! gaps) and the sine and cosine of the tread contact angles from the nearest sample.

use super::geometry::NO_FLANGE_GAP_MM;
use super::table::{
    Sample, SampleSolver, WheelContact, WheelsetContactState, lerp, lerp_state, lerp_wheel,
};

/// Slopes of a table at one shift, per mm of shift.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct TableSlopes {
    pub(crate) radius: [f64; 2],
    pub(crate) tan_angle_per_mm: [f64; 2],
    pub(crate) gap: [f64; 2],
}

/// A shift located in a table ([`super::table::WheelsetContactTable::at`]): between
/// samples `a` and `b` at fraction `t`, or held at sample `a` (at and beyond the table's
/// ends, `beyond_mm` past it: negative below the first sample, 0 for a NaN shift).
/// Sides are indexed 0 left, 1 right as this table sees them (`flip` exchanges the
/// samples' sides for a mirrored table).
#[derive(Clone, Copy)]
pub struct TableAt<'t> {
    pub(super) a: &'t Sample,
    pub(super) b: &'t Sample,
    pub(super) t: f64,
    pub(super) beyond_mm: f64,
    pub(super) held: bool,
    pub(super) flip: usize,
    /// 1/(the table's step), 1/mm.
    pub(super) inv_step_mm: f64,
    /// Makes the flange contacts the samples' solves left open.
    pub(super) solver: Option<&'t dyn SampleSolver>,
}

impl TableAt<'_> {
    /// The tread contact of one side (0 left, 1 right).
    #[inline(always)]
    pub fn tread(&self, side: usize) -> WheelContact {
        let s = side ^ self.flip;
        if self.held {
            self.a.tread[s]
        } else {
            lerp_wheel(&self.a.tread[s], &self.b.tread[s], self.t)
        }
    }

    /// The left and right tread contacts.
    #[inline(always)]
    pub fn treads(&self) -> [WheelContact; 2] {
        [self.tread(0), self.tread(1)]
    }

    /// The flange contact of one side (its position, angle, curvatures, Hertz and
    /// Kalker data; the gap is [`Self::flange_gaps_mm`]).
    #[inline(always)]
    pub fn flange(&self, side: usize) -> WheelContact {
        let s = side ^ self.flip;
        let a = self.a.flange_contact(s, self.solver);
        if self.held {
            a
        } else {
            lerp_wheel(&a, &self.b.flange_contact(s, self.solver), self.t)
        }
    }

    /// The left and right flange gaps, mm. Beyond the table's ends a rigid shift of δ
    /// further right closes the right gap and opens the left one by δ (the roll is held
    /// there too): holding the gaps instead would hold the flange force at its end
    /// value, and a worn flange whose contact lies past the end could not stop the
    /// wheelset (it ran hundreds of mm off the track on a worn S1002 in an R 300 m
    /// curve). A side without a flange candidate keeps its no-flange gap.
    #[inline(always)]
    pub fn flange_gaps_mm(&self) -> [f64; 2] {
        let gap = |x: &Sample, side: usize| x.flange[side ^ self.flip].gap_mm;
        if self.held {
            let go_on = |gap: f64, closing_mm: f64| {
                if gap >= NO_FLANGE_GAP_MM {
                    gap
                } else {
                    gap - closing_mm
                }
            };
            [
                go_on(gap(self.a, 0), -self.beyond_mm),
                go_on(gap(self.a, 1), self.beyond_mm),
            ]
        } else {
            [
                lerp(gap(self.a, 0), gap(self.b, 0), self.t),
                lerp(gap(self.a, 1), gap(self.b, 1), self.t),
            ]
        }
    }

    /// The slopes of the interval holding the shift; where held, those of the rigid
    /// shift beyond the ends (contacts constant, the gaps closing at 1 mm per mm).
    #[inline(always)]
    pub(crate) fn slopes(&self) -> TableSlopes {
        if self.held {
            let has = |side: usize| self.a.flange[side ^ self.flip].gap_mm < NO_FLANGE_GAP_MM;
            return TableSlopes {
                radius: [0.0; 2],
                tan_angle_per_mm: [0.0; 2],
                gap: [
                    if has(0) { 1.0 } else { 0.0 },
                    if has(1) { -1.0 } else { 0.0 },
                ],
            };
        }
        // Products with 1/h, not quotients: six per wheelset and time step.
        let inv_h = self.inv_step_mm;
        let d = |x: f64, y: f64| (y - x) * inv_h;
        let (a, b) = (self.a, self.b);
        let (l, r) = (self.flip, 1 - self.flip);
        TableSlopes {
            radius: [
                d(a.tread[l].rolling_radius_mm, b.tread[l].rolling_radius_mm),
                d(a.tread[r].rolling_radius_mm, b.tread[r].rolling_radius_mm),
            ],
            tan_angle_per_mm: [
                d(a.tan_angle[l], b.tan_angle[l]),
                d(a.tan_angle[r], b.tan_angle[r]),
            ],
            gap: [
                d(a.flange[l].gap_mm, b.flange[l].gap_mm),
                d(a.flange[r].gap_mm, b.flange[r].gap_mm),
            ],
        }
    }

    /// sin δ and cos δ of the tread contact angle `delta` that the table interpolated
    /// here, from the nearest sample's δ_k by the angle-sum formula with a short Taylor
    /// series for the small difference e = δ − δ_k (exact to rounding for |e| ≤ 0.05 rad:
    /// the first neglected terms are e⁹/9! and e¹⁰/10! < 1e-17); a larger difference (a
    /// jump of the contact point between samples) takes `sin_cos`.
    #[inline(always)]
    pub(crate) fn tread_sin_cos(&self, side: usize, delta: f64) -> (f64, f64) {
        let near = if !self.held && self.t >= 0.5 {
            self.b
        } else {
            self.a
        };
        let [dk, sk, ck] = near.trig[side ^ self.flip];
        let e = delta - dk;
        if e.abs() > 0.05 || e.is_nan() {
            return delta.sin_cos();
        }
        let e2 = e * e;
        // The factorials' reciprocals as constants: a quotient by a constant is a
        // division (rounding forbids the compiler to multiply by the reciprocal), seven
        // per call, two calls per wheelset and time step.
        let se =
            e * (1.0 - e2 * (1.0 / 6.0) * (1.0 - e2 * (1.0 / 20.0) * (1.0 - e2 * (1.0 / 42.0))));
        let ce = 1.0
            - e2 * 0.5
                * (1.0 - e2 * (1.0 / 12.0) * (1.0 - e2 * (1.0 / 30.0) * (1.0 - e2 * (1.0 / 56.0))));
        (sk * ce + ck * se, ck * ce - sk * se)
    }

    /// The whole state here (as [`super::table::WheelsetContactTable::lookup`] gives it).
    pub fn state(&self) -> WheelsetContactState {
        let mut s = if self.held {
            self.a.state_seen(self.flip, self.solver)
        } else {
            lerp_state(
                &self.a.state_seen(self.flip, self.solver),
                &self.b.state_seen(self.flip, self.solver),
                self.t,
            )
        };
        [s.left_flange.gap_mm, s.right_flange.gap_mm] = self.flange_gaps_mm();
        s
    }
}
