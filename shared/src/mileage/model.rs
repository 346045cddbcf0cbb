//! The dynamics behind [`SectionWearModel`]: contact tables of the current profiles
//! (built when a load is first computed with them, shared between wheelsets whose
//! profiles are equal; the reversed vehicle's, whose wheelsets have their wheels
//! exchanged, are the mirror images of the forward ones), then
//! one run of the vehicle–track model per section kind and direction
//! ([`crate::wear::section::run_section`]), mapped onto the vehicle's wheels. The runs
//! of one load set, and the tables they need, may be shared out over a thread pool
//! ([`DynamicsWearModel::set_threads`]): each is a pure function of the profiles, the
//! kind and its seed, so the loads do not depend on the thread count.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::MileageError;
use super::run::{LoadKey, SectionWearModel};
use crate::contact::geometry::{
    ContactSettings, TableSettings, TrackGeometry, TrackRails, build_table_on,
};
use crate::contact::hertz::Material;
use crate::contact::table::WheelsetContactTable;
use crate::profile::Profile;
use crate::track::section::Section;
use crate::track::section::SectionKind;
use crate::track::settings::TrackDynamics;
use crate::vehicle::params::VehicleParams;
use crate::wear::laws::{WearLaw, WearLawConfig};
use crate::wear::section::{
    Continuation, LeadIn, ProfileGrid, SectionError, SectionInput, SectionRun, SectionRunSettings,
    run_section, run_section_on_track,
};
use crate::wear::step::{Orientation, WheelWearLoads};

/// Everything of the wear model but the vehicle and the profiles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WearModelSettings {
    pub track_geometry: TrackGeometry,
    pub material: Material,
    /// The contact tables' settings: `TableSettings`' defaults with the `[contact]`
    /// defaults applied (the step `WEAR_TABLE_STEP_MM`, 0.1 mm).
    pub table: TableSettings,
    pub track: TrackDynamics,
    pub wear_law: WearLawConfig,
    pub section: SectionRunSettings,
    /// Constant torque on every wheelset, N·m; default −200 (rolling resistance and
    /// journal friction of about 1.5 ‰ of a 12 t axle load at r = 0.46 m, Davis-type
    /// coach resistance; an assumption, the paper gives no value). Negative = braking
    /// sense.
    pub torque_nm: f64,
    /// Distance each load update of a section kind samples on consecutive track, m;
    /// default 12.5 m, after `continued_lead_in_m`. The kind's run continues from the end
    /// state and track position of its previous run (no steady solve), so the updates of a
    /// realization sample one long irregularity realization piece after piece and the
    /// wear they sum averages over all of it (seed 1 of the paper study makes ≈ 930
    /// updates over its kinds and directions), while each update's own sampling error
    /// is independent of the next one's and averages out over the steps. 0: every
    /// update runs afresh from the steady curving state on the kind's first stretch
    /// until its rate settles (the early stop of `section`, ≥ 150 m; model revision 5
    /// and before), the same 150–500 m in every step. Measured against that
    /// (2026-12-21, model revision 7, mean ± standard error of μ): 25 m, paper
    /// realizations seeds 1–32, +0.80 ± 0.86 % at a tenth of the simulated distance,
    /// the built-in line seeds 0–7 −0.02 ± 1.03 %; 50 m (revision 6–7) +1.24 ± 0.64 %
    /// and −0.91 ± 0.72 % at a fifth; 12.5 m +2.34 ± 1.91 % (seeds 1–16) and
    /// +0.01 ± 0.78 %, its single runs scattering more for little more speed once the
    /// contact tables dominate. Model revision 12 (2026-12-24), the line seeds 0–23:
    /// +1.62 ± 0.32 % against that loop: short pieces of track that changes from step
    /// to step wear longer than one stretch sampled the same at every step, as the real
    /// line's track is (docs/measurements.md, *What the ≤ 1 s goal for the line would
    /// cost*). Model revision 13 (2026-12-24): 12.5 m after a 5 m lead-in, the line seeds
    /// 0–23 +1.08 ± 0.45 % against that loop (25 m without a lead-in, revision 12's
    /// default, +1.62 ± 0.32 %; 12.5 m without one +2.50 ± 0.54 %) for a quarter less
    /// time; the paper realizations seeds 1–32 −0.41 ± 1.59 % against revision 12 for a
    /// fifth less CPU; load reuse on an R 400 m line moves μ by −1.04 ± 0.34 % (72 pairs;
    /// revision 12 −1.04 ± 0.27 %).
    pub continued_sample_m: f64,
    /// Distance a continued run goes on unsampled before its sample, m; default 5 m
    /// (0.18–0.3 s at 60–100 km/h: the wheelsets' creep-damped lateral and yaw modes,
    /// time constants of tens of ms, settle on the new contact tables, the profiles
    /// having moved by up to ≈ 0.2 mm since the state was saved). Measured on the
    /// built-in line (model revision 12 physics otherwise, seeds 0–23, against the
    /// naive loop): 25 m samples +1.62 ± 0.32 % without it, +1.30 ± 0.35 % with it;
    /// 12.5 m samples +2.50 ± 0.54 % without, +1.08 ± 0.45 % with: what lengthened μ
    /// with short samples was the start of each update, not the sample's length. A
    /// kind's first run starts from the steady state with the section's transient
    /// instead.
    pub continued_lead_in_m: f64,
    /// Time step of the lead-in, s; default 5 ms, four times the dynamics' 1.25 ms (the
    /// steady solve runs at 10 ms). Nothing of the lead-in is sampled, so it needs the
    /// integration's stability (the stiff modes are implicit), not its accuracy: it lets
    /// the wheelsets settle onto the new tables, and the sample after it runs at the
    /// dynamics' own step. Measured (model revision 13 otherwise, 2026-12-25, the
    /// built-in line seeds 0–23 against the 1.25 ms lead-in): 2.5 ms −0.10 ± 0.26 %,
    /// 5 ms +0.14 ± 0.35 %, 10 ms +0.61 ± 0.37 %; the paper realizations seeds 1–16
    /// 2.5 ms −2.45 ± 1.44 %, 5 ms −0.43 ± 0.87 %. 5 ms takes 5 % of the instructions off
    /// a line run (`callgrind`), less than the steps it saves, since the block Jacobians
    /// are remade every 20 ms of simulated time whatever the step.
    pub continued_lead_in_time_step_s: f64,
    /// Length of each kind's irregularity stretch for continued runs, m; default 5000 m.
    /// A run that would pass its end starts afresh at its beginning (steady state,
    /// transient).
    pub continued_track_m: f64,
}

impl WearModelSettings {
    /// Whether load updates continue each kind on consecutive track.
    pub fn continued(&self) -> bool {
        self.continued_sample_m > 0.0
    }

    /// The longest continued sample a kind's track holds after a fresh run's
    /// transient, m (a sample must be shorter).
    pub fn longest_continued_sample_m(&self) -> f64 {
        self.continued_track_m - self.section.transient_m
    }

    /// Checks the settings that no other type checks.
    pub fn validate(&self) -> Result<(), MileageError> {
        let s = self.continued_sample_m;
        if !(s.is_finite() && s >= 0.0) {
            return Err(MileageError::Input(format!(
                "continued_sample_m must be ≥ 0 m (0: fresh runs), got {s}"
            )));
        }
        let lead = self.continued_lead_in_m;
        if !(lead.is_finite() && lead >= 0.0) {
            return Err(MileageError::Input(format!(
                "continued_lead_in_m must be ≥ 0 m (0: sample from the first metre), got \
                 {lead}"
            )));
        }
        let dt = self.continued_lead_in_time_step_s;
        if !(dt.is_finite() && dt > 0.0 && dt <= 0.01) {
            return Err(MileageError::Input(format!(
                "continued_lead_in_time_step_s must lie in (0, 0.01] s (the steady solve's \
                 10 ms is the longest step the dynamics is run at), got {dt}"
            )));
        }
        let longest = self.longest_continued_sample_m();
        if self.continued() && s + lead >= longest {
            return Err(MileageError::Input(format!(
                "continued_sample_m = {s} m with continued_lead_in_m = {lead} m must be \
                 shorter than {longest} m (the {} m of track each section kind continues \
                 on, less its {} m transient)",
                self.continued_track_m, self.section.transient_m
            )));
        }
        Ok(())
    }
}

impl Default for WearModelSettings {
    fn default() -> Self {
        Self {
            track_geometry: TrackGeometry::default(),
            material: Material::default(),
            table: ContactSettings::default().applied_to(&TableSettings::default()),
            track: TrackDynamics::default(),
            wear_law: WearLawConfig::default(),
            section: SectionRunSettings::default(),
            torque_nm: -200.0,
            continued_sample_m: 12.5,
            continued_lead_in_m: 5.0,
            continued_lead_in_time_step_s: 5e-3,
            continued_track_m: 5000.0,
        }
    }
}

/// The section wear model of the real dynamics.
pub struct DynamicsWearModel {
    vehicle: VehicleParams,
    /// The rail placed on the track, shared by every table.
    rails: Arc<TrackRails>,
    settings: WearModelSettings,
    law: Box<dyn WearLaw>,
    shear_modulus_pa: f64,
    grid: Option<ProfileGrid>,
    /// The current profiles (vehicle order); tables are built from them lazily, on the
    /// first load of each orientation that is actually computed.
    wheels: Vec<Profile>,
    /// Tables built for the current profiles, with the (left, right) vehicle wheels of
    /// each; equal profile pairs share one table.
    tables: Vec<((usize, usize), WheelsetContactTable)>,
    /// Indices into `tables` in running order for the forward and reversed vehicle.
    forward: Option<[usize; 4]>,
    reversed: Option<[usize; 4]>,
    /// The tables the (left, right) vehicle wheels ran on with the profiles before the
    /// current ones (the last profiles that had tables): where the new tables' sample
    /// solves start (`build_table_after`).
    previous: Vec<((usize, usize), WheelsetContactTable)>,
    seeds: BTreeMap<(SectionKind, Orientation), u64>,
    default_seed: u64,
    ends: BTreeMap<(SectionKind, Orientation), Continuation>,
    /// Floor of the early stop's reference rate for the next load set, mg/m.
    early_stop_floor_mg_per_m: f64,
    /// Threads for the section runs of one load set; none: in the caller's thread.
    pool: Option<rayon::ThreadPool>,
    /// Section runs and tables built so far (for benchmarks and reports).
    pub section_runs: usize,
    pub tables_built: usize,
    pub sampled_m: f64,
}

impl DynamicsWearModel {
    /// `seeds` gives the irregularity seed of every (kind, orientation) that will be run
    /// (derived from the realization seed by the caller); others use `default_seed`.
    pub fn new(
        vehicle: VehicleParams,
        rail: Profile,
        settings: WearModelSettings,
        seeds: BTreeMap<(SectionKind, Orientation), u64>,
        default_seed: u64,
    ) -> Result<Self, MileageError> {
        settings
            .wear_law
            .validate()
            .map_err(|e| MileageError::Model(format!("wear law: {e}")))?;
        settings.validate()?;
        let law = settings.wear_law.build();
        let shear_modulus_pa = settings.material.shear_modulus_pa();
        let rails = TrackRails::new(&rail, &settings.track_geometry, &settings.table)
            .map_err(|e| MileageError::Model(format!("contact table: {e}")))?;
        Ok(Self {
            vehicle,
            rails,
            settings,
            law,
            shear_modulus_pa,
            grid: None,
            wheels: Vec::new(),
            tables: Vec::new(),
            forward: None,
            reversed: None,
            previous: Vec::new(),
            seeds,
            default_seed,
            ends: BTreeMap::new(),
            early_stop_floor_mg_per_m: 0.0,
            pool: None,
            section_runs: 0,
            tables_built: 0,
            sampled_m: 0.0,
        })
    }
}

impl DynamicsWearModel {
    /// Runs the sections of one load set on `threads` threads (default 1). Every run is
    /// a pure function of the profiles, the kind and its seed, and the loads are
    /// summed in the same order, so the results are bit for bit the same for any count.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), MileageError> {
        let threads = threads.max(1);
        self.pool = if threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|i| format!("section-{i}"))
                .build()
                .map_err(|e| MileageError::Model(format!("{threads} section threads: {e}")))?;
            Some(pool)
        } else {
            None
        };
        Ok(())
    }

    fn grid(&self) -> Result<ProfileGrid, MileageError> {
        self.grid.ok_or_else(|| {
            MileageError::Model("wear load requested before the profiles were set".into())
        })
    }

    /// The section input of one (kind, orientation) with the current tables.
    fn input_for<'a>(
        &'a self,
        section: &'a Section,
        key: &LoadKey,
        ix: [usize; 4],
    ) -> Result<SectionInput<'a>, MileageError> {
        let grid = self.grid()?;
        Ok(SectionInput {
            section,
            tables: ix.map(|k| &self.tables[k].1),
            vehicle: &self.vehicle,
            track: &self.settings.track,
            wear_law: self.law.as_ref(),
            shear_modulus_pa: self.shear_modulus_pa,
            grid,
            torque_nm: self.settings.torque_nm,
            seed: self.seeds.get(key).copied().unwrap_or(self.default_seed),
        })
    }

    /// Books a finished run and maps its load onto the vehicle's wheels.
    fn finish(
        &mut self,
        key: LoadKey,
        run: Result<SectionRun, SectionError>,
    ) -> Result<WheelWearLoads, MileageError> {
        let (kind, orientation) = key;
        let run = run.map_err(|e| {
            MileageError::Model(format!(
                "section R = {} m, {:?}, {} km/h, {orientation:?}: {e}",
                kind.radius_m().map_or("inf".to_string(), |r| r.to_string()),
                kind.direction(),
                kind.speed_kmh()
            ))
        })?;
        self.section_runs += 1;
        self.sampled_m += run.sampled_m;
        let load = run
            .load
            .to_vehicle_order(orientation == Orientation::Reversed);
        if self.settings.continued() {
            self.ends.insert(
                key,
                Continuation {
                    state: run.end_state,
                    s_m: run.end_s_m,
                },
            );
        }
        Ok(WheelWearLoads {
            y0_mm: load.y0_mm,
            dy_mm: load.dy_mm,
            wear_mg_per_m: load.wear_mg_per_m,
            max_rail_curvature_per_mm: load.max_rail_curvature_per_mm,
        })
    }

    /// One run of `key`: a sample of `continued_sample_m` continued from its previous
    /// run when the settings ask for it, else from the steady curving state.
    fn run(&self, input: &SectionInput<'_>, key: &LoadKey) -> Result<SectionRun, SectionError> {
        let mut section = self.settings.section;
        section.convergence_floor_mg_per_m = section
            .convergence_floor_mg_per_m
            .max(self.early_stop_floor_mg_per_m);
        if !self.settings.continued() {
            return run_section(input, &section, None);
        }
        // A fixed sample: the early stop's shortest and longest distance are one.
        section.distance_m = self.settings.continued_sample_m;
        section.min_distance_m = self.settings.continued_sample_m;
        run_section_on_track(
            input,
            &section,
            self.ends.get(key),
            self.settings.continued_track_m,
            LeadIn {
                distance_m: self.settings.continued_lead_in_m,
                time_step_s: self.settings.continued_lead_in_time_step_s,
            },
        )
    }

    /// The tables of `orientation` in running order, built now if the current profiles
    /// have none yet. Forward wheelset w = vehicle wheels (2w, 2w+1); the reversed
    /// running wheelset w' is the vehicle's wheelset 3 − w' with its wheels swapped.
    fn tables_for(&mut self, orientation: Orientation) -> Result<[usize; 4], MileageError> {
        self.build_tables(&[orientation])?;
        match orientation {
            Orientation::Forward => self.forward,
            Orientation::Reversed => self.reversed,
        }
        .ok_or_else(|| MileageError::Model("contact tables missing after their build".into()))
    }

    /// Builds the tables that `orientations` lack (on the section threads when there
    /// are several), sharing one between wheelsets whose (left, right) profiles are
    /// equal, and mirroring the table of (a, b) for (b, a) (`WheelsetContactTable::
    /// mirrored`: equal to 1e-4 in every quantity, half the builds).
    fn build_tables(&mut self, orientations: &[Orientation]) -> Result<(), MileageError> {
        let pair = wheel_pair;
        let same = |ab, lr| same_profiles(&self.wheels, ab, lr);
        let mut missing: Vec<(usize, usize)> = Vec::new();
        let mut wanted: Vec<Orientation> = Vec::new();
        // Forward first, and always with the reversed: the forward tables are built and
        // the reversed ones mirrored from them whatever order the loads are asked in, so
        // the tables (equal only to 1e-4 to built ones) and the results do not depend on
        // that order or on the thread count.
        let mut order = Vec::new();
        if !orientations.is_empty() {
            order.push(Orientation::Forward);
        }
        if orientations.contains(&Orientation::Reversed) {
            order.push(Orientation::Reversed);
        }
        for o in order {
            let have = match o {
                Orientation::Forward => self.forward,
                Orientation::Reversed => self.reversed,
            };
            if have.is_some() || wanted.contains(&o) {
                continue;
            }
            wanted.push(o);
            for w in 0..4 {
                let lr = pair(o, w);
                let built = self.tables.iter().any(|(k, _)| same(*k, lr));
                if !built && !missing.iter().any(|k| same(*k, lr)) {
                    missing.push(lr);
                }
            }
        }
        if wanted.is_empty() {
            return Ok(());
        }
        let build = |&(l, r): &(usize, usize)| {
            let previous = self.previous.iter().find(|(k, _)| *k == (l, r));
            build_table_on(
                &self.rails,
                &self.wheels[l],
                &self.wheels[r],
                &self.settings.material,
                &self.settings.table,
                previous.map(|(_, t)| t),
            )
            .map_err(|e| MileageError::Model(format!("contact table: {e}")))
        };
        // A pair whose swap is built (or about to be) is that table's mirror image.
        let swapped = |(l, r): (usize, usize)| (r, l);
        let mut to_build: Vec<(usize, usize)> = Vec::new();
        let mut to_mirror: Vec<(usize, usize)> = Vec::new();
        for lr in missing {
            let sw = swapped(lr);
            let have = self.tables.iter().any(|(k, _)| same(*k, sw))
                || to_build.iter().any(|k| same(*k, sw));
            if have {
                to_mirror.push(lr);
            } else {
                to_build.push(lr);
            }
        }
        let built: Vec<Result<WheelsetContactTable, MileageError>> = match &self.pool {
            Some(pool) if to_build.len() > 1 => {
                use rayon::prelude::*;
                pool.install(|| to_build.par_iter().map(build).collect())
            }
            _ => to_build.iter().map(build).collect(),
        };
        for (lr, t) in to_build.into_iter().zip(built) {
            self.tables.push((lr, t?));
            self.tables_built += 1;
        }
        for lr in to_mirror {
            let sw = swapped(lr);
            let mirror = self
                .tables
                .iter()
                .find(|(k, _)| same_profiles(&self.wheels, *k, sw))
                .and_then(|(_, t)| t.mirrored());
            let t = match mirror {
                Some(t) => t,
                None => {
                    self.tables_built += 1;
                    build(&lr)?
                }
            };
            self.tables.push((lr, t));
        }
        for o in wanted {
            let mut ix = [0; 4];
            for (w, slot) in ix.iter_mut().enumerate() {
                let lr = pair(o, w);
                *slot = self
                    .tables
                    .iter()
                    .position(|(ab, _)| same_profiles(&self.wheels, *ab, lr))
                    .ok_or_else(|| MileageError::Model("a contact table was not built".into()))?;
            }
            match o {
                Orientation::Forward => self.forward = Some(ix),
                Orientation::Reversed => self.reversed = Some(ix),
            }
        }
        Ok(())
    }
}

/// The (left, right) vehicle wheels of running wheelset `w`: forward w = vehicle wheels
/// (2w, 2w+1); the reversed running wheelset w is the vehicle's wheelset 3 − w with its
/// wheels swapped.
fn wheel_pair(orientation: Orientation, w: usize) -> (usize, usize) {
    match orientation {
        Orientation::Forward => (2 * w, 2 * w + 1),
        Orientation::Reversed => (2 * (3 - w) + 1, 2 * (3 - w)),
    }
}

/// Whether the (left, right) wheels `ab` have the same profiles as `lr`: then they share
/// one contact table.
fn same_profiles(wheels: &[Profile], ab: (usize, usize), lr: (usize, usize)) -> bool {
    wheels[ab.0].z_mm() == wheels[lr.0].z_mm() && wheels[ab.1].z_mm() == wheels[lr.1].z_mm()
}

impl SectionWearModel for DynamicsWearModel {
    fn set_profiles(&mut self, wheels: &[Profile]) -> Result<(), MileageError> {
        if wheels.len() != 8 {
            return Err(MileageError::Model(format!(
                "the vehicle has 4 wheelsets (8 wheels), got {} wheel profiles",
                wheels.len()
            )));
        }
        self.grid = Some(ProfileGrid::of(&wheels[0]));
        // Contact tables (~5 ms each) wait for the first load that is really computed.
        self.wheels = wheels.to_vec();
        // The step's runs are done: which samples of its tables were solved is settled.
        let mut used = Vec::new();
        for (o, ix) in [
            (Orientation::Forward, self.forward),
            (Orientation::Reversed, self.reversed),
        ] {
            for (w, &k) in ix.iter().flatten().enumerate() {
                used.push((wheel_pair(o, w), self.tables[k].1.clone()));
            }
        }
        if !used.is_empty() {
            self.previous = used;
        }
        self.tables.clear();
        self.forward = None;
        self.reversed = None;
        Ok(())
    }

    fn set_early_stop_floor(&mut self, mg_per_m: f64) {
        self.early_stop_floor_mg_per_m = if mg_per_m.is_finite() {
            mg_per_m.max(0.0)
        } else {
            0.0
        };
    }

    fn wear_load(
        &mut self,
        kind: &SectionKind,
        orientation: Orientation,
    ) -> Result<WheelWearLoads, MileageError> {
        self.grid()?;
        let key = (*kind, orientation);
        let ix = self.tables_for(orientation)?;
        let section = kind.section(self.settings.section.distance_m);
        let input = self.input_for(&section, &key, ix)?;
        let run = self.run(&input, &key);
        self.finish(key, run)
    }

    fn wear_loads(&mut self, keys: &[LoadKey]) -> Result<Vec<WheelWearLoads>, MileageError> {
        if self.pool.is_none() || keys.len() < 2 {
            return keys
                .iter()
                .map(|(kind, orientation)| self.wear_load(kind, *orientation))
                .collect();
        }
        self.grid()?;
        let orientations: Vec<Orientation> = keys.iter().map(|k| k.1).collect();
        self.build_tables(&orientations)?;
        let mut jobs = Vec::with_capacity(keys.len());
        for key in keys {
            let ix = self.tables_for(key.1)?;
            jobs.push((*key, key.0.section(self.settings.section.distance_m), ix));
        }
        let runs: Vec<Result<SectionRun, SectionError>> = {
            let this = &*self;
            let inputs = jobs
                .iter()
                .map(|(key, section, ix)| this.input_for(section, key, *ix))
                .collect::<Result<Vec<_>, _>>()?;
            let run_all = || {
                use rayon::prelude::*;
                inputs
                    .par_iter()
                    .zip(&jobs)
                    .map(|(input, (key, _, _))| this.run(input, key))
                    .collect()
            };
            match &this.pool {
                Some(pool) => pool.install(run_all),
                None => run_all(),
            }
        };
        jobs.into_iter()
            .zip(runs)
            .map(|((key, _, _), run)| self.finish(key, run))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::section::CurveDirection;

    /// S1002 with a tread hollow of `depth_mm` (a different wheel for every depth).
    fn hollowed(depth_mm: f64) -> Profile {
        let p = Profile::s1002();
        let z = (0..p.len())
            .map(|i| {
                let u = (p.y0_mm() + i as f64 * p.dy_mm() - 5.0) / 12.0;
                p.z_mm()[i]
                    - if u.abs() < 1.0 {
                        depth_mm * (1.0 - u * u).powi(2)
                    } else {
                        0.0
                    }
            })
            .collect();
        p.with_heights(z).unwrap()
    }

    /// R 600 m, 100 mm cant, 80 km/h.
    fn curve_kind() -> SectionKind {
        Section {
            length_m: 100.0,
            radius_m: Some(600.0),
            direction: CurveDirection::Right,
            cant_mm: 100.0,
            speed_kmh: 80.0,
        }
        .kind()
    }

    /// The default vehicle on UIC60 rails, every kind's irregularity seed 7.
    fn model(settings: WearModelSettings) -> DynamicsWearModel {
        DynamicsWearModel::new(
            VehicleParams::default(),
            Profile::uic60(),
            settings,
            BTreeMap::new(),
            7,
        )
        .unwrap()
    }

    #[test]
    fn the_loads_do_not_depend_on_the_order_the_directions_are_asked_in() {
        // Eight different wheels, so every reversed table is a mirror of a forward one.
        // Whichever direction comes first, the forward tables are built and the reversed
        // mirrored, so both orders give the same loads bit for bit.
        let wheels: Vec<Profile> = (0..8).map(|k| hollowed(0.05 * (k + 1) as f64)).collect();
        let mut settings = WearModelSettings::default();
        settings.section.distance_m = 60.0;
        settings.section.convergence_tolerance = 0.0;
        let kind = curve_kind();
        let loads = |first: Orientation, second: Orientation| {
            let mut m = model(settings.clone());
            m.set_profiles(&wheels).unwrap();
            let a = m.wear_load(&kind, first).unwrap();
            let b = m.wear_load(&kind, second).unwrap();
            assert_eq!(m.tables_built, 4, "the reversed tables are mirrored");
            (a, b)
        };
        let (f1, r1) = loads(Orientation::Forward, Orientation::Reversed);
        let (r2, f2) = loads(Orientation::Reversed, Orientation::Forward);
        assert_eq!(f1, f2);
        assert_eq!(r1, r2);
        assert!(f1.wheel_total_mg_per_m(0) > 0.0);
    }

    #[test]
    fn the_reversed_run_of_fore_aft_symmetric_profiles_is_the_forward_run_of_the_other_hand_end_for_end()
     {
        // Wheelset w's (left, right) profiles are wheelset 3 − w's, every wheelset's
        // left unlike its right: the reversed vehicle's running order meets the mirror
        // images of the forward one's tables, so on perfect track its loads on a
        // right-hand curve are the forward loads on a left-hand one with the wheelsets
        // end for end (`MileageSettings::mirror_reversed_runs`), to the rounding of the
        // dynamics (the hand test's 1e-6). With unlike ends they are not.
        use crate::track::irregularity::IrregularityLevel;
        use crate::wear::step::fore_aft;
        let mut settings = WearModelSettings::default();
        settings.section.distance_m = 100.0;
        settings.section.convergence_tolerance = 0.0;
        settings.section.irregularity.level = IrregularityLevel::None;
        settings.continued_sample_m = 0.0;
        let kind = curve_kind();
        let [a, b, c, d] = [0.05, 0.4, 0.15, 0.3].map(hollowed);
        let loads = |wheels: &[Profile]| {
            let mut m = model(settings.clone());
            m.set_profiles(wheels).unwrap();
            let reversed = m.wear_load(&kind, Orientation::Reversed).unwrap();
            let forward = m.wear_load(&kind.reversed(), Orientation::Forward).unwrap();
            (reversed, forward)
        };
        let worst_difference = |(r, f): &(WheelWearLoads, WheelWearLoads)| {
            let mut worst = 0.0f64;
            for v in 0..8 {
                let (x, y) = (&r.wear_mg_per_m[v], &f.wear_mg_per_m[fore_aft(v, 8)]);
                let peak = x.iter().chain(y).cloned().fold(0.0, f64::max);
                for (p, q) in x.iter().zip(y) {
                    worst = worst.max((p - q).abs() / peak);
                }
            }
            worst
        };
        let symmetric = [&a, &b, &c, &d, &c, &d, &a, &b].map(|p| p.clone());
        let pair = loads(&symmetric);
        assert!(pair.0.wheel_total_mg_per_m(7) > 0.0);
        let worst = worst_difference(&pair);
        assert!(worst <= 1e-6, "worst element {worst} of its wheel's peak");
        for v in 0..8 {
            let (x, y) = (
                &pair.0.max_rail_curvature_per_mm[v],
                &pair.1.max_rail_curvature_per_mm[fore_aft(v, 8)],
            );
            for (p, q) in x.iter().zip(y) {
                assert!((p - q).abs() <= 1e-9, "wheel {v}: {p} vs {q}");
            }
        }
        let unlike = [&a, &b, &c, &d, &d, &c, &b, &a].map(|p| p.clone());
        let worst = worst_difference(&loads(&unlike));
        assert!(worst > 0.01, "unlike ends differ: {worst}");
    }

    #[test]
    fn a_continued_sample_longer_than_its_track_or_negative_is_refused_by_name() {
        let refused = |sample: f64| {
            let settings = WearModelSettings {
                continued_sample_m: sample,
                ..WearModelSettings::default()
            };
            let e = DynamicsWearModel::new(
                VehicleParams::default(),
                Profile::uic60(),
                settings,
                BTreeMap::new(),
                7,
            )
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
            assert!(e.contains("continued_sample_m"), "{sample}: {e}");
            e
        };
        let long = refused(5000.0);
        assert!(long.contains("4970") && long.contains("5000"), "{long}");
        assert!(refused(-1.0).contains("-1"));
        assert!(refused(f64::NAN).contains("NaN"));
        let fits = WearModelSettings {
            continued_sample_m: 4000.0,
            ..WearModelSettings::default()
        };
        assert!(fits.validate().is_ok());
    }

    #[test]
    fn a_continued_kind_samples_the_next_stretch_and_a_fresh_one_the_same_stretch() {
        let wheels = vec![Profile::s1002(); 8];
        let kind = curve_kind();
        let twice = |continued: bool| {
            let mut settings = WearModelSettings::default();
            settings.section.distance_m = 60.0;
            settings.section.convergence_tolerance = 0.0;
            settings.continued_sample_m = if continued { 60.0 } else { 0.0 };
            let mut m = model(settings);
            m.set_profiles(&wheels).unwrap();
            let a = m.wear_load(&kind, Orientation::Forward).unwrap();
            let b = m.wear_load(&kind, Orientation::Forward).unwrap();
            (a, b, m.sampled_m)
        };
        let (a, b, _) = twice(false);
        assert_eq!(
            a, b,
            "a fresh run samples the kind's first stretch every time"
        );
        let (c, d, sampled) = twice(true);
        assert_eq!(c, a, "the first run of a kind starts afresh");
        assert!(
            (sampled - 120.0).abs() < 0.5,
            "two samples of 60 m: {sampled}"
        );
        assert_ne!(d, c, "the second run samples the stretch after the first");
        assert_eq!(
            twice(true),
            (c, d, sampled),
            "continued runs are deterministic"
        );
    }
}
