//! Creep forces and spin moment of one wheel–rail contact: Kalker's linear theory
//! (`../shared/reference/physics.md` §3) bounded by the sliding friction μ·N.
//!
//! Linear forces (SI units, G the shear modulus):
//! Fx = −G·a·b·C11·ξ, Fy = −G·a·b·C22·η − G·(ab)^1.5·C23·φ,
//! Mz = G·(ab)^1.5·C23·η − G·(ab)²·C33·φ.
//! Signs: a positive creepage makes the rail's force on the wheel oppose it.
//!
//! Saturation: the resultant |(Fx, Fy)| is bounded by μN by a factor ε ∈ [0, 1] that
//! scales Fx, Fy *and* Mz alike (the spin moment is carried by the same traction
//! field; scaling it with ε is a simplification — there is no separate spin
//! saturation as in FASTSIM or Polach's method — that keeps |Mz| at or below its linear
//! value and lets it vanish with the forces under full sliding). The law is
//! selectable; the default is Shen, Hedrick & Elkins (1983, VSD 12 suppl., "A
//! comparison of alternative creep force models for rail vehicle dynamic analysis"):
//! with β = |F_lin|/(μN), |F| = μN·(β − β²/3 + β³/27) for β ≤ 3, μN beyond.
//! ε is returned so that the dynamics can treat the creep forces implicitly
//! (F = ε·F_lin, with ε frozen over a step).

use serde::{Deserialize, Serialize};

use super::kalker::KalkerCoefficients;

/// Everything the creep law needs of one contact (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CreepInput {
    /// Normal force, N (≤ 0: no contact, no tangential force).
    pub normal_n: f64,
    /// Semi-axis along the rolling direction, m.
    pub a_m: f64,
    /// Semi-axis across the rolling direction, m.
    pub b_m: f64,
    /// Shear modulus G of the (common) material, Pa.
    pub shear_modulus_pa: f64,
    /// Kalker's coefficients for this ellipse's a/b.
    pub coeffs: KalkerCoefficients,
    /// Longitudinal creepage ξ, dimensionless.
    pub xi: f64,
    /// Lateral creepage η, dimensionless.
    pub eta: f64,
    /// Spin creepage φ, 1/m.
    pub phi_per_m: f64,
    /// Sliding friction coefficient μ, dimensionless.
    pub friction: f64,
}

/// Saturated creep forces of one contact, acting on the wheel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CreepForces {
    /// Longitudinal creep force, N.
    pub fx_n: f64,
    /// Lateral creep force, N.
    pub fy_n: f64,
    /// Spin moment about the contact normal, N·m.
    pub mz_nm: f64,
    /// Factor ε applied to the linear forces: 1 in the linear range, → 0 as the
    /// creepages grow; 0 only without normal load (μN = 0).
    pub saturation: f64,
}

/// How the resultant tangential force is bounded by μN.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SaturationLaw {
    /// Shen, Hedrick & Elkins (1983): cubic approach to μN, smooth at β = 3.
    #[default]
    ShenHedrickElkins,
    /// Linear until |F_lin| = μN, then capped at μN (a kink at full sliding).
    LinearCapped,
}

impl SaturationLaw {
    /// Saturation factor ε for the ratio β = |F_lin|/(μN) ≥ 0.
    #[inline(always)]
    pub fn factor(self, beta: f64) -> f64 {
        if beta.is_nan() || beta <= 0.0 {
            return 1.0;
        }
        match self {
            SaturationLaw::ShenHedrickElkins => {
                if beta <= 3.0 {
                    // Reciprocal constants: no divisions at every wheel and step.
                    1.0 - beta * (1.0 / 3.0) + beta * beta * (1.0 / 27.0)
                } else {
                    1.0 / beta
                }
            }
            SaturationLaw::LinearCapped => {
                if beta <= 1.0 {
                    1.0
                } else {
                    1.0 / beta
                }
            }
        }
    }
}

/// The linear (unsaturated) forces and moment of Kalker's theory: (Fx, Fy, Mz).
#[inline(always)]
pub fn linear_creep_forces(input: &CreepInput) -> (f64, f64, f64) {
    let ab = input.a_m * input.b_m;
    let g = input.shear_modulus_pa;
    let c = &input.coeffs;
    let sqrt_ab = ab.sqrt();
    let fx = -g * ab * c.c11 * input.xi;
    let fy = -g * ab * c.c22 * input.eta - g * ab * sqrt_ab * c.c23 * input.phi_per_m;
    let mz = g * ab * sqrt_ab * c.c23 * input.eta - g * ab * ab * c.c33 * input.phi_per_m;
    (fx, fy, mz)
}

/// Saturated creep forces with the default law (Shen–Hedrick–Elkins).
#[inline(always)]
pub fn creep_forces(input: &CreepInput) -> CreepForces {
    creep_forces_with(input, SaturationLaw::default())
}

/// Saturated creep forces with the given saturation law.
#[inline(always)]
pub fn creep_forces_with(input: &CreepInput, law: SaturationLaw) -> CreepForces {
    let bound = input.friction * input.normal_n;
    let loaded = bound > 0.0;
    if !loaded || input.a_m.is_nan() || input.b_m.is_nan() || input.a_m <= 0.0 || input.b_m <= 0.0 {
        // No normal load or no contact area: no tangential force can be transmitted.
        return CreepForces {
            fx_n: 0.0,
            fy_n: 0.0,
            mz_nm: 0.0,
            saturation: if loaded { 1.0 } else { 0.0 },
        };
    }
    let (fx, fy, mz) = linear_creep_forces(input);
    // |F| ≤ ~1e6 N: the squares cannot overflow, so the plain root replaces `hypot`
    // (several times cheaper; called at every wheel and step).
    let resultant = (fx * fx + fy * fy).sqrt();
    let eps = law.factor(resultant / bound);
    CreepForces {
        fx_n: eps * fx,
        fy_n: eps * fy,
        mz_nm: eps * mz,
        saturation: eps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::hertz::{Material, hertz_from_radii};
    use crate::contact::kalker::creep_coefficients;

    fn wheel_on_rail(xi: f64, eta: f64, phi: f64) -> CreepInput {
        let m = Material::default();
        let h = hertz_from_radii(80_000.0, 0.46, f64::INFINITY, 0.30, &m).unwrap();
        CreepInput {
            normal_n: 80_000.0,
            a_m: h.a_m,
            b_m: h.b_m,
            shear_modulus_pa: m.shear_modulus_pa(),
            coeffs: creep_coefficients(h.a_m / h.b_m, m.poisson),
            xi,
            eta,
            phi_per_m: phi,
            friction: 0.3,
        }
    }

    #[test]
    fn small_creepage_gives_kalker_linear_forces() {
        let input = wheel_on_rail(1e-7, -2e-7, 1e-6);
        let f = creep_forces(&input);
        let ab = input.a_m * input.b_m;
        let g = input.shear_modulus_pa;
        let c = input.coeffs;
        let fx = -g * ab * c.c11 * input.xi;
        let fy = -g * ab * c.c22 * input.eta - g * ab.powf(1.5) * c.c23 * input.phi_per_m;
        let mz = g * ab.powf(1.5) * c.c23 * input.eta - g * ab * ab * c.c33 * input.phi_per_m;
        // ε = 1 − β/3 + …: with β ~ 1e-4 the forces are linear to ~3e-5.
        assert!(f.saturation > 1.0 - 1e-4 && f.saturation <= 1.0);
        for (got, want) in [(f.fx_n, fx), (f.fy_n, fy), (f.mz_nm, mz)] {
            assert!((got - want).abs() <= 1e-4 * want.abs(), "{got} vs {want}");
        }
        // The capped law is exactly linear below μN.
        let f = creep_forces_with(&input, SaturationLaw::LinearCapped);
        let (lx, ly, lz) = linear_creep_forces(&input);
        assert_eq!((f.fx_n, f.fy_n, f.mz_nm, f.saturation), (lx, ly, lz, 1.0));
    }

    #[test]
    fn huge_creepage_saturates_at_friction_bound_in_creep_direction() {
        let mu_n = 0.3 * 80_000.0;
        for law in [
            SaturationLaw::ShenHedrickElkins,
            SaturationLaw::LinearCapped,
        ] {
            for (xi, eta) in [(0.05, 0.0), (0.0, -0.05), (0.03, 0.04), (-1.0, 0.2)] {
                let input = wheel_on_rail(xi, eta, 0.0);
                let f = creep_forces_with(&input, law);
                let (fx, fy, _) = linear_creep_forces(&input);
                let resultant = f.fx_n.hypot(f.fy_n);
                assert!(
                    (resultant - mu_n).abs() < 1e-9 * mu_n,
                    "{law:?}: {resultant}"
                );
                // Direction preserved: parallel to the linear force.
                let cross = f.fx_n * fy - f.fy_n * fx;
                assert!(cross.abs() < 1e-9 * resultant * fx.hypot(fy));
                assert!(f.fx_n * fx + f.fy_n * fy > 0.0);
                // The force opposes the creepage.
                assert!(f.fx_n * xi <= 0.0 && f.fy_n * eta <= 0.0);
            }
        }
    }

    #[test]
    fn shen_hedrick_elkins_is_monotone_bounded_and_smooth_at_full_slip() {
        let law = SaturationLaw::ShenHedrickElkins;
        let mut prev = 0.0;
        for i in 1..=600 {
            let beta = i as f64 * 0.01;
            let f = beta * law.factor(beta);
            assert!(f >= prev - 1e-15 && f <= 1.0 + 1e-15, "β {beta}: {f}");
            prev = f;
        }
        // β − β²/3 + β³/27 has zero slope and value 1 at β = 3: continuous to C1.
        let below = 3.0 * law.factor(3.0);
        assert!((below - 1.0).abs() < 1e-15);
        let h = 1e-6;
        let slope = ((3.0 - h) * law.factor(3.0 - h) - below) / -h;
        assert!(slope.abs() < 1e-5);
    }

    #[test]
    fn spin_moment_is_scaled_with_the_forces() {
        let input = wheel_on_rail(0.01, 0.004, 0.5);
        let f = creep_forces(&input);
        let (_, _, mz) = linear_creep_forces(&input);
        assert!(f.saturation < 0.5);
        assert!((f.mz_nm - f.saturation * mz).abs() < 1e-12 * mz.abs());
    }

    #[test]
    fn pure_spin_produces_lateral_force_towards_negative_spin() {
        // Fy = −G(ab)^1.5·C23·φ: positive spin pushes the wheel to −y (physics.md §3).
        let f = creep_forces(&wheel_on_rail(0.0, 0.0, 0.2));
        assert!(f.fy_n < 0.0 && f.fx_n == 0.0 && f.mz_nm < 0.0);
    }

    #[test]
    fn unloaded_contact_transmits_nothing() {
        let mut input = wheel_on_rail(0.01, 0.01, 0.1);
        input.normal_n = 0.0;
        let f = creep_forces(&input);
        assert_eq!(
            (f.fx_n, f.fy_n, f.mz_nm, f.saturation),
            (0.0, 0.0, 0.0, 0.0)
        );
        input.normal_n = -5.0;
        assert_eq!(creep_forces(&input).fx_n, 0.0);
    }

    #[test]
    fn saturation_law_reads_from_scenario_names() {
        let law: SaturationLaw = serde_json::from_str("\"linear_capped\"").unwrap();
        assert_eq!(law, SaturationLaw::LinearCapped);
        let law: SaturationLaw = serde_json::from_str("\"shen_hedrick_elkins\"").unwrap();
        assert_eq!(law, SaturationLaw::ShenHedrickElkins);
    }
}
