//! Wear-to-exhaustion runs of a whole vehicle: on a specified line (section 2 of the
//! paper) and under the stochastic operation of a scenario's network (section 5,
//! [`realize`]). Both build the dynamics wear model, set the stiffness, and run
//! [`wear_to_exhaustion`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::MileageError;
use super::limits::Condition;
use super::line::{TravelLength, round_trip_lengths, step_lengths};
use super::model::{DynamicsWearModel, WearModelSettings};
use super::run::{MileageResult, MileageSettings, ProfileSnapshot, wear_to_exhaustion};
use crate::network::segment::TravelDirection;
use crate::network::semi_markov::OperationProcess;
use crate::network::streams::irregularity_seed;
use crate::profile::{Profile, ProfileKind, ProfileSettings, read_profile};
use crate::scenario::{ProfileSource, Scenario};
use crate::track::section::{Section, SectionKind};
use crate::vehicle::params::VehicleParams;
use crate::wear::step::Orientation;

/// The vehicle, its profiles and every setting of a wear-to-exhaustion run.
#[derive(Clone, Debug)]
pub struct Study {
    pub vehicle: VehicleParams,
    pub wheel: Profile,
    pub rail: Profile,
    pub model: WearModelSettings,
    pub mileage: MileageSettings,
    /// Threads for the section runs of one wear update (default 1). Not physics: the
    /// results are bit for bit the same for any count; a sweep's workers keep 1, as
    /// they already run one process per core.
    pub threads: usize,
}

impl Default for Study {
    fn default() -> Self {
        Self {
            vehicle: VehicleParams::default(),
            wheel: Profile::s1002(),
            rail: Profile::uic60(),
            model: WearModelSettings::default(),
            mileage: MileageSettings::default(),
            threads: 1,
        }
    }
}

/// Cost figures of a run (what the benchmarks report).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunCost {
    pub section_runs: usize,
    pub tables_built: usize,
    pub simulated_km: f64,
}

fn load_profile(src: &ProfileSource, kind: ProfileKind) -> Result<Profile, MileageError> {
    match src {
        ProfileSource::Builtin(name) => Profile::builtin(name)
            .ok_or_else(|| MileageError::Input(format!("unknown built-in profile {name}"))),
        ProfileSource::File(path) => read_profile(path, kind, &ProfileSettings::default())
            .map_err(|e| MileageError::Input(e.to_string())),
    }
}

impl Study {
    /// The study a scenario describes (vehicle, profiles, wear step, cap, snapshots).
    pub fn from_scenario(s: &Scenario) -> Result<Self, MileageError> {
        let mileage = MileageSettings {
            step_km: s.sweep.wear_step_km,
            max_update_depth_mm: s.sweep.max_update_depth_mm,
            update_tolerance_mm: s.sweep.update_tolerance_mm,
            reuse_tolerance_mm: s.sweep.reuse_tolerance_mm,
            early_stop_at_mean_rate: s.sweep.early_stop_at_mean_rate,
            mirror_reversed_runs: s.sweep.mirror_reversed_runs,
            distance_cap_km: s.sweep.distance_cap_km,
            snapshot_km: s.sweep.snapshot_km.clone(),
            limits: s.limits,
            smoothing: s.smoothing,
            ..MileageSettings::default()
        };
        let defaults = WearModelSettings::default();
        let mut model = WearModelSettings {
            track_geometry: s.track.clone(),
            wear_law: s.wear,
            table: s.contact.applied_to(&defaults.table),
            ..defaults
        };
        model.section.dynamics = s.dynamics;
        model.continued_sample_m = s.sweep.continued_sample_m;
        model.continued_lead_in_m = s.sweep.continued_lead_in_m;
        model.continued_lead_in_time_step_s = s.sweep.continued_lead_in_time_step_s;
        Ok(Self {
            vehicle: s.vehicle.clone(),
            wheel: load_profile(&s.wheel_profile(), ProfileKind::Wheel)?,
            rail: load_profile(&s.rail_profile(), ProfileKind::Rail)?,
            model,
            mileage,
            threads: 1,
        })
    }

    /// The vehicle with axle-box guidance stiffnesses (s_x, s_y), MN/m per axle box.
    pub fn vehicle_with(
        &self,
        stiffness_mn_per_m: [f64; 2],
    ) -> Result<VehicleParams, MileageError> {
        for (field, v) in [
            ("s_x", stiffness_mn_per_m[0]),
            ("s_y", stiffness_mn_per_m[1]),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(MileageError::Input(format!(
                    "stiffness {field} = {v} MN/m must be finite and > 0"
                )));
            }
        }
        let mut v = self.vehicle.clone();
        v.primary.x.stiffness_n_per_m = stiffness_mn_per_m[0] * 1e6;
        v.primary.y.stiffness_n_per_m = stiffness_mn_per_m[1] * 1e6;
        Ok(v)
    }

    /// The vehicle's own (s_x, s_y), MN/m.
    pub fn vehicle_stiffness_mn_per_m(&self) -> [f64; 2] {
        [
            self.vehicle.primary.x.stiffness_n_per_m * 1e-6,
            self.vehicle.primary.y.stiffness_n_per_m * 1e-6,
        ]
    }

    fn run_with(
        &self,
        stiffness_mn_per_m: [f64; 2],
        seeds: BTreeMap<(SectionKind, Orientation), u64>,
        default_seed: u64,
        lengths: impl FnMut(usize, f64) -> Result<Vec<TravelLength>, MileageError>,
    ) -> Result<(MileageResult, RunCost), MileageError> {
        let vehicle = self.vehicle_with(stiffness_mn_per_m)?;
        let mut model = DynamicsWearModel::new(
            vehicle,
            self.rail.clone(),
            self.model.clone(),
            seeds,
            default_seed,
        )?;
        model.set_threads(self.threads)?;
        let wheels = vec![self.wheel.clone(); 8];
        let r = wear_to_exhaustion(&mut model, &wheels, &self.mileage, lengths)?;
        Ok((
            r,
            RunCost {
                section_runs: model.section_runs,
                tables_built: model.tables_built,
                simulated_km: model.sampled_m * 1e-3,
            },
        ))
    }

    /// One deterministic wear-to-exhaustion run on a line shuttled A→B→A (sections in
    /// the A→B direction). The irregularity of the line's k-th (kind, direction) is
    /// seeded by `irregularity_seed(seed, k)`.
    pub fn run_line(
        &self,
        sections: &[Section],
        stiffness_mn_per_m: [f64; 2],
        seed: u64,
    ) -> Result<(MileageResult, RunCost), MileageError> {
        if sections.is_empty() {
            return Err(MileageError::Input("the line has no sections".into()));
        }
        let seeds = round_trip_lengths(sections)
            .iter()
            .enumerate()
            .map(|(k, t)| ((t.kind, t.orientation), irregularity_seed(seed, k)))
            .collect();
        let step_km = self.mileage.step_km;
        let lengths = step_lengths(sections, step_km);
        self.run_with(stiffness_mn_per_m, seeds, seed, |_, _| Ok(lengths.clone()))
    }

    /// The line's mileage (or its cap) averaged over the irregularity seeds
    /// `first_seed .. first_seed + seeds`, km, with every run's result: a single run
    /// moves by a few per cent from seed to seed (the built-in line's seeds 0–23 spread
    /// by 3 %), so an optimisation that compares points on the same seeds (common random
    /// numbers) sees their difference, not one draw's.
    pub fn line_mileage_over_seeds(
        &self,
        sections: &[Section],
        stiffness_mn_per_m: [f64; 2],
        first_seed: u64,
        seeds: u64,
    ) -> Result<(f64, Vec<MileageResult>), MileageError> {
        if seeds == 0 {
            return Err(MileageError::Input(
                "at least one irregularity seed is needed".into(),
            ));
        }
        let runs = (first_seed..first_seed + seeds)
            .map(|seed| {
                self.run_line(sections, stiffness_mn_per_m, seed)
                    .map(|r| r.0)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mean = runs
            .iter()
            .map(MileageResult::mileage_or_cap_km)
            .sum::<f64>()
            / seeds as f64;
        Ok((mean, runs))
    }
}

/// One stochastic wear-to-exhaustion realization (paper section 5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Realization {
    pub seed: u64,
    /// (s_x, s_y), MN/m.
    pub stiffness_mn_per_m: [f64; 2],
    /// μ1..μ4, km ([`Condition::ALL`] order; `None`: not exhausted).
    pub mu_km: [Option<f64>; 4],
    /// μ = min_k μ_k, km; `None` when the cap ended the run.
    pub mileage_km: Option<f64>,
    pub governing: Option<Condition>,
    pub steps: usize,
    pub capped: bool,
    /// Wheel profiles at the scenario's snapshot distances (ζ(S, y)).
    pub snapshots: Vec<ProfileSnapshot>,
    pub result: MileageResult,
    pub cost: RunCost,
}

impl Realization {
    /// The sweep's sample of this realization (protocol form): rolling radii r0 + z at
    /// the snapshot distances; μ is the distance reached when the cap ended the run.
    pub fn to_sample(&self, nominal_radius_mm: f64) -> crate::protocol::Sample {
        let r = &self.result;
        let n = r.final_z_mm.first().map_or(0, Vec::len);
        crate::protocol::Sample {
            mu_k_km: self.mu_km,
            mu_km: r.mileage_or_cap_km(),
            governing: self.governing.map(|c| c.index() as u8),
            exhausted: self.mileage_km.is_some(),
            steps: self.steps as u32,
            snapshots: self
                .snapshots
                .iter()
                .map(|s| crate::protocol::ProfileSnapshot {
                    distance_km: s.distance_km,
                    y_mm: (0..n).map(|i| r.y0_mm + i as f64 * r.dy_mm).collect(),
                    radius_mm: s
                        .z_mm
                        .iter()
                        .map(|z| z.iter().map(|x| nominal_radius_mm + x).collect())
                        .collect(),
                })
                .collect(),
        }
    }
}

/// The physics realizer of a sweep: [`realize`] of one scenario behind the runner's
/// [`crate::sweep::Realizer`] interface (stiffness in N/m there).
pub struct ScenarioRealizer {
    scenario: Scenario,
    study: Study,
}

impl ScenarioRealizer {
    pub fn new(scenario: Scenario) -> Result<Self, MileageError> {
        let study = Study::from_scenario(&scenario)?;
        Ok(Self { scenario, study })
    }
}

impl crate::sweep::Realizer for ScenarioRealizer {
    fn realize(
        &self,
        stiffness: crate::protocol::Stiffness,
        seed: u64,
    ) -> Result<crate::protocol::Sample, String> {
        let s = [stiffness.s_x_n_per_m * 1e-6, stiffness.s_y_n_per_m * 1e-6];
        realize_study(&self.study, &self.scenario, s, seed)
            .map(|r| r.to_sample(self.study.mileage.nominal_radius_mm))
            .map_err(|e| e.to_string())
    }
}

fn orientation(d: TravelDirection) -> Orientation {
    match d {
        TravelDirection::AToB => Orientation::Forward,
        TravelDirection::BToA => Orientation::Reversed,
    }
}

/// A realization of the scenario at stiffness (s_x, s_y) MN/m with seed `seed`: the
/// operation process supplies every ΔS segment's lengths per section kind and
/// direction (its run carries over segment boundaries), the irregularity of the k-th
/// travel kind is seeded by `irregularity_seed(seed, k)` (a stream separate from the
/// operation's). A pure function of (scenario, stiffness, seed).
pub fn realize(
    scenario: &Scenario,
    stiffness_mn_per_m: [f64; 2],
    seed: u64,
) -> Result<Realization, MileageError> {
    let study = Study::from_scenario(scenario)?;
    realize_study(&study, scenario, stiffness_mn_per_m, seed)
}

/// [`realize`] with an explicit study (settings overridden by the caller).
pub fn realize_study(
    study: &Study,
    scenario: &Scenario,
    stiffness_mn_per_m: [f64; 2],
    seed: u64,
) -> Result<Realization, MileageError> {
    let op = scenario.operation_model();
    let seeds = op
        .travel_kinds()
        .iter()
        .enumerate()
        .map(|(k, t)| {
            (
                (t.kind, orientation(t.direction)),
                irregularity_seed(seed, k),
            )
        })
        .collect();
    let mut process = OperationProcess::new(op, seed);
    let step_m = study.mileage.step_km * 1e3;
    let (result, cost) = study.run_with(stiffness_mn_per_m, seeds, seed, |_, _| {
        let seg = process.next_segment(step_m);
        Ok(seg
            .lengths
            .iter()
            .map(|(t, metres)| TravelLength {
                kind: t.kind,
                orientation: orientation(t.direction),
                metres,
            })
            .collect())
    })?;
    Ok(Realization {
        seed,
        stiffness_mn_per_m,
        mu_km: result.mu_km,
        mileage_km: result.mileage_km,
        governing: result.governing,
        steps: result.steps.len(),
        capped: result.capped,
        snapshots: result.snapshots.clone(),
        result,
        cost,
    })
}
#[cfg(test)]
mod tests {
    //! These run the real dynamics. On the built-in line a wear-to-exhaustion run with
    //! the default (BR) coefficients takes ~150 steps of 1500 km, minutes of CPU; so the
    //! tests use short lines of one or two section kinds (each kind costs a dynamics run
    //! per recomputed load), mostly a curvy one (40 % R 400 m) whose default-rate
    //! mileage is ~20 steps, and scale the wear coefficients only where the property
    //! does not hinge on the absolute rate (stated in each test).
    use super::*;
    use crate::mileage::line::regional_line;
    use crate::track::section::CurveDirection;
    use crate::wear::laws::{EnergyLaw, WearLawConfig};

    fn curve(length_m: f64, radius_m: f64, direction: CurveDirection) -> Section {
        Section {
            length_m,
            radius_m: Some(radius_m),
            direction,
            cant_mm: 120.0,
            speed_kmh: 60.0,
        }
    }

    fn straight(length_m: f64) -> Section {
        Section {
            length_m,
            radius_m: None,
            direction: CurveDirection::Right,
            cant_mm: 0.0,
            speed_kmh: 100.0,
        }
    }

    /// The default study with k_r and k_s both `factor` times the defaults.
    fn scaled(factor: f64) -> Study {
        let d = EnergyLaw::default();
        let mut study = Study::default();
        study.model.wear_law = WearLawConfig::Energy(EnergyLaw {
            k_r_mg_per_m_n: factor * d.k_r_mg_per_m_n,
            k_s_mg_per_m_n: factor * d.k_s_mg_per_m_n,
        });
        study
    }

    /// 40 % of it in R 400 m curves: the default coefficients exhaust it in ~20 steps.
    fn curvy() -> [Section; 2] {
        [curve(400.0, 400.0, CurveDirection::Right), straight(600.0)]
    }

    fn mileage(study: &Study, line: &[Section], s: [f64; 2]) -> MileageResult {
        study.run_line(line, s, 3).unwrap().0
    }

    /// `f` of every case, in the cases' order, on as many threads as the machine has
    /// cores (each run is deterministic, so the threading does not change a result).
    fn on_all_cores<C: Sync, R: Send>(cases: &[C], f: impl Fn(&C) -> R + Sync) -> Vec<R> {
        let next = std::sync::atomic::AtomicUsize::new(0);
        let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
        let mut done: Vec<(usize, R)> = std::thread::scope(|sc| {
            let workers: Vec<_> = (0..threads.min(cases.len()))
                .map(|_| {
                    sc.spawn(|| {
                        let mut mine = Vec::new();
                        loop {
                            let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                            let Some(case) = cases.get(k) else {
                                break mine;
                            };
                            mine.push((k, f(case)));
                        }
                    })
                })
                .collect();
            workers
                .into_iter()
                .flat_map(|w| w.join().unwrap())
                .collect()
        });
        done.sort_by_key(|d| d.0);
        done.into_iter().map(|d| d.1).collect()
    }

    #[test]
    fn on_straight_track_the_flanges_are_not_worn() {
        let mut study = scaled(20.0);
        study.mileage.distance_cap_km = 3000.0;
        study.mileage.keep_profiles = true;
        let (r, _) = study
            .run_line(&[straight(2000.0)], study.vehicle_stiffness_mn_per_m(), 5)
            .unwrap();
        let new = study.wheel.z_mm();
        let y0 = study.wheel.y0_mm();
        let last = r.steps.last().unwrap().profiles_z_mm.as_ref().unwrap();
        for (w, z) in last.iter().enumerate() {
            let depth = |i: usize| new[i] - z[i];
            let tread = (0..new.len())
                .filter(|i| (y0 + *i as f64).abs() < 15.0)
                .map(depth)
                .fold(0.0, f64::max);
            let flange = (0..new.len())
                .filter(|i| y0 + (*i as f64) < -30.0)
                .map(depth)
                .fold(0.0, f64::max);
            assert!(tread > 0.0, "wheel {w}: no tread wear");
            assert!(
                flange <= 0.01 * tread,
                "wheel {w}: flange depth {flange} mm vs tread {tread} mm"
            );
        }
    }

    #[test]
    fn on_tight_curves_the_outer_leading_flange_thins_fastest_and_governs() {
        // Right-hand R 300 m curves: the outer rail is on the left. Shuttled back, the
        // reversed vehicle meets a left-hand curve with its own left wheels outside
        // again; the leading outer wheels are ws0 left (0) and, reversed, ws3 left (6).
        // Coefficients ×2: which wheel and which condition win does not depend on the
        // absolute rate, and the run ends in ~10 steps.
        let line = [curve(600.0, 300.0, CurveDirection::Right), straight(200.0)];
        let study = scaled(2.0);
        let r = mileage(&study, &line, study.vehicle_stiffness_mn_per_m());
        let end = &r.steps.last().unwrap().wheels;
        let thinning: Vec<f64> = (0..8)
            .map(|w| r.initial[w].flange_thickness_mm - end[w].flange_thickness_mm)
            .collect();
        let fastest = (0..8)
            .max_by(|a, b| thinning[*a].total_cmp(&thinning[*b]))
            .unwrap();
        assert!([0, 6].contains(&fastest), "thinning per wheel {thinning:?}");
        let inner = [1, 3, 5, 7]
            .iter()
            .map(|w| thinning[*w])
            .fold(f64::MIN, f64::max);
        assert!(thinning[fastest] > 5.0 * inner.max(1e-3), "{thinning:?}");
        // A flange condition of an outer leading wheel ends the run, not the tread.
        let c = r.governing.unwrap();
        let wheel = r.mu_wheel[c.index()].unwrap();
        assert!(
            matches!(c, Condition::FlangeThickness | Condition::Qr),
            "governing {c:?}"
        );
        assert!([0, 6].contains(&wheel), "governing wheel {wheel}");
    }

    #[test]
    fn halving_the_step_moves_the_mileage_by_less_than_3_percent() {
        // The curvy line at the default coefficients, naive loop in all runs (load reuse
        // perturbs μ on its own, see the reuse test), so only ΔS differs. Each step
        // length is the mean over seeds 1–4 and three neighbours ±1/30 apart, which
        // averages the scatter of single runs without moving the step length the test
        // is about: with the 2 mm spline of earlier builds a ±3 % change of ΔS moved one
        // run by up to ±8 % and halving it lengthened the mean by 6–9 % (seed 3: 50 026
        // → 54 437 km); with the 4 mm default (measured 2026-12-17, seed 3 alone) +1.5 %.
        // Seed 3 alone scatters too much for the bound: its three-run means moved by
        // +2.6 % (revision 8's tables) to +4.2 % under changes of the table solves that
        // change no physics (single runs ±2 %); the twelve-run means moved by −0.02 %
        // (revision 8's tables) and −0.29 % (revision 9; 85 712 against 85 964 km, the
        // runs' standard deviation 1 300–1 900 km; 2026-12-21). ~20 s on 2 cores.
        let mut base = Study::default();
        base.mileage.reuse_tolerance_mm = 0.0;
        let s = base.vehicle_stiffness_mn_per_m();
        let cases: Vec<(f64, u64)> = (1..=4)
            .flat_map(|seed| [29.0 / 30.0, 1.0, 31.0 / 30.0].map(|f| (f, seed)))
            .collect();
        let mean_at = |step_km: f64| {
            let runs = on_all_cores(&cases, |&(f, seed)| {
                let mut st = base.clone();
                st.mileage.step_km = f * step_km;
                let r = st.run_line(&curvy(), s, seed).unwrap().0;
                assert!(r.steps.len() >= 10, "{} steps", r.steps.len());
                r.mileage_km.unwrap()
            });
            (runs.iter().sum::<f64>() / runs.len() as f64, runs)
        };
        let ((ma, ra), (mb, rb)) = (mean_at(1500.0), mean_at(750.0));
        assert!(
            (ma - mb).abs() < 0.03 * mb,
            "ΔS ≈ 1500: {ma:.0} km {ra:?}, ≈ 750: {mb:.0} km {rb:?}"
        );
    }

    #[test]
    fn with_error_control_halving_the_step_moves_the_mileage_by_less_than_3_percent() {
        // The same curvy line with the updates' error control at 0.01 mm (issue 4):
        // the update lengths follow the wear, not ΔS, so halving ΔS may only move μ by
        // the control's own error. With pure Hertz ellipses: 211 468 km at 1500 and
        // 208 832 km at 750 (seed 1, both hollow, ≈ 1 000 updates, ≈ 4 min each); with
        // the conformal contact cut and the 2 mm spline both ended at qR while the plain
        // loop's mean over three neighbouring step lengths moved by +8.8 % (seed 3).
        let mut a = Study::default();
        a.mileage.reuse_tolerance_mm = 0.0;
        a.mileage.update_tolerance_mm = 0.01;
        let mut b = a.clone();
        b.mileage.step_km = 750.0;
        let s = a.vehicle_stiffness_mn_per_m();
        let run = |st: &Study| st.run_line(&curvy(), s, 1).unwrap().0;
        let (ra, rb) = std::thread::scope(|sc| {
            let ha = sc.spawn(|| run(&a));
            let rb = run(&b);
            (ha.join().unwrap(), rb)
        });
        let (ma, mb) = (ra.mileage_km.unwrap(), rb.mileage_km.unwrap());
        assert!(ra.steps.iter().map(|x| x.updates).sum::<usize>() > 5 * ra.steps.len());
        assert!(
            (ma - mb).abs() < 0.03 * mb,
            "ΔS 1500: {ma} km, 750: {mb} km"
        );
        // Both end on the same flange condition: flange thickness with the 4 mm spline
        // (85 713 / 85 852 km in ≈ 500 updates, measured 2026-12-17; the plain loop's
        // mean about 1500 km is 83 718 km with seed 3), qR with the 2 mm one.
        assert_eq!(ra.governing, rb.governing);
        assert!(
            matches!(
                ra.governing,
                Some(Condition::FlangeThickness | Condition::Qr)
            ),
            "{:?}",
            ra.governing
        );
    }

    #[test]
    fn a_higher_tread_coefficient_shortens_a_tread_governed_mileage() {
        // Straight track wears only treads, so a tread condition (flange height or
        // hollow) governs; doubling k_r must then shorten M. Coefficients ×100 so the
        // run ends in a few steps. (Where a flange condition governs, raising k_r alone
        // can lengthen M: tread wear lowers the datum that Sd and qR are measured from,
        // which moves the Sd point down the flank to where the flange is thicker.)
        let line = [straight(2000.0)];
        let base = scaled(100.0);
        let mut harder = base.clone();
        let WearLawConfig::Energy(law) = base.model.wear_law else {
            unreachable!()
        };
        harder.model.wear_law = WearLawConfig::Energy(EnergyLaw {
            k_r_mg_per_m_n: 2.0 * law.k_r_mg_per_m_n,
            ..law
        });
        let s = base.vehicle_stiffness_mn_per_m();
        let (r0, r1) = (mileage(&base, &line, s), mileage(&harder, &line, s));
        let (m0, m1) = (r0.mileage_km.unwrap(), r1.mileage_km.unwrap());
        assert!(
            matches!(
                r0.governing,
                Some(Condition::FlangeHeight | Condition::Hollow)
            ),
            "{:?}",
            r0.governing
        );
        assert!(m1 < 0.8 * m0, "2 k_r: {m1} km vs k_r: {m0} km");
    }

    #[test]
    fn more_curves_shorten_the_mileage() {
        // Default coefficients; the same curve with twice the straight track after it
        // (20 % instead of 40 % curves) wears its flanges half as often per km.
        let study = Study::default();
        let s = study.vehicle_stiffness_mn_per_m();
        let fewer = [curve(400.0, 400.0, CurveDirection::Right), straight(1600.0)];
        let m0 = mileage(&study, &curvy(), s).mileage_or_cap_km();
        let m_fewer = mileage(&study, &fewer, s).mileage_or_cap_km();
        assert!(m_fewer > 1.3 * m0, "fewer curves {m_fewer} km vs {m0} km");
    }

    #[test]
    fn softer_longitudinal_guidance_gives_a_longer_mileage_on_a_curvy_line() {
        // Softer s_x lets the wheelsets steer radially in curves (smaller angle of
        // attack, less flange rubbing). Default coefficients, the curvy line; s_x = 5 MN/m
        // is the lower edge of the paper study's domain E. Measured 69 383 vs 59 570 km
        // (+16 %); a milder softening (s_x/3 ≈ 10.5 MN/m) gave 54 951 km, a difference
        // that rounding-level changes of the integrator flip on this single-seed run.
        let study = Study::default();
        let s = study.vehicle_stiffness_mn_per_m();
        let stiff = mileage(&study, &curvy(), s);
        let soft = mileage(&study, &curvy(), [5.0, s[1]]);
        let (ms, mf) = (stiff.mileage_or_cap_km(), soft.mileage_or_cap_km());
        assert!(mf > ms, "s_x = 5 MN/m: {mf} km vs {ms} km");
    }

    /// The line in 1500 km steps with seeds 0–11: the cases of the tests that compare
    /// the built-in line's methods (twelve, since four or six seeds left a mean that a
    /// rounding-level change could push past 2 %).
    fn line_seeds_0_to_11(line: &[Section]) -> Vec<(&[Section], f64, u64)> {
        (0..12).map(|seed| (line, 1500.0, seed)).collect()
    }

    /// Pairs of runs, a reference study against the default one: (relative difference
    /// of μ, cost of the reference, cost of the default) per (line, step length, seed)
    /// case, on all cores. `reference` makes the reference from the default study.
    fn pairs_against_default(
        cases: &[(&[Section], f64, u64)],
        reference: impl Fn(&mut Study) + Sync,
    ) -> Vec<(f64, RunCost, RunCost)> {
        pairs_against(Study::default(), cases, reference)
    }

    /// Pairs of runs (relative difference of μ, reference cost, cost) of `default`
    /// against `default` changed by `reference`.
    fn pairs_against(
        default: Study,
        cases: &[(&[Section], f64, u64)],
        reference: impl Fn(&mut Study) + Sync,
    ) -> Vec<(f64, RunCost, RunCost)> {
        let s = default.vehicle_stiffness_mn_per_m();
        on_all_cores(cases, |&(line, km, seed)| {
            let mut f = default.clone();
            f.mileage.step_km = km;
            let mut n = f.clone();
            reference(&mut n);
            let (rn, cn) = n.run_line(line, s, seed).unwrap();
            let (rf, cf) = f.run_line(line, s, seed).unwrap();
            let (mn, mf) = (rn.mileage_km.unwrap(), rf.mileage_km.unwrap());
            (mf / mn - 1.0, cn, cf)
        })
    }

    /// Pairs of runs, naive loop (every load recomputed every step) against the
    /// default load reuse.
    fn reuse_pairs(cases: &[(&[Section], f64, u64)]) -> Vec<(f64, RunCost, RunCost)> {
        assert_eq!(
            Study::default().mileage.reuse_tolerance_mm,
            0.1,
            "the published value"
        );
        pairs_against_default(cases, |n| n.mileage.reuse_tolerance_mm = 0.0)
    }

    /// Asserts that the pairs' mean difference of μ is under 2 % and that the default
    /// spared more than `spared` of the reference's `cost`.
    fn assert_the_mileage_is_kept(
        pairs: &[(f64, RunCost, RunCost)],
        cost: impl Fn(&RunCost) -> f64,
        spared: f64,
    ) {
        let n = pairs.len() as f64;
        let mean = pairs.iter().map(|p| p.0).sum::<f64>() / n;
        let sd = (pairs.iter().map(|p| (p.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let (reference, default) = pairs
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + cost(&p.1), b + cost(&p.2)));
        assert!(
            default < (1.0 - spared) * reference,
            "cost {default} by default vs {reference} for the reference"
        );
        let diffs: Vec<String> = pairs
            .iter()
            .map(|p| format!("{:+.1}", 100.0 * p.0))
            .collect();
        assert!(
            mean.abs() < 0.02,
            "mean difference {:+.2} % (standard error {:.2} %), pairs in %: {}",
            100.0 * mean,
            100.0 * sd / n.sqrt(),
            diffs.join(" ")
        );
    }

    fn assert_reuse_keeps_the_mileage(pairs: &[(f64, RunCost, RunCost)], spared: f64) {
        assert_the_mileage_is_kept(pairs, |c| c.section_runs as f64, spared);
    }

    #[test]
    fn reusing_wear_loads_on_the_built_in_line_moves_the_mileage_by_less_than_2_percent() {
        // The proof for the default load reuse (0.1 mm, the published value;
        // Jendel 2002): the built-in regional line at ΔS = 1500 km, seeds 0–11, against
        // every load computed every step (`reuse_tolerance_mm` = 0). Measured 2026-12-24
        // (model revision 13, `simulate --line` pairs): −0.9 / −0.9 / −0.0 / −0.3 / +0.9
        // / −3.5 / −3.5 / +0.2 / −2.0 / +1.5 / −0.5 / −3.1 %, mean −1.01 ± 0.48 %.
        // 2026-12-22 (model revision 11): −0.4 / −2.9 / −0.8 /
        // −4.0 / −2.8 / +1.1 / −1.6 / −0.7 / −1.3 / −0.7 / +0.8 / +0.6 %, mean −1.05 ±
        // 0.45 %; seeds 0–3 alone gave −1.94 % (revision 11 without its table starts) and
        // −2.02 %, which is why the test takes twelve: single runs move by a percent or
        // a few under any small change of the physics, so the mean is what is asserted,
        // and four did not pin it. 2026-12-17 (revision 2, seeds 0–5): mean +0.26 ±
        // 0.73 %, 1 584–1 692 section runs instead of 3 240–3 366. ~1 min on 2 cores.
        let line = regional_line();
        let cases = line_seeds_0_to_11(&line);
        assert_reuse_keeps_the_mileage(&reuse_pairs(&cases), 0.4);
    }

    #[test]
    fn reusing_wear_loads_on_a_tight_curve_moves_the_mileage_by_less_than_2_percent() {
        // A line of one R 400 m curve (two loads per step: both hands) in steps of 190,
        // 200 and 210 km, which move the flanks ~0.05 mm each at the default
        // coefficients, so loads are held over two steps: the flanging regime where a
        // lag would show. 72 pairs (seeds 1–24 × the three steps). Measured 2026-12-24:
        // model revision 13 (12.5 m samples after a 5 m lead-in) −1.04 ± 0.34 %,
        // revision 12 (25 m, no lead-in) −1.04 ± 0.27 %. The test took seeds 1–8 until
        // then, and their 24 pairs scatter too much for the 2 %: revision 13 gave −2.04 ±
        // 0.46 % on seeds 1–8, +0.06 ± 0.68 % on 9–16 and −1.13 ± 0.52 % on 17–24,
        // revision 12 −0.58 ± 0.56, −1.06 ± 0.46 and −1.48 ± 0.37 %: the same mean,
        // drawn three times. Measured 2026-12-21: holding a load while the move since it
        // stayed under 0.1 mm lengthened μ by +1.97 ± 0.44 % (model revision 8) and
        // +2.80 ± 0.40 % (revision 9's tables): with 25 m samples the move is the load's
        // own sampling error, so low loads were held longer; judged by the rate before
        // it (revision 9) −0.35 ± 0.48 % (seeds 1–8 with the built-in line's four). With
        // fresh runs (2026-12-17) −0.50 ± 0.18 %. ~1 min on 2 cores.
        let line = [curve(1000.0, 400.0, CurveDirection::Right)];
        let cases: Vec<(&[Section], f64, u64)> = (1..=24)
            .flat_map(|seed| [190.0, 200.0, 210.0].map(|km| (line.as_slice(), km, seed)))
            .collect();
        assert_reuse_keeps_the_mileage(&reuse_pairs(&cases), 0.25);
    }

    #[test]
    fn stopping_low_wear_kinds_at_the_mean_rate_on_the_built_in_line_moves_the_mileage_by_less_than_2_percent()
     {
        // The early stop against the step's mean wear rate (`early_stop_at_mean_rate`)
        // against each kind's own rate, the built-in regional line at ΔS = 1500 km,
        // seeds 0–11. Measured 2026-12-24 (model revision 12): +2.2 / +1.0 / +4.9 /
        // +1.8 / +0.1 / −2.3 / +0.8 / +1.9 / −3.7 / −2.5 / −0.1 / +0.1 %, mean +0.35 ±
        // 0.68 %, 15 % less distance sampled; seeds 0–3 alone gave +2.49 %, past the
        // 2 % asserted (revision 11: −0.74 %; 2026-12-21 −0.5 / +1.5 / +0.3 / +2.3 %):
        // single runs move by a few per cent under any rounding-level change, and four
        // did not pin the mean (as for the reuse test). ~5 min on 2 cores. The early stop
        // decides the length of fresh runs only (a continued update samples a fixed
        // distance), so both sides run afresh.
        assert!(Study::default().mileage.early_stop_at_mean_rate);
        let mut fresh = Study::default();
        fresh.model.continued_sample_m = 0.0;
        let line = regional_line();
        let cases = line_seeds_0_to_11(&line);
        let pairs = pairs_against(fresh, &cases, |n| n.mileage.early_stop_at_mean_rate = false);
        assert_the_mileage_is_kept(&pairs, |c| c.simulated_km, 0.08);
    }

    #[test]
    fn sampling_each_update_on_consecutive_track_on_the_built_in_line_moves_the_mileage_by_less_than_2_percent()
     {
        // Load updates of 12.5 m each after a 5 m lead-in, every kind going on from its
        // previous run on the next piece of its track (`continued_sample_m`,
        // `continued_lead_in_m`), against fresh runs from the steady curving state on the
        // kind's first stretch with the early stop (≥ 150 m), the built-in regional line
        // at ΔS = 1500 km, seeds 0–11. Measured 2026-12-24 (model revision 13,
        // `simulate --line` pairs): −2.7 / +0.5 / +4.2 / +1.0 / −1.1 / −3.1 / −2.2 /
        // +0.5 / +4.2 / +5.9 / −1.7 / −2.8 %, mean +0.22 ± 0.89 %. Revision 12 (25 m
        // updates without a lead-in): −0.9 / −1.6 / +2.5 / +0.2 / −4.2 / −1.4 /
        // −0.4 / −0.7 / +4.6 / +4.2 / +0.2 / −0.7 %, mean +0.16 ± 0.73 % (seeds 0–23
        // +0.70 ± 0.49 %); its former seeds 0–5 alone −0.90 ± 0.91 %: a standard error
        // that leaves a rounding-level change room to cross 2 % (as in the reuse and
        // early-stop tests), so twelve. Revision 7 (2026-12-21), seeds 0–7:
        // −0.02 ± 1.03 %, 41–45 km sampled instead of 373–416 km. ~3 min on 2 cores.
        assert_eq!(Study::default().model.continued_sample_m, 12.5);
        assert_eq!(Study::default().model.continued_lead_in_m, 5.0);
        let line = regional_line();
        let cases = line_seeds_0_to_11(&line);
        let pairs = pairs_against_default(&cases, |n| n.model.continued_sample_m = 0.0);
        assert_the_mileage_is_kept(&pairs, |c| c.simulated_km, 0.7);
    }

    #[test]
    fn the_default_methods_together_move_the_mileage_on_the_built_in_line_by_less_than_2_percent() {
        // All of the line's methods at once against the naive loop: every kind in both
        // directions run afresh from the steady curving state at every step on its first
        // stretch until its rate settles (`continued_sample_m` = 0), no load reused
        // (`reuse_tolerance_mm` = 0); the built-in regional line at ΔS = 1500 km, seeds
        // 0–11. Measured 2026-12-25 (model revision 14, the lead-in on a 5 ms step and
        // the tables' midpoints, `simulate --line` pairs): mean +0.91 ± 0.78 % (all 24
        // seeds +0.90 ± 0.57 %). 2026-12-24 (model revision 13, 12.5 m updates after a 5 m
        // lead-in, `simulate --line` pairs): −0.0 / +2.3 / +1.9 / +0.9 / +3.2 / −2.6 /
        // −0.2 / +0.8 / +1.3 / +4.2 / −0.5 / +0.8 %, mean +0.99 ± 0.52 % (all 24 seeds
        // +1.08 ± 0.45 %). Revision 12 (25 m updates without a lead-in): +1.8 / +0.0 /
        // +0.3 / +0.1 / −0.0 / −0.8 / +1.6 / −0.5 / +1.7 / +2.5 / +1.3 / +3.0 %, mean
        // +0.94 ± 0.36 %, at 5 % of the naive loop's 826 km simulated per run and half
        // its section runs; seeds 12–23 ≈ +2.3 % and all 24 +1.62 ± 0.32 %: short pieces
        // of changing track wear longer than one stretch sampled the same at every step
        // (fresh 300 m runs on consecutive stretches +1.55 ± 0.61 % against the same
        // stretch, docs/measurements.md *What the ≤ 1 s goal for the line would cost*).
        // ~4 min on 2 cores.
        let line = regional_line();
        let cases = line_seeds_0_to_11(&line);
        let pairs = pairs_against_default(&cases, |n| {
            n.model.continued_sample_m = 0.0;
            n.mileage.reuse_tolerance_mm = 0.0;
            n.mileage.mirror_reversed_runs = false;
        });
        assert_the_mileage_is_kept(&pairs, |c| c.simulated_km, 0.9);
    }

    #[test]
    fn mirroring_the_reversed_runs_on_the_built_in_line_moves_the_mileage_by_less_than_2_percent() {
        // The reversed vehicle's loads taken from the forward runs of the other hand
        // (`mirror_reversed_runs`, exact for the fore-aft symmetric profiles it keeps:
        // test `the_reversed_run_of_fore_aft_symmetric_profiles_is_the_forward_run_of_the_
        // other_hand_end_for_end`) against both directions run, every other default
        // kept; the built-in regional line at ΔS = 1500 km, seeds 0–11. Measured
        // 2026-12-25 (model revision 15, `simulate --line` pairs): seeds 0–11 +0.41 ±
        // 0.94 %, 0–23 +1.08 ± 0.67 %, with 828 section runs a run against 1 712. The
        // shift is the worst wheel's: run both ways, the two ends' leading wheels wear
        // apart by their samples' noise (0.35 mm of flange at the end, seeds 0–23) and M
        // takes the lower; mirrored, both ends wear alike, and against the mean of the
        // two ends' mileages the seeds move by −0.63 ± 0.56 %. ~1 min on 2 cores.
        assert!(Study::default().mileage.mirror_reversed_runs);
        let line = regional_line();
        let cases = line_seeds_0_to_11(&line);
        let pairs = pairs_against_default(&cases, |n| n.mileage.mirror_reversed_runs = false);
        assert_reuse_keeps_the_mileage(&pairs, 0.4);
    }

    #[test]
    fn a_realization_is_a_pure_function_of_scenario_stiffness_and_seed() {
        let sc = Scenario::paper();
        let mut study = Study::from_scenario(&sc).unwrap();
        study.mileage.distance_cap_km = 3000.0;
        let s = study.vehicle_stiffness_mn_per_m();
        let a = realize_study(&study, &sc, s, 11).unwrap();
        let b = realize_study(&study, &sc, s, 11).unwrap();
        assert_eq!(a, b);
        let c = realize_study(&study, &sc, s, 12).unwrap();
        assert_ne!(a.result.final_z_mm, c.result.final_z_mm);
        assert_eq!(a.seed, 11);
    }

    #[test]
    fn section_runs_on_several_threads_give_the_same_realization_bit_for_bit() {
        // Two wear steps of the paper scenario: 22 and 7 section runs on 1 and on 3
        // threads (more threads than this machine may have cores); one contact table for
        // the new wheels, then the 4 forward wheelsets' (the reversed ones mirrored).
        // In the paper's 1500 km steps (the scenario's own are 375 km).
        let mut sc = Scenario::paper();
        sc.sweep.wear_step_km = 1500.0;
        let mut study = Study::from_scenario(&sc).unwrap();
        study.mileage.distance_cap_km = 3000.0;
        let s = study.vehicle_stiffness_mn_per_m();
        let one = realize_study(&study, &sc, s, 5).unwrap();
        study.threads = 3;
        let three = realize_study(&study, &sc, s, 5).unwrap();
        assert_eq!(one, three);
        assert!(one.cost.section_runs >= 20, "{:?}", one.cost);
        assert_eq!(one.result.steps.len(), 2);
        assert_eq!(one.cost.tables_built, 5, "{:?}", one.cost);
    }

    #[test]
    fn a_capped_realization_becomes_a_censored_sample_with_radii_at_the_snapshots() {
        let mut sc = Scenario::paper();
        sc.sweep.wear_step_km = 1500.0;
        let mut study = Study::from_scenario(&sc).unwrap();
        study.mileage.distance_cap_km = 1500.0;
        study.mileage.snapshot_km = vec![750.0];
        let r = realize_study(&study, &sc, study.vehicle_stiffness_mn_per_m(), 2).unwrap();
        let sample = r.to_sample(460.0);
        assert_eq!(sample.exhausted, r.mileage_km.is_some());
        assert_eq!(sample.steps as usize, r.steps);
        assert_eq!(sample.mu_km, r.result.mileage_or_cap_km());
        let snap = &sample.snapshots[0];
        assert_eq!(snap.distance_km, 750.0);
        assert_eq!(snap.radius_mm.len(), 8);
        // Half-way through the first step: the radius at the tread datum lies between
        // new (460 + F(0) = 460 mm) and the end of the step.
        let i0 = snap.y_mm.iter().position(|y| *y == 0.0).unwrap();
        let end = 460.0 + r.result.final_z_mm[0][i0];
        assert!(snap.radius_mm[0][i0] <= 460.0 + 1e-9 && snap.radius_mm[0][i0] >= end - 1e-9);
    }
}
