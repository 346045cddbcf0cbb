//! Wear laws: the mass a wheel loses per metre rolled at one contact, from the work of
//! the tangential forces there.
//!
//! - [`EnergyLaw`]: the paper's law, eq 2 (tread, creep work) and eq 3 (flange,
//!   sliding friction work).
//! - [`UsfdLaw`]: the University of Sheffield Tγ/A wear function (Braghin, Lewis,
//!   Dwyer-Joyce & Bruni, Wear 261 (2006) 1253–1264; physics.md §5), with its mild,
//!   severe and catastrophic regimes.
//!
//! A scenario names its law through [`WearLawConfig`] (`law = "energy"` or
//! `law = "usfd"`, with the coefficients; missing coefficients take the defaults).

use serde::{Deserialize, Serialize};

/// What happens at a tread (creep) contact, per metre rolled.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TreadWork {
    /// Longitudinal creep force on the wheel, N.
    pub fx_n: f64,
    /// Lateral creep force on the wheel, N.
    pub fy_n: f64,
    /// Longitudinal creepage ξ, dimensionless.
    pub xi: f64,
    /// Lateral creepage η, dimensionless.
    pub eta: f64,
    /// Normal force, N.
    pub normal_n: f64,
    /// Contact semi-axis along rolling, m.
    pub a_m: f64,
    /// Contact semi-axis across rolling, m.
    pub b_m: f64,
}

impl TreadWork {
    /// The frictional work per metre rolled, Tγ = |Fx·ξ + Fy·η|, N (= J/m). The creep
    /// force opposes the creepage, so Fx·ξ + Fy·η ≤ 0 is the power taken out of the
    /// motion; its magnitude is what is dissipated.
    pub fn t_gamma_n(&self) -> f64 {
        (self.fx_n * self.xi + self.fy_n * self.eta).abs()
    }
}

/// What happens at a flange (sliding) contact, per metre travelled.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlangeWork {
    /// Friction force at the flange, N.
    pub friction_n: f64,
    /// Sliding speed at the flange contact, m/s.
    pub sliding_speed_m_per_s: f64,
    /// Travelling speed of the vehicle, m/s.
    pub speed_m_per_s: f64,
    /// Normal force at the flange, N.
    pub normal_n: f64,
    /// Contact semi-axis along rolling, m.
    pub a_m: f64,
    /// Contact semi-axis across rolling, m.
    pub b_m: f64,
}

impl FlangeWork {
    /// Friction work per metre travelled, F_f·Δv_s/v, N (= J/m); 0 at standstill.
    pub fn t_gamma_n(&self) -> f64 {
        if self.speed_m_per_s.is_nan() || self.speed_m_per_s.abs() <= f64::MIN_POSITIVE {
            return 0.0;
        }
        (self.friction_n * self.sliding_speed_m_per_s / self.speed_m_per_s).abs()
    }
}

/// A wear law: mass removed from the wheel per metre rolled, mg/m.
pub trait WearLaw: Send + Sync {
    /// Tread contact (creep work), mg per metre rolled.
    fn tread_mg_per_m(&self, w: &TreadWork) -> f64;
    /// Flange contact (sliding work), mg per metre travelled.
    fn flange_mg_per_m(&self, w: &FlangeWork) -> f64;
}

/// Why a wear-law configuration is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WearLawError {
    #[error("wear law {law}: {field} must be finite and non-negative, got {value}")]
    BadCoefficient {
        law: &'static str,
        field: &'static str,
        value: f64,
    },
    #[error(
        "wear law usfd: regime limits must satisfy 0 < mild_limit ≤ catastrophic_limit, \
         got mild_limit = {mild}, catastrophic_limit = {catastrophic} N/mm²"
    )]
    BadRegimeLimits { mild: f64, catastrophic: f64 },
}

fn check(law: &'static str, field: &'static str, value: f64) -> Result<(), WearLawError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(WearLawError::BadCoefficient { law, field, value })
    }
}

/// The paper's energy law (eq 2–3): ∂m/∂s = k_r·|Fx·ξ + Fy·η| on the tread and
/// ∂m/∂s = k_s·F_f·Δv_s/v on the flange.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnergyLaw {
    /// Tread (rolling) wear coefficient k_r, mg/(m·N). Default 2.5e-4: the mild-regime
    /// slope of the BR wear function, 0.25 µg/(m·mm²) per N/mm² (Pearce & Sherratt, Wear
    /// 144 (1991) 343–351; physics.md §5 "BR mild"), the value measured on wheel treads
    /// in service, which is where treads run (Tγ/A < 10.4 N/mm²). Larger values wear
    /// faster in proportion: the USFD twin-disc slope 5.3e-3 gives mileages twenty
    /// times shorter than physics.md §8.
    pub k_r_mg_per_m_n: f64,
    /// Flange (sliding) wear coefficient k_s, mg/(m·N). Default 2.5e-3: ten times k_r,
    /// as flange contacts run in the severe regime, whose BR plateau 25 µg/(m·mm²) is ten
    /// times the mild rate at the regime limit 10.4 N/mm² (Pearce & Sherratt 1991;
    /// physics.md §5 "severe regimes about ten times higher").
    pub k_s_mg_per_m_n: f64,
}

impl Default for EnergyLaw {
    fn default() -> Self {
        Self {
            k_r_mg_per_m_n: 2.5e-4,
            k_s_mg_per_m_n: 2.5e-3,
        }
    }
}

impl EnergyLaw {
    pub fn validate(&self) -> Result<(), WearLawError> {
        check("energy", "k_r_mg_per_m_n", self.k_r_mg_per_m_n)?;
        check("energy", "k_s_mg_per_m_n", self.k_s_mg_per_m_n)
    }
}

impl WearLaw for EnergyLaw {
    fn tread_mg_per_m(&self, w: &TreadWork) -> f64 {
        self.k_r_mg_per_m_n * w.t_gamma_n()
    }

    fn flange_mg_per_m(&self, w: &FlangeWork) -> f64 {
        self.k_s_mg_per_m_n * w.t_gamma_n()
    }
}

/// The USFD Tγ/A wear function (Braghin et al. 2006, twin-disc R8T wheel on UIC60
/// 900A rail): wear rate K in µg per metre rolled per mm² of contact area against the
/// wear index Tγ/A in N/mm², A = π·a·b. Mass per metre rolled = K·A (µg/m) = K·A/1000
/// (mg/m). Defaults are physics.md §5 (thresholds confirmed, coefficients unconfirmed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UsfdLaw {
    /// Mild regime slope, K = slope·Tγ/A, µg/(m·mm²) per N/mm². Default 5.3.
    pub mild_slope: f64,
    /// Upper end of the mild regime, N/mm². Default 10.4.
    pub mild_limit_n_per_mm2: f64,
    /// Severe regime plateau K, µg/(m·mm²). Default 55.0.
    pub severe_rate: f64,
    /// Start of the catastrophic regime, N/mm². Default 77.2.
    pub catastrophic_limit_n_per_mm2: f64,
    /// Catastrophic regime K = slope·Tγ/A − offset: slope. Default 61.9.
    pub catastrophic_slope: f64,
    /// Catastrophic regime offset, µg/(m·mm²). Default 4778.7.
    pub catastrophic_offset: f64,
}

impl Default for UsfdLaw {
    fn default() -> Self {
        Self {
            mild_slope: 5.3,
            mild_limit_n_per_mm2: 10.4,
            severe_rate: 55.0,
            catastrophic_limit_n_per_mm2: 77.2,
            catastrophic_slope: 61.9,
            catastrophic_offset: 4778.7,
        }
    }
}

impl UsfdLaw {
    pub fn validate(&self) -> Result<(), WearLawError> {
        check("usfd", "mild_slope", self.mild_slope)?;
        check("usfd", "mild_limit_n_per_mm2", self.mild_limit_n_per_mm2)?;
        check("usfd", "severe_rate", self.severe_rate)?;
        check(
            "usfd",
            "catastrophic_limit_n_per_mm2",
            self.catastrophic_limit_n_per_mm2,
        )?;
        check("usfd", "catastrophic_slope", self.catastrophic_slope)?;
        check("usfd", "catastrophic_offset", self.catastrophic_offset)?;
        if !(self.mild_limit_n_per_mm2 > 0.0
            && self.mild_limit_n_per_mm2 <= self.catastrophic_limit_n_per_mm2)
        {
            return Err(WearLawError::BadRegimeLimits {
                mild: self.mild_limit_n_per_mm2,
                catastrophic: self.catastrophic_limit_n_per_mm2,
            });
        }
        Ok(())
    }

    /// Wear rate K, µg/(m·mm²), at the wear index Tγ/A (N/mm²).
    ///
    /// As published, the catastrophic line 61.9·x − 4778.7 is ≈ 0 at its own threshold
    /// 77.2 and overtakes the severe plateau only at x ≈ 78.1; the rate is taken as the
    /// larger of plateau and line there, so it never falls as the wear index rises.
    pub fn rate_ug_per_m_mm2(&self, index_n_per_mm2: f64) -> f64 {
        let x = index_n_per_mm2;
        if x.is_nan() || x <= 0.0 {
            0.0
        } else if x < self.mild_limit_n_per_mm2 {
            self.mild_slope * x
        } else if x <= self.catastrophic_limit_n_per_mm2 {
            self.severe_rate
        } else {
            (self.catastrophic_slope * x - self.catastrophic_offset).max(self.severe_rate)
        }
    }

    /// Mass per metre rolled, mg/m, for frictional work `t_gamma_n` over the ellipse.
    fn mass_mg_per_m(&self, t_gamma_n: f64, a_m: f64, b_m: f64) -> f64 {
        let area_mm2 = std::f64::consts::PI * (a_m * 1e3) * (b_m * 1e3);
        if area_mm2.is_nan() || area_mm2 <= 0.0 {
            return 0.0;
        }
        self.rate_ug_per_m_mm2(t_gamma_n / area_mm2) * area_mm2 / 1000.0
    }
}

impl WearLaw for UsfdLaw {
    fn tread_mg_per_m(&self, w: &TreadWork) -> f64 {
        self.mass_mg_per_m(w.t_gamma_n(), w.a_m, w.b_m)
    }

    fn flange_mg_per_m(&self, w: &FlangeWork) -> f64 {
        self.mass_mg_per_m(w.t_gamma_n(), w.a_m, w.b_m)
    }
}

/// The wear law a scenario selects, with its coefficients.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "lowercase")]
pub enum WearLawConfig {
    /// The paper's energy law, eq 2–3 (default).
    Energy(EnergyLaw),
    /// The USFD Tγ/A law.
    Usfd(UsfdLaw),
}

impl Default for WearLawConfig {
    fn default() -> Self {
        WearLawConfig::Energy(EnergyLaw::default())
    }
}

impl WearLawConfig {
    /// Checks the coefficients (finite, non-negative, ordered regime limits).
    pub fn validate(&self) -> Result<(), WearLawError> {
        match self {
            WearLawConfig::Energy(l) => l.validate(),
            WearLawConfig::Usfd(l) => l.validate(),
        }
    }

    /// The law as a trait object for the section wear computation.
    pub fn build(&self) -> Box<dyn WearLaw> {
        match *self {
            WearLawConfig::Energy(l) => Box::new(l),
            WearLawConfig::Usfd(l) => Box::new(l),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tread(fx: f64, fy: f64, xi: f64, eta: f64) -> TreadWork {
        TreadWork {
            fx_n: fx,
            fy_n: fy,
            xi,
            eta,
            normal_n: 80_000.0,
            a_m: 6.0e-3,
            b_m: 5.0e-3,
        }
    }

    #[test]
    fn energy_law_tread_wear_is_k_r_times_dissipated_creep_work() {
        let law = EnergyLaw::default();
        // Forces oppose creepages: Fx·ξ + Fy·η = −(2000·0.001 + 1000·0.002) = −4 N.
        let w = tread(-2000.0, -1000.0, 0.001, 0.002);
        assert!((w.t_gamma_n() - 4.0).abs() < 1e-12);
        assert!((law.tread_mg_per_m(&w) - 2.5e-4 * 4.0).abs() < 1e-15);
        // Dissipation is positive whatever the sign convention of the caller.
        let flipped = tread(2000.0, 1000.0, 0.001, 0.002);
        assert_eq!(law.tread_mg_per_m(&flipped), law.tread_mg_per_m(&w));
    }

    #[test]
    fn energy_law_flange_wear_is_k_s_times_sliding_work_per_metre() {
        let law = EnergyLaw {
            k_r_mg_per_m_n: 1e-3,
            k_s_mg_per_m_n: 2e-2,
        };
        // 6 kN friction sliding at 0.5 m/s while travelling at 20 m/s: 150 J/m.
        let w = FlangeWork {
            friction_n: 6000.0,
            sliding_speed_m_per_s: 0.5,
            speed_m_per_s: 20.0,
            normal_n: 20_000.0,
            a_m: 3e-3,
            b_m: 1e-3,
        };
        assert!((law.flange_mg_per_m(&w) - 2e-2 * 150.0).abs() < 1e-12);
        let standstill = FlangeWork {
            speed_m_per_s: 0.0,
            ..w
        };
        assert_eq!(law.flange_mg_per_m(&standstill), 0.0);
    }

    #[test]
    fn usfd_regimes_follow_braghin_wear_function() {
        let law = UsfdLaw::default();
        assert!((law.rate_ug_per_m_mm2(5.0) - 26.5).abs() < 1e-12);
        assert!((law.rate_ug_per_m_mm2(10.39) - 5.3 * 10.39).abs() < 1e-12);
        assert_eq!(law.rate_ug_per_m_mm2(10.4), 55.0);
        assert_eq!(law.rate_ug_per_m_mm2(50.0), 55.0);
        assert_eq!(law.rate_ug_per_m_mm2(77.2), 55.0);
        // Just past the threshold the published line is below the plateau: held.
        assert_eq!(law.rate_ug_per_m_mm2(77.5), 55.0);
        assert!((law.rate_ug_per_m_mm2(100.0) - (6190.0 - 4778.7)).abs() < 1e-9);
        // Never decreasing with the wear index.
        let mut prev = 0.0;
        for i in 0..2000 {
            let k = law.rate_ug_per_m_mm2(i as f64 * 0.1);
            assert!(k >= prev, "K fell at Tγ/A = {}", i as f64 * 0.1);
            prev = k;
        }
    }

    #[test]
    fn usfd_mass_is_rate_times_contact_area() {
        let law = UsfdLaw::default();
        let w = tread(-2000.0, -1000.0, 0.001, 0.002); // Tγ = 4 N
        let area_mm2 = std::f64::consts::PI * 6.0 * 5.0;
        let index = 4.0 / area_mm2; // mild
        let expected_mg = 5.3 * index * area_mm2 / 1000.0;
        assert!((law.tread_mg_per_m(&w) - expected_mg).abs() < 1e-15);
        // In the mild regime the USFD law is an energy law with k_r = 5.3e-3 mg/(m·N).
        let energy = EnergyLaw {
            k_r_mg_per_m_n: 5.3e-3,
            ..EnergyLaw::default()
        };
        assert!((law.tread_mg_per_m(&w) - energy.tread_mg_per_m(&w)).abs() < 1e-15);
        // Severe: 55 µg/(m·mm²) × area, independent of the work.
        let severe = tread(-20_000.0, 0.0, 0.1, 0.0); // 2000 N over 94 mm²: 21 N/mm²
        assert!((law.tread_mg_per_m(&severe) - 55.0 * area_mm2 / 1000.0).abs() < 1e-12);
        // No contact area, no wear.
        let none = TreadWork { a_m: 0.0, ..w };
        assert_eq!(law.tread_mg_per_m(&none), 0.0);
    }

    #[test]
    fn wear_law_config_reads_tagged_scenario_entries() {
        let c: WearLawConfig = toml::from_str("law = \"energy\"\nk_r_mg_per_m_n = 1e-3\n").unwrap();
        assert_eq!(
            c,
            WearLawConfig::Energy(EnergyLaw {
                k_r_mg_per_m_n: 1e-3,
                k_s_mg_per_m_n: 2.5e-3
            })
        );
        let c: WearLawConfig = serde_json::from_str(r#"{"law":"usfd","severe_rate":60}"#).unwrap();
        let WearLawConfig::Usfd(u) = c else {
            panic!("expected usfd, got {c:?}");
        };
        assert_eq!(u.severe_rate, 60.0);
        assert_eq!(u.mild_limit_n_per_mm2, 10.4);
        assert!(serde_json::from_str::<WearLawConfig>(r#"{"law":"archard"}"#).is_err());
        assert!(serde_json::from_str::<WearLawConfig>(r#"{"law":"energy","k_x":1}"#).is_err());
        // Round trip and default.
        let d = WearLawConfig::default();
        let back: WearLawConfig =
            serde_json::from_str(&serde_json::to_string(&d).unwrap()).unwrap();
        assert_eq!(back, d);
        let w = tread(-2000.0, -1000.0, 0.001, 0.002);
        assert!((d.build().tread_mg_per_m(&w) - 2.5e-4 * 4.0).abs() < 1e-15);
    }

    #[test]
    fn invalid_coefficients_are_rejected_naming_the_field() {
        let bad = WearLawConfig::Energy(EnergyLaw {
            k_r_mg_per_m_n: -1.0,
            ..EnergyLaw::default()
        });
        let e = bad.validate().unwrap_err();
        assert!(e.to_string().contains("k_r_mg_per_m_n") && e.to_string().contains("-1"));
        let bad = WearLawConfig::Usfd(UsfdLaw {
            mild_limit_n_per_mm2: 90.0,
            ..UsfdLaw::default()
        });
        assert!(matches!(
            bad.validate(),
            Err(WearLawError::BadRegimeLimits { .. })
        ));
        assert!(WearLawConfig::default().validate().is_ok());
    }
}
