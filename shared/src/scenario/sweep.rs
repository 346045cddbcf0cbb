//! `[sweep]`: the stiffness domain E and its grid, the seeds, the wear step and the
//! profile snapshots of the study (paper sections 2.5, 5–7).

use serde::{Deserialize, Serialize};

use super::error::{Invalid, Problem};

/// An axle-box guidance stiffness pair s = (s_x, s_y), MN/m per axle box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stiffness {
    pub sx_mn_per_m: f64,
    pub sy_mn_per_m: f64,
}

impl Stiffness {
    pub fn sx_n_per_m(&self) -> f64 {
        self.sx_mn_per_m * 1e6
    }
    pub fn sy_n_per_m(&self) -> f64 {
        self.sy_mn_per_m * 1e6
    }
}

/// One side of the rectangular domain E, MN/m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub min: f64,
    pub max: f64,
}

impl Domain {
    /// `n` equidistant values from min to max (the centre when n = 1).
    pub fn points(&self, n: usize) -> Vec<f64> {
        match n {
            0 => vec![],
            1 => vec![0.5 * (self.min + self.max)],
            _ => (0..n)
                .map(|i| self.min + (self.max - self.min) * i as f64 / (n - 1) as f64)
                .collect(),
        }
    }

    pub fn contains(&self, x: f64) -> bool {
        (self.min..=self.max).contains(&x)
    }
}

/// `[sweep]` of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Wear step ΔS, km (the paper's 1500 km).
    #[serde(default = "default_wear_step_km")]
    pub wear_step_km: f64,
    /// Largest wear depth along the profile normal per profile update, mm; a step that
    /// would wear deeper is split into updates with recomputed loads. 0 (default, the
    /// paper): one update per step.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub max_update_depth_mm: f64,
    /// Error control of the profile updates: the largest local wear-depth error per
    /// update, mm along the profile normal; updates are shortened until they meet it.
    /// 0 (default, the paper): off.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub update_tolerance_mm: f64,
    /// A section kind's wear loads are reused in later steps while the wheel profiles,
    /// moving at the rate they moved before the loads were computed, have moved by less
    /// than this since, mm along the profile normal (default 0.1 mm, see
    /// `MileageSettings::reuse_tolerance_mm`; 0: every step computes every load, the
    /// naive loop).
    #[serde(
        default = "default_reuse_tolerance_mm",
        skip_serializing_if = "is_default_reuse_tolerance"
    )]
    pub reuse_tolerance_mm: f64,
    /// A section kind's run stops early once its wear rate has settled to the early
    /// stop's tolerance of the larger of its own rate and the step's mean rate (default
    /// true, see `MileageSettings::early_stop_at_mean_rate`; false: of its own rate, as
    /// builds before 2026-12-21 did). Fresh runs only: with `continued_sample_m` > 0
    /// every update samples that fixed distance.
    #[serde(default = "default_true", skip_serializing_if = "is_true")]
    pub early_stop_at_mean_rate: bool,
    /// The reversed vehicle's loads on a kind are the forward run's on the kind of the
    /// other hand, wheelsets end for end, while the profiles are fore-aft symmetric and
    /// the step runs each kind as far in either direction as its mirror image in the
    /// other (default true, see `MileageSettings::mirror_reversed_runs`: half the
    /// section runs of a line; false: both directions run, the naive loop).
    #[serde(default = "default_true", skip_serializing_if = "is_true")]
    pub mirror_reversed_runs: bool,
    /// Distance each load update of a section kind samples, m, continuing the kind's
    /// previous run on the next piece of its track (default 12.5 m, see
    /// `WearModelSettings::continued_sample_m`); 0: every update runs afresh from the
    /// steady curving state with the early stop, as builds before 2026-12-21 (model
    /// revision 5) did.
    #[serde(
        default = "default_continued_sample_m",
        skip_serializing_if = "is_default_continued_sample"
    )]
    pub continued_sample_m: f64,
    /// Distance a continued load update runs unsampled before its sample, m (default
    /// 5 m, see `WearModelSettings::continued_lead_in_m`).
    #[serde(
        default = "default_continued_lead_in_m",
        skip_serializing_if = "is_default_continued_lead_in"
    )]
    pub continued_lead_in_m: f64,
    /// Time step of that lead-in, s (default 5 ms, see
    /// `WearModelSettings::continued_lead_in_time_step_s`); at most 10 ms.
    #[serde(
        default = "default_continued_lead_in_time_step_s",
        skip_serializing_if = "is_default_continued_lead_in_time_step"
    )]
    pub continued_lead_in_time_step_s: f64,
    /// Safety cap on a realization's distance, km (issue 4: 2 000 000 km).
    #[serde(default = "default_distance_cap_km")]
    pub distance_cap_km: f64,
    /// Number of realizations (seeds) per grid point.
    #[serde(default = "default_seeds")]
    pub seeds: usize,
    /// Seed of the first realization; seed k is `first_seed + k`.
    #[serde(default)]
    pub first_seed: u64,
    /// Grid resolution [n_x, n_y] over E.
    #[serde(default = "default_grid")]
    pub grid: [usize; 2],
    /// Distances at which the wheel profiles are kept for ζ(S, y), km (Fig. 9: 24 000).
    #[serde(default = "default_snapshot_km")]
    pub snapshot_km: Vec<f64>,
    /// Domain E, s_x side, MN/m.
    #[serde(default = "default_sx")]
    pub sx_mn_per_m: Domain,
    /// Domain E, s_y side, MN/m.
    #[serde(default = "default_sy")]
    pub sy_mn_per_m: Domain,
    /// Reference stiffness (snapshots, start of the optimisation); absent: the
    /// vehicle's own primary x/y stiffness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<Stiffness>,
}

// Absent and 0 are the same scenario (and hash) for files written before the key.
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}
fn default_reuse_tolerance_mm() -> f64 {
    crate::mileage::MileageSettings::default().reuse_tolerance_mm
}
// Absent and the default are the same scenario (and hash).
fn is_default_reuse_tolerance(x: &f64) -> bool {
    *x == default_reuse_tolerance_mm()
}
fn default_continued_sample_m() -> f64 {
    crate::mileage::WearModelSettings::default().continued_sample_m
}
// Absent and the default are the same scenario (and hash).
fn is_default_continued_sample(x: &f64) -> bool {
    *x == default_continued_sample_m()
}
fn default_continued_lead_in_m() -> f64 {
    crate::mileage::WearModelSettings::default().continued_lead_in_m
}
// Absent and the default are the same scenario (and hash).
fn is_default_continued_lead_in(x: &f64) -> bool {
    *x == default_continued_lead_in_m()
}
fn default_continued_lead_in_time_step_s() -> f64 {
    crate::mileage::WearModelSettings::default().continued_lead_in_time_step_s
}
// Absent and the default are the same scenario (and hash).
fn is_default_continued_lead_in_time_step(x: &f64) -> bool {
    *x == default_continued_lead_in_time_step_s()
}
fn default_true() -> bool {
    true
}
// Absent and the default are the same scenario (and hash).
fn is_true(x: &bool) -> bool {
    *x
}
fn default_wear_step_km() -> f64 {
    1500.0
}
fn default_distance_cap_km() -> f64 {
    2_000_000.0
}
fn default_seeds() -> usize {
    4
}
fn default_grid() -> [usize; 2] {
    [3, 3]
}
fn default_snapshot_km() -> Vec<f64> {
    vec![24_000.0]
}
// E brackets the benchmark vehicle's 31.4 / 3.9 MN/m (physics.md §7) by about a
// factor of 2–6 either way, the range of conventional axle-box guidances.
fn default_sx() -> Domain {
    Domain {
        min: 5.0,
        max: 60.0,
    }
}
fn default_sy() -> Domain {
    Domain {
        min: 1.0,
        max: 12.0,
    }
}

impl Default for SweepSpec {
    fn default() -> Self {
        Self {
            wear_step_km: default_wear_step_km(),
            max_update_depth_mm: 0.0,
            update_tolerance_mm: 0.0,
            reuse_tolerance_mm: default_reuse_tolerance_mm(),
            early_stop_at_mean_rate: true,
            mirror_reversed_runs: true,
            continued_sample_m: default_continued_sample_m(),
            continued_lead_in_m: default_continued_lead_in_m(),
            continued_lead_in_time_step_s: default_continued_lead_in_time_step_s(),
            distance_cap_km: default_distance_cap_km(),
            seeds: default_seeds(),
            first_seed: 0,
            grid: default_grid(),
            snapshot_km: default_snapshot_km(),
            sx_mn_per_m: default_sx(),
            sy_mn_per_m: default_sy(),
            reference: None,
        }
    }
}

fn positive(value: f64, key: &str, quantity: &'static str) -> Result<(), Invalid> {
    if value < 0.0 {
        Err(Invalid::new(key, Problem::Negative { value, quantity }))
    } else if !(value.is_finite() && value > 0.0) {
        Err(Invalid::new(key, Problem::NotPositive { value, quantity }))
    } else {
        Ok(())
    }
}

impl SweepSpec {
    /// Checks the table; `vehicle` is the reference used when none is given.
    pub fn check(&self, vehicle: Stiffness) -> Result<(), Invalid> {
        positive(self.wear_step_km, "sweep.wear_step_km", "the wear step")?;
        positive(
            self.distance_cap_km,
            "sweep.distance_cap_km",
            "the distance cap",
        )?;
        for (key, value, quantity) in [
            (
                "sweep.max_update_depth_mm",
                self.max_update_depth_mm,
                "the wear depth bound per update (0: none)",
            ),
            (
                "sweep.update_tolerance_mm",
                self.update_tolerance_mm,
                "the wear-depth error tolerance per update (0: no error control)",
            ),
            (
                "sweep.reuse_tolerance_mm",
                self.reuse_tolerance_mm,
                "the profile change below which wear loads are reused (0: never)",
            ),
            (
                "sweep.continued_sample_m",
                self.continued_sample_m,
                "the distance a load update samples on consecutive track (0: fresh runs)",
            ),
            (
                "sweep.continued_lead_in_m",
                self.continued_lead_in_m,
                "the distance a continued load update runs before its sample",
            ),
        ] {
            if !value.is_finite() {
                return Err(Invalid::new(key, Problem::NotFinite { value }));
            }
            if value < 0.0 {
                return Err(Invalid::new(key, Problem::Negative { value, quantity }));
            }
        }
        let dt = self.continued_lead_in_time_step_s;
        positive(
            dt,
            "sweep.continued_lead_in_time_step_s",
            "the time step of a continued load update's lead-in",
        )?;
        if dt > 0.01 {
            return Err(Invalid::new(
                "sweep.continued_lead_in_time_step_s",
                Problem::Rejected {
                    reason: format!(
                        "{dt} s is longer than 0.01 s, the steady solve's step and the \
                         longest the dynamics is run at"
                    ),
                },
            ));
        }
        let longest = crate::mileage::WearModelSettings::default().longest_continued_sample_m();
        let continued = self.continued_sample_m + self.continued_lead_in_m;
        if self.continued_sample_m > 0.0 && continued >= longest {
            return Err(Invalid::new(
                "sweep.continued_sample_m",
                Problem::Rejected {
                    reason: format!(
                        "{} m (with the {} m lead-in, sweep.continued_lead_in_m) is not \
                         shorter than the {longest} m of track a section kind continues on \
                         (after its first run's transient)",
                        self.continued_sample_m, self.continued_lead_in_m
                    ),
                },
            ));
        }
        if self.wear_step_km > self.distance_cap_km {
            return Err(Invalid::new(
                "sweep.wear_step_km",
                Problem::BeyondCap {
                    value: self.wear_step_km,
                    cap: self.distance_cap_km,
                },
            ));
        }
        if self.seeds == 0 {
            return Err(Invalid::new("sweep.seeds", Problem::NoSeeds));
        }
        if self.grid.contains(&0) {
            return Err(Invalid::new(
                "sweep.grid",
                Problem::EmptyGrid {
                    nx: self.grid[0],
                    ny: self.grid[1],
                },
            ));
        }
        for (key, d) in [
            ("sweep.sx_mn_per_m", self.sx_mn_per_m),
            ("sweep.sy_mn_per_m", self.sy_mn_per_m),
        ] {
            positive(d.min, &format!("{key}.min"), "a stiffness")?;
            positive(d.max, &format!("{key}.max"), "a stiffness")?;
            if d.min >= d.max {
                return Err(Invalid::new(
                    key,
                    Problem::EmptyDomain {
                        min: d.min,
                        max: d.max,
                    },
                ));
            }
        }
        let (reference, prefix) = match self.reference {
            Some(r) => (r, "sweep.reference"),
            None => (vehicle, "vehicle.primary (the default sweep.reference)"),
        };
        for (axis, value, d) in [
            ("sx_mn_per_m", reference.sx_mn_per_m, self.sx_mn_per_m),
            ("sy_mn_per_m", reference.sy_mn_per_m, self.sy_mn_per_m),
        ] {
            let key = format!("{prefix}.{axis}");
            positive(value, &key, "a stiffness")?;
            if !d.contains(value) {
                return Err(Invalid::new(
                    key,
                    Problem::OutsideDomain {
                        value,
                        min: d.min,
                        max: d.max,
                    },
                ));
            }
        }
        let mut previous = 0.0;
        for (i, &s) in self.snapshot_km.iter().enumerate() {
            let key = format!("sweep.snapshot_km[{i}]");
            positive(s, &key, "a snapshot distance")?;
            if s <= previous {
                return Err(Invalid::new(
                    key,
                    Problem::NotIncreasing { value: s, previous },
                ));
            }
            if s > self.distance_cap_km {
                return Err(Invalid::new(
                    key,
                    Problem::BeyondCap {
                        value: s,
                        cap: self.distance_cap_km,
                    },
                ));
            }
            previous = s;
        }
        Ok(())
    }

    /// The grid points over E, index = i_y · n_x + i_x (s_x varies fastest).
    pub fn grid_points(&self) -> Vec<Stiffness> {
        let xs = self.sx_mn_per_m.points(self.grid[0]);
        let ys = self.sy_mn_per_m.points(self.grid[1]);
        ys.iter()
            .flat_map(|&sy| {
                xs.iter().map(move |&sx| Stiffness {
                    sx_mn_per_m: sx,
                    sy_mn_per_m: sy,
                })
            })
            .collect()
    }

    /// The realization seeds, in order.
    pub fn seed_list(&self) -> Vec<u64> {
        (0..self.seeds as u64)
            .map(|k| self.first_seed + k)
            .collect()
    }

    /// Wear step ΔS, m.
    pub fn wear_step_m(&self) -> f64 {
        self.wear_step_km * 1e3
    }
}
