//! The sweep: the (s_x, s_y) grid × realization seeds, split into jobs that any number
//! of workers compute, journaled, then aggregated into the fields Eμ(s), Dμ(s), the
//! marginal densities of μ and the profile field ζ(S, y) (paper sections 6–7).
//!
//! This module is the process-free part of the runner: the plan stored in the sweep
//! directory, the [`Realizer`] abstraction a worker runs, the scheduling book-keeping
//! ([`schedule`]), the lock file ([`lock`]) and the output writers ([`output`]). The
//! coordinator and worker binaries only add processes and iceoryx2 around it.

pub mod lock;
pub mod merge;
pub mod optimize;
pub mod output;
pub mod physics;
pub mod schedule;
pub mod shard;
pub mod trivial;

use std::collections::HashMap;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::protocol::{Job, JobKey, Sample, SampleRecord, Stiffness, fnv1a64};

pub use trivial::TrivialRealizer;

/// File names inside a sweep directory.
pub mod files {
    /// The plan as run (grid, seeds, snapshots, realizer, scenario hash), JSON.
    pub const PLAN: &str = "plan.json";
    /// The scenario as run, TOML.
    pub const SCENARIO: &str = "scenario.toml";
    /// The append-only sample journal.
    pub const JOURNAL: &str = "journal.bin";
    /// Lock file holding the running coordinator's PID.
    pub const LOCK: &str = "coordinator.lock";
    /// The coordinator's log.
    pub const LOG: &str = "sweep.log";
    /// Progress snapshot the coordinator rewrites every second (for `status`).
    pub const PROGRESS: &str = "progress.json";
    pub const FIELDS_CSV: &str = "fields.csv";
    pub const FIELDS_JSON: &str = "fields.json";
    pub const MARGINALS_CSV: &str = "marginals.csv";
    pub const PROFILES_CSV: &str = "profiles.csv";
}

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {msg}")]
    Format { path: PathBuf, msg: String },
    #[error("{path}: field `{field}` = {value}: {why}")]
    Invalid {
        path: PathBuf,
        field: &'static str,
        value: String,
        why: &'static str,
    },
    #[error(
        "{dir} holds a sweep of a different scenario (hash {stored}, this one {given}); \
         use another --out directory"
    )]
    ScenarioMismatch {
        dir: PathBuf,
        stored: String,
        given: String,
    },
    #[error(
        "{dir}: its plan was made for physics hash {planned}, but this build gives {own} \
         for the sweep's scenario.toml (model revision {revision}): run the workers of \
         the build that planned the sweep (another model revision would journal samples \
         of other physics under the plan's hash), and leave scenario.toml as it is"
    )]
    BuildMismatch {
        dir: PathBuf,
        planned: String,
        own: String,
        revision: u32,
    },
    #[error("unknown built-in scenario `{0}` (built-ins: trivial)")]
    UnknownScenario(String),
    /// Boxed: a scenario error is large and sweep errors travel through every `?`.
    #[error(transparent)]
    Scenario(Box<crate::scenario::ScenarioError>),
    #[error(transparent)]
    Journal(#[from] crate::journal::JournalError),
    #[error(transparent)]
    Lock(#[from] lock::LockError),
}

impl From<crate::scenario::ScenarioError> for SweepError {
    fn from(e: crate::scenario::ScenarioError) -> Self {
        SweepError::Scenario(Box::new(e))
    }
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |source| SweepError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// One realization: a pure function of (scenario, stiffness, seed). Implemented by the
/// trivial benchmark job here and by the physics pipeline (`mileage::realize`).
pub trait Realizer: Send + Sync {
    /// Runs the realization for `seed` at `stiffness`; `Err` carries a message for the
    /// journal when the realization fails.
    fn realize(&self, stiffness: Stiffness, seed: u64) -> Result<Sample, String>;
}

/// Which realizer a sweep runs; stored in the plan so every worker builds the same one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RealizerConfig {
    /// The closed-form benchmark job ([`TrivialRealizer`]).
    Trivial(TrivialRealizer),
    /// The wear-to-exhaustion physics of the scenario stored as `scenario.toml` in the
    /// sweep directory.
    Physics,
}

/// Builds the realizer of the sweep in `dir` from its plan: the one entry point a worker
/// uses, so adding a realizer kind changes only this function and [`RealizerConfig`].
pub fn realizer_for(dir: &Path) -> Result<Box<dyn Realizer>, SweepError> {
    let plan = SweepPlan::load(dir)?;
    match plan.realizer {
        RealizerConfig::Trivial(t) => Ok(Box::new(t)),
        RealizerConfig::Physics => {
            let scenario = crate::scenario::Scenario::load(&dir.join(files::SCENARIO))?;
            // The hash carries the model revision: a worker of another build (an older
            // binary left on a node, a shard's stale copy) must not journal its samples
            // under this plan, whose resume would then mix two models.
            let own = scenario.physics_hash_hex()?;
            if own != plan.scenario_hash {
                return Err(SweepError::BuildMismatch {
                    dir: dir.to_path_buf(),
                    planned: plan.scenario_hash,
                    own,
                    revision: crate::scenario::MODEL_REVISION,
                });
            }
            Ok(Box::new(physics::PhysicsRealizer::new(scenario)?))
        }
    }
}

/// The plan of a physics sweep of `scenario`: its grid over E (s_x fastest, as
/// `scenario::SweepSpec::grid_points`), its seeds, its snapshot distances and its
/// physics hash (blind to grid and seeds, so extensions reuse samples). The snapshot
/// grid point is the one nearest the reference stiffness in the grid's index space.
pub fn plan_from_scenario(scenario: &crate::scenario::Scenario) -> Result<SweepPlan, SweepError> {
    let sw = &scenario.sweep;
    let xs: Vec<f64> = sw
        .sx_mn_per_m
        .points(sw.grid[0])
        .iter()
        .map(|v| v * 1e6)
        .collect();
    let ys: Vec<f64> = sw
        .sy_mn_per_m
        .points(sw.grid[1])
        .iter()
        .map(|v| v * 1e6)
        .collect();
    let r = scenario.reference_stiffness();
    let nearest = |vals: &[f64], v: f64| {
        vals.iter()
            .copied()
            .min_by(|a, b| (a - v).abs().total_cmp(&(b - v).abs()))
            .unwrap_or(v)
    };
    Ok(SweepPlan {
        snapshot_points: vec![Stiffness {
            s_x_n_per_m: nearest(&xs, r.sx_n_per_m()),
            s_y_n_per_m: nearest(&ys, r.sy_n_per_m()),
        }],
        s_x_n_per_m: xs,
        s_y_n_per_m: ys,
        seeds: sw.seeds as u64,
        first_seed: sw.first_seed,
        snapshot_distances_km: sw.snapshot_km.clone(),
        realizer: RealizerConfig::Physics,
        scenario_hash: scenario.physics_hash_hex()?,
        shard: None,
        points: Vec::new(),
    })
}

/// A grid axis: `n` equally spaced stiffnesses from `min` to `max` inclusive, N/m.
/// Doubling-style refinements (n → 2n − 1) reproduce the old points bit-exactly, so
/// their samples are reused.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub min_n_per_m: f64,
    pub max_n_per_m: f64,
    pub n: usize,
}

impl Axis {
    pub fn values(&self) -> Vec<f64> {
        if self.n <= 1 {
            return vec![self.min_n_per_m];
        }
        let span = self.max_n_per_m - self.min_n_per_m;
        (0..self.n)
            .map(|i| self.min_n_per_m + span * (i as f64 / (self.n - 1) as f64))
            .collect()
    }
}

/// What a user asks for: the scenario part (realizer, snapshot distances) and the sweep
/// extent (grid, seeds). Written to the sweep directory as `scenario.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    pub realizer: RealizerConfig,
    /// Longitudinal guidance stiffness axis s_x.
    pub s_x: Axis,
    /// Lateral guidance stiffness axis s_y.
    pub s_y: Axis,
    /// Number of realization seeds per grid point (seeds 0..seeds).
    pub seeds: u64,
    /// Distances at which the snapshot grid points record all wheel profiles, km.
    #[serde(default)]
    pub snapshot_distances_km: Vec<f64>,
}

impl SweepSpec {
    /// A built-in spec by name.
    pub fn builtin(name: &str) -> Result<Self, SweepError> {
        match name {
            // A cheap closed-form sweep for trying the runner and for benchmarks.
            "trivial" => Ok(SweepSpec {
                realizer: RealizerConfig::Trivial(TrivialRealizer::default()),
                s_x: Axis {
                    min_n_per_m: 2.0e5,
                    max_n_per_m: 5.0e6,
                    n: 5,
                },
                s_y: Axis {
                    min_n_per_m: 2.0e5,
                    max_n_per_m: 5.0e6,
                    n: 5,
                },
                seeds: 16,
                snapshot_distances_km: vec![0.0, 50_000.0, 100_000.0],
            }),
            other => Err(SweepError::UnknownScenario(other.to_string())),
        }
    }

    /// Reads a spec from a TOML file.
    pub fn read(path: &Path) -> Result<Self, SweepError> {
        let text = std::fs::read_to_string(path).map_err(io_err(path))?;
        let spec: SweepSpec = toml::from_str(&text).map_err(|e| SweepError::Format {
            path: path.to_path_buf(),
            msg: e.to_string(),
        })?;
        spec.validate(path)?;
        Ok(spec)
    }

    /// Either a built-in name or a TOML file path.
    pub fn from_arg(arg: &str) -> Result<Self, SweepError> {
        let p = Path::new(arg);
        if p.exists() {
            Self::read(p)
        } else {
            Self::builtin(arg)
        }
    }

    fn validate(&self, path: &Path) -> Result<(), SweepError> {
        let invalid = |field, value: String, why| SweepError::Invalid {
            path: path.to_path_buf(),
            field,
            value,
            why,
        };
        for (field, a) in [("s_x", &self.s_x), ("s_y", &self.s_y)] {
            if a.n == 0 {
                return Err(invalid(
                    field,
                    "n = 0".into(),
                    "an axis needs at least one point",
                ));
            }
            if !(a.min_n_per_m > 0.0 && a.max_n_per_m >= a.min_n_per_m && a.max_n_per_m.is_finite())
            {
                return Err(invalid(
                    field,
                    format!("[{}, {}]", a.min_n_per_m, a.max_n_per_m),
                    "stiffnesses must be positive, finite and min ≤ max",
                ));
            }
        }
        if self.seeds == 0 {
            return Err(invalid("seeds", "0".into(), "at least one seed is needed"));
        }
        Ok(())
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// The hash of what determines a sample (realizer and snapshot distances), not of the
    /// sweep extent: a sweep with more seeds or a finer grid keeps the hash and reuses
    /// every sample.
    pub fn scenario_hash(&self) -> String {
        let identity = serde_json::json!({
            "realizer": self.realizer,
            "snapshot_distances_km": self.snapshot_distances_km,
        });
        format!("{:016x}", fnv1a64(identity.to_string().as_bytes()))
    }

    /// The plan: grid, seeds, snapshot points (the centre grid point, the reference
    /// stiffness of Fig. 9) and the hash.
    pub fn plan(&self) -> SweepPlan {
        let xs = self.s_x.values();
        let ys = self.s_y.values();
        let centre = Stiffness {
            s_x_n_per_m: xs[xs.len() / 2],
            s_y_n_per_m: ys[ys.len() / 2],
        };
        SweepPlan {
            s_x_n_per_m: xs,
            s_y_n_per_m: ys,
            seeds: self.seeds,
            first_seed: 0,
            snapshot_points: vec![centre],
            snapshot_distances_km: self.snapshot_distances_km.clone(),
            realizer: self.realizer.clone(),
            scenario_hash: self.scenario_hash(),
            shard: None,
            points: Vec::new(),
        }
    }
}

/// One job before dispatch: a grid point and a seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobSpec {
    pub grid_index: u32,
    pub stiffness: Stiffness,
    pub seed: u64,
    pub snapshots: bool,
}

impl JobSpec {
    pub fn key(&self) -> JobKey {
        JobKey::new(self.stiffness, self.seed)
    }
}

/// The sweep as run: stored as `plan.json` in the sweep directory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepPlan {
    /// s_x values of the grid, N/m.
    pub s_x_n_per_m: Vec<f64>,
    /// s_y values of the grid, N/m.
    pub s_y_n_per_m: Vec<f64>,
    /// Number of seeds at every grid point (common random numbers).
    pub seeds: u64,
    /// First seed: the seeds are first_seed..first_seed + seeds.
    #[serde(default)]
    pub first_seed: u64,
    /// Grid points whose samples carry profile snapshots.
    pub snapshot_points: Vec<Stiffness>,
    /// Snapshot distances, km.
    pub snapshot_distances_km: Vec<f64>,
    pub realizer: RealizerConfig,
    /// Hash of the scenario (see [`SweepSpec::scenario_hash`]).
    pub scenario_hash: String,
    /// The part of the job list this directory runs (`--shard I/N`); `None`: all of it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<shard::Shard>,
    /// Explicit stiffnesses run in addition to the grid (the evaluation points of
    /// `wheelwear optimize`, appended round by round), N/m. They follow the grid points
    /// in [`SweepPlan::grid`]'s index order, so appending keeps every index.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<Stiffness>,
}

impl SweepPlan {
    /// Grid points in index order: i_y · n_x + i_x (s_x fastest, as the scenario's
    /// `grid_points`), then the explicit [`SweepPlan::points`] not on the grid.
    pub fn grid(&self) -> Vec<Stiffness> {
        let mut g = self.rectangular_grid();
        for p in &self.points {
            if !g.iter().any(|q| same_point(*q, *p)) {
                g.push(*p);
            }
        }
        g
    }

    /// The rectangular grid alone, without the explicit points.
    pub fn rectangular_grid(&self) -> Vec<Stiffness> {
        let mut g = Vec::with_capacity(self.s_x_n_per_m.len() * self.s_y_n_per_m.len());
        for &sy in &self.s_y_n_per_m {
            for &sx in &self.s_x_n_per_m {
                g.push(Stiffness {
                    s_x_n_per_m: sx,
                    s_y_n_per_m: sy,
                });
            }
        }
        g
    }

    /// Grid index of every stiffness, by exact bits.
    pub fn index_of(&self) -> HashMap<(u64, u64), u32> {
        self.grid()
            .iter()
            .enumerate()
            .map(|(i, s)| ((s.s_x_n_per_m.to_bits(), s.s_y_n_per_m.to_bits()), i as u32))
            .collect()
    }

    pub fn is_snapshot_point(&self, s: Stiffness) -> bool {
        self.snapshot_points.iter().any(|p| same_point(*p, s))
    }

    /// All jobs (of [`SweepPlan::shard`] only, when set), sorted by (grid point, seed).
    pub fn jobs(&self) -> Vec<JobSpec> {
        let mut jobs = Vec::new();
        for (i, s) in self.grid().into_iter().enumerate() {
            let snapshots = self.is_snapshot_point(s);
            for seed in self.seed_range() {
                if self.shard.is_some_and(|sh| !sh.owns(i as u32, seed)) {
                    continue;
                }
                jobs.push(JobSpec {
                    grid_index: i as u32,
                    stiffness: s,
                    seed,
                    snapshots,
                });
            }
        }
        jobs
    }

    /// The seeds of the plan.
    pub fn seed_range(&self) -> std::ops::Range<u64> {
        self.first_seed..self.first_seed + self.seeds
    }

    pub fn load(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(files::PLAN);
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        serde_json::from_str(&text).map_err(|e| SweepError::Format {
            path: path.clone(),
            msg: e.to_string(),
        })
    }

    /// Writes the plan atomically (temporary file, fsync, rename).
    pub fn store(&self, dir: &Path) -> Result<(), SweepError> {
        let text = serde_json::to_string_pretty(self).unwrap_or_default();
        write_atomic(&dir.join(files::PLAN), text.as_bytes())
    }
}

/// Whether two stiffnesses are the same job point (exact bits, as [`JobKey`]).
pub fn same_point(a: Stiffness, b: Stiffness) -> bool {
    a.s_x_n_per_m.to_bits() == b.s_x_n_per_m.to_bits()
        && a.s_y_n_per_m.to_bits() == b.s_y_n_per_m.to_bits()
}

/// Writes a file so that a crash leaves either the old or the new content.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    use std::io::Write;
    let tmp = path.with_extension("tmp");
    let mut f = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
    f.write_all(bytes).map_err(io_err(&tmp))?;
    f.sync_all().map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

/// Runs one job with `realizer`, turning an error or a panic into a failed record.
pub fn run_job(realizer: &dyn Realizer, job: &Job) -> SampleRecord {
    let start = Instant::now();
    let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
        realizer.realize(job.stiffness, job.seed)
    }))
    .unwrap_or_else(|panic| {
        let msg = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "non-string panic payload".to_string());
        Err(format!("realization panicked: {msg}"))
    });
    let outcome = outcome.map(|mut s| {
        if !job.snapshots {
            s.snapshots.clear();
        }
        s
    });
    SampleRecord {
        grid_index: job.grid_index,
        stiffness: job.stiffness,
        seed: job.seed,
        attempt: job.attempt,
        compute_s: start.elapsed().as_secs_f64(),
        outcome,
    }
}

/// Runs every job of `jobs` in this process on `threads` threads (the in-process
/// reference for the IPC benchmark and the tests), with the same single retry of a
/// failed job as the coordinator. Records are returned sorted by (grid point, seed,
/// attempt).
pub fn run_in_process(
    realizer: &dyn Realizer,
    jobs: &[JobSpec],
    threads: usize,
) -> Vec<SampleRecord> {
    let next = AtomicUsize::new(0);
    let out = Mutex::new(Vec::with_capacity(jobs.len()));
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| {
                let mut local = Vec::new();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(spec) = jobs.get(i) else { break };
                    for attempt in 0..2u8 {
                        let job = Job {
                            ticket: i as u64,
                            grid_index: spec.grid_index,
                            stiffness: spec.stiffness,
                            seed: spec.seed,
                            attempt,
                            snapshots: spec.snapshots,
                        };
                        let rec = run_job(realizer, &job);
                        let ok = rec.outcome.is_ok();
                        local.push(rec);
                        if ok {
                            break;
                        }
                    }
                }
                if let Ok(mut o) = out.lock() {
                    o.extend(local);
                }
            });
        }
    });
    let mut records = out.into_inner().unwrap_or_default();
    records.sort_by_key(|r| (r.grid_index, r.seed, r.attempt));
    records
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refined_axis_reproduces_the_coarse_points_bit_exactly() {
        let coarse = Axis {
            min_n_per_m: 2.0e5,
            max_n_per_m: 5.0e6,
            n: 3,
        };
        let fine = Axis { n: 5, ..coarse };
        let (c, f) = (coarse.values(), fine.values());
        for (i, v) in c.iter().enumerate() {
            assert_eq!(v.to_bits(), f[2 * i].to_bits());
        }
        assert_eq!(*f.last().unwrap(), 5.0e6);
    }

    #[test]
    fn jobs_cover_grid_times_seeds_in_grid_seed_order() {
        let mut spec = SweepSpec::builtin("trivial").unwrap();
        spec.s_x.n = 3;
        spec.s_y.n = 2;
        spec.seeds = 4;
        let jobs = spec.plan().jobs();
        assert_eq!(jobs.len(), 24);
        assert!(
            jobs.windows(2)
                .all(|w| (w[0].grid_index, w[0].seed) < (w[1].grid_index, w[1].seed))
        );
        // Only the centre point (ix 1, iy 1 → index 1·3 + 1) takes snapshots.
        assert!(jobs.iter().all(|j| j.snapshots == (j.grid_index == 4)));
    }

    #[test]
    fn scenario_hash_ignores_extent_but_not_the_realizer() {
        let a = SweepSpec::builtin("trivial").unwrap();
        let mut b = a.clone();
        b.seeds = 99;
        b.s_x.n = 9;
        assert_eq!(a.scenario_hash(), b.scenario_hash());
        let RealizerConfig::Trivial(t) = &mut b.realizer else {
            unreachable!("the trivial spec")
        };
        t.distance_cap_km += 1.0;
        assert_ne!(a.scenario_hash(), b.scenario_hash());
    }

    #[test]
    fn spec_round_trips_through_toml() {
        let a = SweepSpec::builtin("trivial").unwrap();
        let back: SweepSpec = toml::from_str(&a.to_toml()).unwrap();
        assert_eq!(a, back);
    }

    #[test]
    fn invalid_axis_is_reported_with_file_and_field() {
        let (_guard, dir) = crate::scratch::scratch_dir("spec");
        let path = dir.join("bad.toml");
        let mut spec = SweepSpec::builtin("trivial").unwrap();
        spec.s_y.min_n_per_m = -1.0;
        std::fs::write(&path, spec.to_toml()).unwrap();
        let msg = SweepSpec::read(&path).unwrap_err().to_string();
        assert!(msg.contains("bad.toml") && msg.contains("s_y"), "{msg}");
    }

    #[test]
    fn paper_plan_takes_grid_seeds_snapshots_and_hash_from_the_scenario() {
        let mut sc = crate::scenario::Scenario::paper();
        let plan = plan_from_scenario(&sc).unwrap();
        let grid = plan.grid();
        let theirs = sc.sweep.grid_points();
        assert_eq!(grid.len(), theirs.len());
        for (a, b) in grid.iter().zip(&theirs) {
            assert_eq!(a.s_x_n_per_m, b.sx_n_per_m());
            assert_eq!(a.s_y_n_per_m, b.sy_n_per_m());
        }
        assert_eq!(plan.jobs().len(), theirs.len() * sc.sweep.seeds);
        assert_eq!(plan.snapshot_distances_km, sc.sweep.snapshot_km);
        assert!(grid.contains(&plan.snapshot_points[0]));
        // More seeds: same hash (the sweep is extended); other physics: another hash.
        sc.sweep.seeds += 4;
        assert_eq!(
            plan_from_scenario(&sc).unwrap().scenario_hash,
            plan.scenario_hash
        );
        sc.sweep.wear_step_km *= 2.0;
        assert_ne!(
            plan_from_scenario(&sc).unwrap().scenario_hash,
            plan.scenario_hash
        );
    }

    #[test]
    fn a_realizer_of_another_build_or_an_edited_scenario_is_refused_by_name() {
        let (_guard, dir) = crate::scratch::scratch_dir("build-mismatch");
        let sc = crate::scenario::Scenario::paper();
        let mut plan = plan_from_scenario(&sc).unwrap();
        std::fs::write(dir.join(files::SCENARIO), sc.to_toml_string().unwrap()).unwrap();
        plan.store(&dir).unwrap();
        assert!(realizer_for(&dir).is_ok(), "the planning build's own sweep");
        // A plan written by a build of another model revision carries another hash.
        let planned = plan.scenario_hash.clone();
        plan.scenario_hash = "0123456789abcdef".into();
        plan.store(&dir).unwrap();
        let e = realizer_for(&dir).err().expect("refused").to_string();
        for part in [
            "0123456789abcdef",
            planned.as_str(),
            &format!("model revision {}", crate::scenario::MODEL_REVISION),
            "scenario.toml",
        ] {
            assert!(e.contains(part), "{part} missing from: {e}");
        }
    }

    #[test]
    fn panicking_realization_becomes_a_failed_record() {
        let r = TrivialRealizer {
            panic_seeds: vec![3],
            ..TrivialRealizer::default()
        };
        let job = Job {
            ticket: 0,
            grid_index: 0,
            stiffness: Stiffness {
                s_x_n_per_m: 1e6,
                s_y_n_per_m: 1e6,
            },
            seed: 3,
            attempt: 0,
            snapshots: false,
        };
        let rec = run_job(&r, &job);
        assert!(rec.outcome.unwrap_err().contains("panicked"));
    }
}
