//! What the dynamics reads of a contact table besides its samples: the slopes of every
//! interval (rolling radius, tangent of the contact angle, flange gaps) and the sine and
//! cosine of every sample's tread contact angle.

use super::geometry::NO_FLANGE_GAP_MM;
use super::table::{WheelsetContactState, WheelsetContactTable};

/// Slopes of a table at one shift, per mm of shift.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct TableSlopes {
    pub(crate) radius: [f64; 2],
    pub(crate) tan_angle_per_mm: [f64; 2],
    pub(crate) gap: [f64; 2],
}

/// Slopes of every interval of a contact table (interval k between samples k and k+1),
/// made once per table ([`WheelsetContactTable::slopes`]): the integrator reads one
/// entry per wheelset and step instead of evaluating four tangents, and the section
/// runs of a wear step that share the table share them.
/// Indexed by the position on its table's grid (`WheelsetContactTable::position`).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SlopeTable {
    slopes: Vec<TableSlopes>,
    /// Below the first and beyond the last sample: the contacts are held, the flange
    /// gaps go on with the shift (`WheelsetContactTable::flange_gaps_at`).
    beyond: [TableSlopes; 2],
    /// Per sample and side (0 left, 1 right): tread contact angle δ, sin δ, cos δ.
    tread_trig: Vec<[[f64; 3]; 2]>,
}

impl SlopeTable {
    pub(crate) fn of(t: &WheelsetContactTable) -> Self {
        let h = t.step_mm();
        let d = |x: f64, y: f64| (y - x) / h;
        let slopes = t
            .states()
            .windows(2)
            .map(|w| {
                let (a, b) = (&w[0], &w[1]);
                TableSlopes {
                    radius: [
                        d(a.left.rolling_radius_mm, b.left.rolling_radius_mm),
                        d(a.right.rolling_radius_mm, b.right.rolling_radius_mm),
                    ],
                    tan_angle_per_mm: [
                        d(
                            a.left.contact_angle_rad.tan(),
                            b.left.contact_angle_rad.tan(),
                        ),
                        d(
                            a.right.contact_angle_rad.tan(),
                            b.right.contact_angle_rad.tan(),
                        ),
                    ],
                    gap: [
                        d(a.left_flange.gap_mm, b.left_flange.gap_mm),
                        d(a.right_flange.gap_mm, b.right_flange.gap_mm),
                    ],
                }
            })
            .collect();
        let trig = |d: f64| {
            let (sd, cd) = d.sin_cos();
            [d, sd, cd]
        };
        let tread_trig = t
            .states()
            .iter()
            .map(|s| {
                [
                    trig(s.left.contact_angle_rad),
                    trig(s.right.contact_angle_rad),
                ]
            })
            .collect();
        let beyond = |s: &WheelsetContactState| TableSlopes {
            radius: [0.0; 2],
            tan_angle_per_mm: [0.0; 2],
            gap: [
                if s.left_flange.gap_mm >= NO_FLANGE_GAP_MM {
                    0.0
                } else {
                    1.0
                },
                if s.right_flange.gap_mm >= NO_FLANGE_GAP_MM {
                    0.0
                } else {
                    -1.0
                },
            ],
        };
        let states = t.states();
        Self {
            slopes,
            beyond: [beyond(&states[0]), beyond(&states[states.len() - 1])],
            tread_trig,
        }
    }

    /// sin δ and cos δ of the tread contact angle `delta` that the table interpolated at
    /// its position `u`, from the nearest sample's δ_k by the angle-sum formula with a short
    /// Taylor series for the small difference e = δ − δ_k (exact to rounding for
    /// |e| ≤ 0.05 rad: the first neglected terms are e⁹/9! and e¹⁰/10! < 1e-17); a larger
    /// difference (a jump of the contact point between samples) takes `sin_cos`.
    #[inline(always)]
    pub(crate) fn tread_sin_cos(&self, u: f64, side: usize, delta: f64) -> (f64, f64) {
        let u = u.max(0.0);
        let k = ((u + 0.5) as usize).min(self.tread_trig.len() - 1);
        let [dk, sk, ck] = self.tread_trig[k][side];
        let e = delta - dk;
        if e.abs() > 0.05 || e.is_nan() {
            return delta.sin_cos();
        }
        let e2 = e * e;
        let se = e * (1.0 - e2 / 6.0 * (1.0 - e2 / 20.0 * (1.0 - e2 / 42.0)));
        let ce = 1.0 - e2 / 2.0 * (1.0 - e2 / 12.0 * (1.0 - e2 / 30.0 * (1.0 - e2 / 56.0)));
        (sk * ce + ck * se, ck * ce - sk * se)
    }

    /// The slopes of the interval holding the table position `u`
    /// (`WheelsetContactTable::position`; those of the held ends beyond the table).
    #[inline(always)]
    pub(crate) fn at(&self, u: f64) -> TableSlopes {
        if u < 0.0 {
            return self.beyond[0];
        }
        if u >= self.slopes.len() as f64 {
            return self.beyond[1];
        }
        // NaN falls through to the first interval.
        let k = (u.max(0.0) as usize).min(self.slopes.len() - 1);
        self.slopes[k]
    }
}
