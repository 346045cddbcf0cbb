//! One wear step (eq 8–10): the wear loads w_ij of the section kinds run in the step,
//! weighted by the lengths l_j run on them, give the mass W_i removed from every
//! profile element of every wheel (eq 8); the mass becomes a radius decrement
//! Δr_i = W_i / (ρ·2π·r_i·Δy) (eq 9) and the worn radii r_i − Δr_i (eq 10).
//!
//! Wheels are numbered as in [`super::section`]: index = 2·wheelset + (0 left, 1 right),
//! wheelset 0 leading *in the vehicle's own forward direction*. When the vehicle runs
//! the other way (a line's B→A direction without turning the vehicle) its last wheelset
//! leads and its right wheels run on the travel-left rail, so travel-frame wheel k is
//! vehicle wheel `n − 1 − k` ([`Orientation::vehicle_wheel`]). Each wheel keeps its own
//! profile coordinates, so profile elements are not re-indexed.

use serde::{Deserialize, Serialize};

/// Density of wheel steel, kg/m³ (`../shared/reference/physics.md` §5).
pub const WHEEL_STEEL_DENSITY_KG_PER_M3: f64 = 7850.0;

/// Which end of the vehicle leads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Orientation {
    /// Vehicle wheelset 0 leads, vehicle right = travel right.
    Forward,
    /// The vehicle runs backwards: its last wheelset leads, its right wheels run on the
    /// rail to the left of the direction of travel.
    Reversed,
}

impl Orientation {
    /// The vehicle wheel that sits at travel-frame wheel position `travel_wheel`
    /// (same numbering) of a vehicle with `n_wheels` wheels.
    pub fn vehicle_wheel(self, travel_wheel: usize, n_wheels: usize) -> usize {
        match self {
            Self::Forward => travel_wheel,
            Self::Reversed => n_wheels - 1 - travel_wheel,
        }
    }
}

/// Wear load of every wheel of the vehicle per metre run on one section kind, in the
/// vehicle's wheel order (eq 6–7), with the tightest rail curvature each element
/// contacted. All wheels share one element grid `y0_mm + i·dy_mm` in their own profile
/// coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelWearLoads {
    pub y0_mm: f64,
    pub dy_mm: f64,
    /// mg per metre run, `[wheel][element]`.
    pub wear_mg_per_m: Vec<Vec<f64>>,
    /// Tightest (largest convex) rail curvature contacted, 1/mm, `[wheel][element]`;
    /// 0 where the element made no contact.
    pub max_rail_curvature_per_mm: Vec<Vec<f64>>,
}

impl WheelWearLoads {
    /// Re-orders loads computed in the travel frame (travel wheel order) into the
    /// vehicle's wheel order.
    pub fn into_vehicle_order(self, orientation: Orientation) -> Self {
        let n = self.wear_mg_per_m.len();
        let pick = |rows: &Vec<Vec<f64>>| -> Vec<Vec<f64>> {
            (0..n)
                .map(|v| rows[orientation.vehicle_wheel(v, n)].clone())
                .collect()
        };
        Self {
            y0_mm: self.y0_mm,
            dy_mm: self.dy_mm,
            wear_mg_per_m: pick(&self.wear_mg_per_m),
            max_rail_curvature_per_mm: pick(&self.max_rail_curvature_per_mm),
        }
    }

    /// Total wear mass rate of one wheel, mg/m.
    pub fn wheel_total_mg_per_m(&self, wheel: usize) -> f64 {
        self.wear_mg_per_m[wheel].iter().sum()
    }
}

/// Why the loads of a step could not be combined.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StepError {
    #[error(
        "wear load grid (y0 {got_y0_mm} mm, dy {got_dy_mm} mm, {got_wheels} wheels × {got_elements} \
         elements) does not match the step's grid (y0 {y0_mm} mm, dy {dy_mm} mm, {wheels} × {elements})"
    )]
    GridMismatch {
        y0_mm: f64,
        dy_mm: f64,
        wheels: usize,
        elements: usize,
        got_y0_mm: f64,
        got_dy_mm: f64,
        got_wheels: usize,
        got_elements: usize,
    },
    #[error("a vehicle of {0} wheels has no wheelsets to take end for end")]
    OddWheels(usize),
    #[error("section length must be finite and ≥ 0, got {0} m")]
    BadLength(f64),
    #[error("wheel {wheel}: radius at element {element} is {radius_mm} mm (must be > 0)")]
    BadRadius {
        wheel: usize,
        element: usize,
        radius_mm: f64,
    },
}

/// The wear of one step on every wheel: eq 8 accumulated section by section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepWear {
    pub y0_mm: f64,
    pub dy_mm: f64,
    /// W_i, mg removed in the step, `[wheel][element]`.
    pub mass_mg: Vec<Vec<f64>>,
    /// Tightest rail curvature contacted during the step, 1/mm, `[wheel][element]`.
    pub max_rail_curvature_per_mm: Vec<Vec<f64>>,
}

impl StepWear {
    /// An empty step on `wheels` wheels of `elements` elements.
    pub fn new(y0_mm: f64, dy_mm: f64, wheels: usize, elements: usize) -> Self {
        Self {
            y0_mm,
            dy_mm,
            mass_mg: vec![vec![0.0; elements]; wheels],
            max_rail_curvature_per_mm: vec![vec![0.0; elements]; wheels],
        }
    }

    /// Adds `length_m` metres of a section kind with loads `loads` (eq 8, one term).
    /// Callers add kinds in a fixed order so the sum is reproducible.
    pub fn add(&mut self, loads: &WheelWearLoads, length_m: f64) -> Result<(), StepError> {
        if !(length_m.is_finite() && length_m >= 0.0) {
            return Err(StepError::BadLength(length_m));
        }
        let wheels = self.mass_mg.len();
        let elements = self.mass_mg.first().map_or(0, Vec::len);
        let grid_ok = loads.y0_mm == self.y0_mm
            && loads.dy_mm == self.dy_mm
            && loads.wear_mg_per_m.len() == wheels
            && loads.max_rail_curvature_per_mm.len() == wheels
            && loads.wear_mg_per_m.iter().all(|w| w.len() == elements)
            && loads
                .max_rail_curvature_per_mm
                .iter()
                .all(|w| w.len() == elements);
        if !grid_ok {
            return Err(StepError::GridMismatch {
                y0_mm: self.y0_mm,
                dy_mm: self.dy_mm,
                wheels,
                elements,
                got_y0_mm: loads.y0_mm,
                got_dy_mm: loads.dy_mm,
                got_wheels: loads.wear_mg_per_m.len(),
                got_elements: loads.wear_mg_per_m.first().map_or(0, Vec::len),
            });
        }
        if length_m == 0.0 {
            return Ok(());
        }
        for (acc, w) in self.mass_mg.iter_mut().zip(&loads.wear_mg_per_m) {
            for (a, x) in acc.iter_mut().zip(w) {
                *a += x * length_m;
            }
        }
        for (acc, k) in self
            .max_rail_curvature_per_mm
            .iter_mut()
            .zip(&loads.max_rail_curvature_per_mm)
        {
            for (a, x) in acc.iter_mut().zip(k) {
                *a = a.max(*x);
            }
        }
        Ok(())
    }

    /// Adds `length_m` metres of loads with the vehicle's wheelsets taken end for end:
    /// wheel v receives what `loads` give the wheel on the same side of wheelset
    /// n − 1 − w (a reversed run taken as the mirror image of a forward one).
    pub fn add_end_for_end(
        &mut self,
        loads: &WheelWearLoads,
        length_m: f64,
    ) -> Result<(), StepError> {
        let n = loads.wear_mg_per_m.len();
        if !n.is_multiple_of(2) {
            return Err(StepError::OddWheels(n));
        }
        let pick = |rows: &[Vec<f64>]| -> Vec<Vec<f64>> {
            (0..n).map(|v| rows[fore_aft(v, n)].clone()).collect()
        };
        let swapped = WheelWearLoads {
            y0_mm: loads.y0_mm,
            dy_mm: loads.dy_mm,
            wear_mg_per_m: pick(&loads.wear_mg_per_m),
            max_rail_curvature_per_mm: pick(&loads.max_rail_curvature_per_mm),
        };
        self.add(&swapped, length_m)
    }

    /// Gives wheelsets w and n − 1 − w the mean of their masses (and the larger of
    /// their contacted curvatures) on each side: for sums of the same terms in another
    /// order, which differ by rounding only.
    pub fn make_fore_aft_symmetric(&mut self) {
        let n = self.mass_mg.len();
        if !n.is_multiple_of(2) {
            return;
        }
        for v in 0..n {
            let u = fore_aft(v, n);
            if u <= v {
                continue;
            }
            let (a, b) = self.mass_mg.split_at_mut(u);
            for (x, y) in a[v].iter_mut().zip(b[0].iter_mut()) {
                let m = 0.5 * (*x + *y);
                *x = m;
                *y = m;
            }
            let (a, b) = self.max_rail_curvature_per_mm.split_at_mut(u);
            for (x, y) in a[v].iter_mut().zip(b[0].iter_mut()) {
                let m = x.max(*y);
                *x = m;
                *y = m;
            }
        }
    }

    /// Scales the wear mass by `factor` (a share of the step's distance at the same
    /// loads); the contacted rail curvatures stay.
    pub fn scale(&mut self, factor: f64) {
        for m in self.mass_mg.iter_mut().flatten() {
            *m *= factor;
        }
    }

    /// Total mass removed from one wheel in the step, mg.
    pub fn wheel_total_mg(&self, wheel: usize) -> f64 {
        self.mass_mg[wheel].iter().sum()
    }
}

/// The vehicle wheel on the same side of the wheelset at the other end of a vehicle
/// of `n_wheels` wheels: wheelset w ↔ n/2 − 1 − w.
pub fn fore_aft(v: usize, n_wheels: usize) -> usize {
    n_wheels - 2 - 2 * (v / 2) + v % 2
}

/// Radius decrements of one wheel (eq 9), mm: Δr_i = W_i / (ρ·2π·r_i·Δy).
/// `radius_mm[i]` is the wheel's radius at element i before the step.
pub fn radius_decrements_mm(
    mass_mg: &[f64],
    radius_mm: &[f64],
    dy_mm: f64,
    density_kg_per_m3: f64,
) -> Vec<f64> {
    // mg → kg is 1e-6, each mm → m is 1e-3 (r and Δy: 1e-6), m → mm is 1e3: net 1e3.
    mass_mg
        .iter()
        .zip(radius_mm)
        .map(|(w, r)| 1e3 * w / (density_kg_per_m3 * 2.0 * std::f64::consts::PI * r * dy_mm))
        .collect()
}

/// Mass of the annuli between radii `before_mm` and `after_mm` (one per element of width
/// `dy_mm`), mg: the exact volume π(r² − r_w²)·Δy, used to check eq 9 independently.
pub fn annulus_mass_mg(before_mm: &[f64], after_mm: &[f64], dy_mm: f64, density: f64) -> f64 {
    // mm³ → m³ is 1e-9, kg → mg is 1e6.
    before_mm
        .iter()
        .zip(after_mm)
        .map(|(r, rw)| std::f64::consts::PI * (r * r - rw * rw) * dy_mm)
        .sum::<f64>()
        * density
        * 1e-3
}

/// Linearised mass of radius decrements, mg: ρ·Σ 2π r_i Δr_i Δy (the inverse of eq 9).
pub fn decrement_mass_mg(radius_mm: &[f64], dr_mm: &[f64], dy_mm: f64, density: f64) -> f64 {
    radius_mm
        .iter()
        .zip(dr_mm)
        .map(|(r, dr)| 2.0 * std::f64::consts::PI * r * dr * dy_mm)
        .sum::<f64>()
        * density
        * 1e-3
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loads(wheels: usize, elements: usize, f: impl Fn(usize, usize) -> f64) -> WheelWearLoads {
        WheelWearLoads {
            y0_mm: -70.0,
            dy_mm: 1.0,
            wear_mg_per_m: (0..wheels)
                .map(|w| (0..elements).map(|i| f(w, i)).collect())
                .collect(),
            max_rail_curvature_per_mm: (0..wheels)
                .map(|w| (0..elements).map(|i| f(w, i) / 300.0).collect())
                .collect(),
        }
    }

    #[test]
    fn loads_taken_end_for_end_give_each_wheel_the_other_end_s_wheel_on_its_side() {
        // Wheels 2w + side; wheelset w ↔ 3 − w on an eight-wheel vehicle.
        assert_eq!(
            (0..8).map(|v| fore_aft(v, 8)).collect::<Vec<_>>(),
            [6, 7, 4, 5, 2, 3, 0, 1]
        );
        assert_eq!(
            (0..4).map(|v| fore_aft(v, 4)).collect::<Vec<_>>(),
            [2, 3, 0, 1]
        );
        let l = loads(8, 3, |w, i| (10 * w + i) as f64);
        let mut plain = StepWear::new(-70.0, 1.0, 8, 3);
        plain.add(&l, 2.0).unwrap();
        let mut swapped = StepWear::new(-70.0, 1.0, 8, 3);
        swapped.add_end_for_end(&l, 2.0).unwrap();
        for v in 0..8 {
            assert_eq!(
                swapped.mass_mg[v],
                plain.mass_mg[fore_aft(v, 8)],
                "wheel {v}"
            );
            assert_eq!(
                swapped.max_rail_curvature_per_mm[v],
                plain.max_rail_curvature_per_mm[fore_aft(v, 8)]
            );
        }
        // A forward load and its end-for-end twin sum to the same on both ends (but for
        // rounding, which the symmetrisation takes out bit for bit).
        let one = loads(8, 3, |v, i| 0.1 * (v + 1) as f64 + 0.3 * i as f64);
        let mut both = StepWear::new(-70.0, 1.0, 8, 3);
        both.add(&one, 0.7).unwrap();
        both.add_end_for_end(&one, 0.7).unwrap();
        both.make_fore_aft_symmetric();
        for v in 0..8 {
            assert_eq!(both.mass_mg[v], both.mass_mg[fore_aft(v, 8)]);
            let expect = 0.7 * 0.1 * (v + 1 + fore_aft(v, 8) + 1) as f64;
            assert!((both.mass_mg[v][0] - expect).abs() < 1e-12, "{v}");
        }
        let odd = loads(3, 3, |_, _| 1.0);
        let mut s3 = StepWear::new(-70.0, 1.0, 3, 3);
        assert_eq!(s3.add_end_for_end(&odd, 1.0), Err(StepError::OddWheels(3)));
    }

    #[test]
    fn one_milligram_on_a_1mm_ring_of_a_460mm_wheel_is_44_nanometres() {
        // Volume 1 mg / 7.85 mg/mm³ = 0.12739 mm³ spread over 2π·460·1 mm² of surface.
        let dr = radius_decrements_mm(&[1.0], &[460.0], 1.0, WHEEL_STEEL_DENSITY_KG_PER_M3);
        let expect = (1.0 / 7.85) / (2.0 * std::f64::consts::PI * 460.0);
        assert!((dr[0] - expect).abs() < 1e-12 * expect.max(1.0), "{dr:?}");
        assert!((dr[0] - 4.407e-5).abs() < 1e-8);
    }

    #[test]
    fn a_hand_calculated_tread_load_wears_the_hand_calculated_depth() {
        // Units end to end, eq 2 → eq 5 → eq 8 → eq 9. By hand: creep work Tγ = 100 N
        // (= J/m) with k_r = 2.5e-4 mg/(m·N) removes 2.5e-2 mg per metre; over 1000 km
        // 25 000 mg = 25 g = 3.185 cm³ of steel (ρ = 7.85 g/cm³). Spread over a 20 mm
        // band of a 460 mm wheel (surface 2π·460·20 = 57 805 mm²) that is a mean depth
        // of 3185 mm³ / 57 805 mm² = 0.0551 mm.
        use crate::wear::distribution::deposit;
        use crate::wear::laws::{EnergyLaw, TreadWork, WearLaw};
        let law = EnergyLaw::default();
        assert_eq!(law.k_r_mg_per_m_n, 2.5e-4);
        let work = TreadWork {
            fx_n: -10_000.0,
            xi: 0.01,
            normal_n: 60_000.0,
            a_m: 6e-3,
            b_m: 10e-3,
            ..TreadWork::default()
        };
        let rate_mg_per_m = law.tread_mg_per_m(&work);
        assert!((rate_mg_per_m - 2.5e-2).abs() < 1e-15);
        let (y0, n) = (-70.0, 131);
        let mut row = vec![0.0; n];
        // The contact band is 2b = 20 mm wide, centred on the datum.
        deposit(&mut row, y0, 1.0, 0.0, 10.0, rate_mg_per_m);
        let load = WheelWearLoads {
            y0_mm: y0,
            dy_mm: 1.0,
            wear_mg_per_m: vec![row],
            max_rail_curvature_per_mm: vec![vec![0.0; n]],
        };
        let mut step = StepWear::new(y0, 1.0, 1, n);
        step.add(&load, 1.0e6).unwrap();
        assert!((step.wheel_total_mg(0) - 25_000.0).abs() < 1e-6);
        let radius = vec![460.0; n];
        let dr = radius_decrements_mm(&step.mass_mg[0], &radius, 1.0, 7850.0);
        let band: Vec<f64> = dr.iter().copied().filter(|d| *d > 0.0).collect();
        let mean_over_20_mm = band.iter().sum::<f64>() / 20.0;
        assert!(
            (mean_over_20_mm - 0.0551).abs() < 0.0005,
            "mean depth {mean_over_20_mm} mm over {} elements",
            band.len()
        );
    }

    #[test]
    fn step_mass_balance_sections_equal_radius_decrements_and_annuli() {
        // Three section kinds, 8 wheels, 140 elements; W_i = Σ_j w_ij l_j (eq 8).
        let kinds = [
            (
                loads(8, 140, |w, i| 1e-5 * (1.0 + ((w * 7 + i) % 13) as f64)),
                4.0e5,
            ),
            (
                loads(8, 140, |w, i| if i > 100 { 3e-4 * w as f64 } else { 0.0 }),
                2.5e5,
            ),
            (loads(8, 140, |_, i| 1e-6 * i as f64), 8.5e5),
        ];
        let mut step = StepWear::new(-70.0, 1.0, 8, 140);
        for (l, len) in &kinds {
            step.add(l, *len).unwrap();
        }
        for wheel in 0..8 {
            let sections: f64 = kinds
                .iter()
                .map(|(l, len)| l.wheel_total_mg_per_m(wheel) * len)
                .sum();
            let radius: Vec<f64> = (0..140)
                .map(|i| 460.0 + 0.2 * (i as f64 - 70.0).abs())
                .collect();
            let dr = radius_decrements_mm(&step.mass_mg[wheel], &radius, 1.0, 7850.0);
            let worn: Vec<f64> = radius.iter().zip(&dr).map(|(r, d)| r - d).collect();
            let linear = decrement_mass_mg(&radius, &dr, 1.0, 7850.0);
            let exact = annulus_mass_mg(&radius, &worn, 1.0, 7850.0);
            assert!((step.wheel_total_mg(wheel) - sections).abs() <= 1e-9 * sections);
            assert!(
                (linear - sections).abs() <= 0.01 * sections,
                "{linear} vs {sections}"
            );
            // Realistic step masses (a few grams) wear microns: linearisation error ≪ 1 %.
            assert!(sections > 100.0);
            assert!(
                (exact - sections).abs() <= 0.01 * sections,
                "{exact} vs {sections}"
            );
        }
        // The curvature record keeps the tightest contact, not a sum.
        let expect = (3e-4 * 3.0_f64).max(1e-5 * (1.0 + ((3 * 7 + 120) % 13) as f64)) / 300.0;
        assert_eq!(
            step.max_rail_curvature_per_mm[3][120],
            expect.max(1e-6 * 120.0 / 300.0)
        );
    }

    #[test]
    fn running_backwards_swaps_leading_trailing_and_left_right() {
        assert_eq!(Orientation::Reversed.vehicle_wheel(0, 8), 7);
        assert_eq!(Orientation::Reversed.vehicle_wheel(1, 8), 6);
        assert_eq!(Orientation::Forward.vehicle_wheel(5, 8), 5);
        let travel = loads(8, 3, |w, _| w as f64);
        let v = travel.into_vehicle_order(Orientation::Reversed);
        // Travel-frame leading left wheel (0) is the vehicle's last right wheel (7).
        assert_eq!(v.wear_mg_per_m[7], vec![0.0; 3]);
        assert_eq!(v.wear_mg_per_m[0], vec![7.0; 3]);
    }

    #[test]
    fn mismatched_grids_are_refused() {
        let mut step = StepWear::new(-70.0, 1.0, 8, 140);
        let mut l = loads(8, 140, |_, _| 1.0);
        l.dy_mm = 0.5;
        assert!(matches!(
            step.add(&l, 1.0),
            Err(StepError::GridMismatch { .. })
        ));
        assert_eq!(
            step.add(&loads(8, 140, |_, _| 1.0), -1.0),
            Err(StepError::BadLength(-1.0))
        );
    }
}
