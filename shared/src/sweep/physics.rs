//! The physics realizer: one stochastic wear-to-exhaustion realization of a scenario
//! (`mileage::realize`, paper section 5) as a sweep job.
//!
//! The sample's profile snapshots are the scenario's snapshot distances (ζ(S, y),
//! Fig. 9) followed, for the first seed only, by the profiles after every wear step
//! (the sequence of worn profiles of Fig. 8); the runner keeps snapshots only at the
//! plan's snapshot points, so the sequence is stored for one realization at the
//! reference stiffness.

use super::{Realizer, SweepError};
use crate::mileage::limits::Condition;
use crate::mileage::study::{Study, realize_study};
use crate::protocol::{ProfileSnapshot, Sample, Stiffness};
use crate::scenario::Scenario;

/// Runs `mileage::realize` for a scenario; the study (profiles, settings) is built once.
pub struct PhysicsRealizer {
    scenario: Scenario,
    study: Study,
    /// Lateral coordinates of the wheel profile's grid, mm (the snapshots' y).
    y_mm: Vec<f64>,
    /// The seed whose sample also carries every step's profiles (Fig. 8); default the
    /// scenario's first seed.
    pub step_profiles_seed: Option<u64>,
}

impl PhysicsRealizer {
    pub fn new(scenario: Scenario) -> Result<Self, SweepError> {
        let study = Study::from_scenario(&scenario).map_err(|e| SweepError::Format {
            path: scenario.origin().into(),
            msg: e.to_string(),
        })?;
        let y_mm = study.wheel.y_mm();
        Ok(Self {
            step_profiles_seed: Some(scenario.sweep.first_seed),
            scenario,
            study,
            y_mm,
        })
    }
}

impl Realizer for PhysicsRealizer {
    fn realize(&self, stiffness: Stiffness, seed: u64) -> Result<Sample, String> {
        let s_mn_per_m = [stiffness.s_x_n_per_m * 1e-6, stiffness.s_y_n_per_m * 1e-6];
        let steps_wanted = self.step_profiles_seed == Some(seed);
        let r = if steps_wanted {
            let mut study = self.study.clone();
            study.mileage.keep_profiles = true;
            realize_study(&study, &self.scenario, s_mn_per_m, seed)
        } else {
            realize_study(&self.study, &self.scenario, s_mn_per_m, seed)
        }
        .map_err(|e| e.to_string())?;
        let governing = r
            .governing
            .and_then(|g| Condition::ALL.iter().position(|c| *c == g))
            .map(|i| i as u8);
        // Element radius r_i = r0 + z_i (eq 9).
        let r0 = self.study.mileage.nominal_radius_mm;
        let radii = |z: &[Vec<f64>]| -> Vec<Vec<f64>> {
            z.iter()
                .map(|w| w.iter().map(|z| r0 + z).collect())
                .collect()
        };
        let mut snapshots: Vec<ProfileSnapshot> = r
            .snapshots
            .iter()
            .map(|s| ProfileSnapshot {
                distance_km: s.distance_km,
                y_mm: self.y_mm.clone(),
                radius_mm: radii(&s.z_mm),
            })
            .collect();
        if steps_wanted {
            let new = vec![self.study.wheel.z_mm().to_vec(); 8];
            snapshots.push(ProfileSnapshot {
                distance_km: 0.0,
                y_mm: self.y_mm.clone(),
                radius_mm: radii(&new),
            });
            for step in &r.result.steps {
                if let Some(z) = &step.profiles_z_mm {
                    snapshots.push(ProfileSnapshot {
                        distance_km: step.distance_km,
                        y_mm: self.y_mm.clone(),
                        radius_mm: radii(z),
                    });
                }
            }
        }
        Ok(Sample {
            mu_k_km: r.mu_km,
            // A capped run's μ is the cap: a lower bound, flagged by `exhausted`.
            mu_km: r.mileage_km.unwrap_or(self.study.mileage.distance_cap_km),
            governing,
            exhausted: r.mileage_km.is_some() && !r.capped,
            steps: r.steps as u32,
            snapshots,
        })
    }
}
