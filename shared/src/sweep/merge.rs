//! Merging shard directories (see [`super::shard`]) into one sweep directory whose
//! outputs are those of a single-machine sweep of the same scenario.
//!
//! Each shard directory's plan (scenario hash, grid, seeds, shard) and journal are read
//! exactly once; the journals are settled against the full plan with the runner's own
//! rules ([`output::settle`]) and only jobs a shard owns count for it, so the cost is
//! linear in the number of journaled samples. The merge refuses (unless partial merges
//! are allowed) when the shards ran different scenarios or extents, when a job of the
//! full plan is settled by no shard (reported by the shard that owns it) or by several
//! (reported with the shards holding it). The output directory then receives the full
//! plan, the scenario, a journal holding one settled record per job in (grid point,
//! seed) order, and the fields written by [`output::write_all`] from those records — the
//! same function, inputs and order as a local sweep, hence byte-identical files. The
//! merged directory is an ordinary sweep directory: `status` reads it, and `sweep
//! … --out` on it extends it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::output::{self, OutputSettings};
use super::shard::{self, Shard};
use super::{SweepError, SweepPlan, files, io_err, write_atomic};
use crate::journal;
use crate::protocol::SampleRecord;

/// Merge knobs.
#[derive(Clone, Copy, Debug, Default)]
pub struct MergeSettings {
    /// Write the fields even when jobs are missing or duplicated (default false: refuse,
    /// so partial fields are never mistaken for the sweep's result).
    pub allow_partial: bool,
    /// Output writer settings (must match the local sweep's for identical files).
    pub output: OutputSettings,
}

/// One shard directory as read: its plan and every complete journal record.
pub struct ShardDir {
    pub path: PathBuf,
    pub plan: SweepPlan,
    /// The scenario as run, the bytes of `scenario.toml`.
    pub scenario_toml: Vec<u8>,
    pub records: Vec<SampleRecord>,
    /// Bytes of a torn last journal record (its job counts as not done).
    pub torn_bytes: u64,
}

impl ShardDir {
    /// Reads `dir`'s plan, scenario and journal (once each; nothing is modified).
    pub fn read(dir: &Path) -> Result<ShardDir, MergeError> {
        let plan = SweepPlan::load(dir)?;
        let scenario_path = dir.join(files::SCENARIO);
        let scenario_toml = std::fs::read(&scenario_path).map_err(io_err(&scenario_path))?;
        let contents =
            journal::read::<SampleRecord>(&dir.join(files::JOURNAL)).map_err(SweepError::from)?;
        Ok(ShardDir {
            path: dir.to_path_buf(),
            plan,
            scenario_toml,
            records: contents.records,
            torn_bytes: contents.torn_bytes,
        })
    }

    /// The shard this directory ran (the whole job list when unsharded).
    pub fn shard(&self) -> Shard {
        self.plan.shard.unwrap_or(Shard::WHOLE)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("merge: no shard directories given")]
    NoShards,
    #[error(
        "{dir} ran scenario {hash}, but {first_dir} ran {first_hash}: shards of one sweep \
         must run the same scenario"
    )]
    ScenarioMismatch {
        first_dir: PathBuf,
        first_hash: String,
        dir: PathBuf,
        hash: String,
    },
    #[error(
        "{dir}: plan field `{field}` differs from {first_dir}'s: shards of one sweep must \
         have the same grid, seeds and snapshots"
    )]
    PlanMismatch {
        first_dir: PathBuf,
        dir: PathBuf,
        field: &'static str,
    },
    #[error("--out {out} is also a shard directory; merge into a directory of its own")]
    OutIsShard { out: PathBuf },
    #[error(
        "shards do not cover the job list exactly once (use --allow-partial to write the \
         fields anyway): {0}"
    )]
    Coverage(String),
    #[error(transparent)]
    Sweep(#[from] SweepError),
}

/// What one shard directory contributed.
#[derive(Clone, Debug, Serialize)]
pub struct ShardSummary {
    pub dir: PathBuf,
    /// `I/N`, 1-based; `1/1` for an unsharded directory.
    pub shard: String,
    /// Jobs of the full plan this shard owns.
    pub owned: usize,
    /// Owned jobs it settled (success or a failed retry).
    pub settled: usize,
    /// Journal records read (all attempts, duplicates, records of other plans).
    pub records: usize,
    pub torn_bytes: u64,
}

/// The coverage of the full job list by the shards.
#[derive(Clone, Debug, Serialize)]
pub struct MergeReport {
    pub scenario_hash: String,
    pub total_jobs: usize,
    /// Jobs settled by exactly one shard.
    pub covered_once: usize,
    /// Settled jobs whose realization failed twice.
    pub failed: usize,
    pub shards: Vec<ShardSummary>,
    /// Missing jobs by the shard that owns them.
    pub missing: Vec<MissingJobs>,
    /// Jobs settled by more than one shard: (job as (grid index, seed), directories).
    pub duplicated: Vec<(JobId, Vec<PathBuf>)>,
}

/// A job of the plan as (grid index, seed).
pub type JobId = (u32, u64);

/// The jobs of one shard that no directory settled.
#[derive(Clone, Debug, Serialize)]
pub struct MissingJobs {
    /// The owning shard, `I/N`, or `?` when the shards disagree on N.
    pub shard: String,
    /// Whether a directory of that shard was among the merged ones.
    pub given: bool,
    pub jobs: Vec<JobId>,
}

impl MergeReport {
    /// Whether every job is settled by exactly one shard.
    pub fn is_exact(&self) -> bool {
        self.missing.is_empty() && self.duplicated.is_empty()
    }

    /// A one-line account of missing and duplicated jobs (a few examples each).
    pub fn coverage_text(&self) -> String {
        const EXAMPLES: usize = 5;
        let job = |(g, k): JobId| format!("(grid {g}, seed {k})");
        let more = |n: usize| if n > EXAMPLES { ", …" } else { "" };
        let mut parts = Vec::new();
        for MissingJobs { shard, given, jobs } in &self.missing {
            let ex: Vec<String> = jobs.iter().take(EXAMPLES).map(|&j| job(j)).collect();
            parts.push(format!(
                "shard {shard}: {} job(s) missing{}: {}{}",
                jobs.len(),
                if *given {
                    " (resume that shard: its journal continues)"
                } else {
                    " (no directory of this shard was given)"
                },
                ex.join(", "),
                more(jobs.len())
            ));
        }
        if !self.duplicated.is_empty() {
            let ex: Vec<String> = self
                .duplicated
                .iter()
                .take(EXAMPLES)
                .map(|(j, dirs)| {
                    let d: Vec<String> = dirs.iter().map(|p| p.display().to_string()).collect();
                    format!("{} in {}", job(*j), d.join(" and "))
                })
                .collect();
            parts.push(format!(
                "{} job(s) settled by more than one shard directory: {}{}",
                self.duplicated.len(),
                ex.join(", "),
                more(self.duplicated.len())
            ));
        }
        parts.join("; ")
    }
}

/// The plan the shards are parts of (shard cleared), after checking they agree.
pub fn full_plan(shards: &[ShardDir]) -> Result<SweepPlan, MergeError> {
    let first = shards.first().ok_or(MergeError::NoShards)?;
    let mut plan = first.plan.clone();
    plan.shard = None;
    for s in &shards[1..] {
        if s.plan.scenario_hash != plan.scenario_hash {
            return Err(MergeError::ScenarioMismatch {
                first_dir: first.path.clone(),
                first_hash: plan.scenario_hash.clone(),
                dir: s.path.clone(),
                hash: s.plan.scenario_hash.clone(),
            });
        }
        let p = &s.plan;
        let field = if p.s_x_n_per_m != plan.s_x_n_per_m {
            Some("s_x_n_per_m")
        } else if p.s_y_n_per_m != plan.s_y_n_per_m {
            Some("s_y_n_per_m")
        } else if p.seeds != plan.seeds {
            Some("seeds")
        } else if p.snapshot_points != plan.snapshot_points {
            Some("snapshot_points")
        } else if p.snapshot_distances_km != plan.snapshot_distances_km {
            Some("snapshot_distances_km")
        } else if p.realizer != plan.realizer {
            Some("realizer")
        } else {
            None
        };
        if let Some(field) = field {
            return Err(MergeError::PlanMismatch {
                first_dir: first.path.clone(),
                dir: s.path.clone(),
                field,
            });
        }
    }
    Ok(plan)
}

/// Checks coverage of `plan`'s jobs by the shards and picks, for every covered job, the
/// settled record of the first shard (in argument order) holding it. Records come back
/// in (grid point, seed) order.
pub fn cover(plan: &SweepPlan, shards: &[ShardDir]) -> (MergeReport, Vec<SampleRecord>) {
    let seeds = plan.seeds;
    let n_jobs = plan.grid().len() * seeds as usize;
    let slot = |g: u32, k: u64| g as usize * seeds as usize + k as usize;
    // Per job: the shard positions that settled it (almost always zero or one).
    let mut holders: Vec<Vec<usize>> = vec![Vec::new(); n_jobs];
    let mut chosen: Vec<Option<&SampleRecord>> = vec![None; n_jobs];
    let mut summaries = Vec::with_capacity(shards.len());
    for (si, s) in shards.iter().enumerate() {
        let sh = s.shard();
        let settled = output::settle(plan, &s.records);
        let mut n_settled = 0;
        for (&(g, k), &r) in &settled.records {
            if !sh.owns(g, k) || !output::is_final(r) {
                continue;
            }
            n_settled += 1;
            let i = slot(g, k);
            holders[i].push(si);
            chosen[i].get_or_insert(r);
        }
        let owned = (0..plan.grid().len() as u32)
            .map(|g| (0..seeds).filter(|&k| sh.owns(g, k)).count())
            .sum();
        summaries.push(ShardSummary {
            dir: s.path.clone(),
            shard: sh.to_string(),
            owned,
            settled: n_settled,
            records: s.records.len(),
            torn_bytes: s.torn_bytes,
        });
    }

    // Missing jobs are attributed to their owner when all shards agree on N.
    let counts: Vec<u32> = shards.iter().map(|s| s.shard().count).collect();
    let common_count = counts
        .first()
        .copied()
        .filter(|c| counts.iter().all(|x| x == c));
    let mut missing: BTreeMap<Option<u32>, Vec<JobId>> = BTreeMap::new();
    let mut duplicated = Vec::new();
    let mut records = Vec::with_capacity(n_jobs);
    let mut failed = 0;
    for g in 0..plan.grid().len() as u32 {
        for k in 0..seeds {
            let i = slot(g, k);
            match holders[i].len() {
                0 => missing
                    .entry(common_count.map(|c| shard::owner(g, k, c)))
                    .or_default()
                    .push((g, k)),
                1 => {}
                _ => duplicated.push((
                    (g, k),
                    holders[i]
                        .iter()
                        .map(|&si| shards[si].path.clone())
                        .collect(),
                )),
            }
            if let Some(r) = chosen[i] {
                failed += usize::from(r.outcome.is_err());
                records.push(r.clone());
            }
        }
    }
    let missing = missing
        .into_iter()
        .map(|(owner, jobs)| match (owner, common_count) {
            (Some(index), Some(count)) => MissingJobs {
                shard: Shard { index, count }.to_string(),
                given: shards.iter().any(|s| s.shard().index == index),
                jobs,
            },
            _ => MissingJobs {
                shard: "?".to_string(),
                given: true,
                jobs,
            },
        })
        .collect();
    let covered_once = holders.iter().filter(|h| h.len() == 1).count();
    (
        MergeReport {
            scenario_hash: plan.scenario_hash.clone(),
            total_jobs: n_jobs,
            covered_once,
            failed,
            shards: summaries,
            missing,
            duplicated,
        },
        records,
    )
}

/// The journal image of `records`: header and one frame per record, in order.
fn journal_image(records: &[SampleRecord]) -> Vec<u8> {
    let mut bytes = journal::MAGIC.to_vec();
    for r in records {
        bytes.extend_from_slice(&journal::frame(r));
    }
    bytes
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Reads the shard directories, checks them and writes the merged sweep into `out`
/// (created; a previous merge of the same scenario there is replaced). Returns the
/// coverage report; an inexact coverage is an error unless `allow_partial`.
pub fn merge(
    shard_dirs: &[PathBuf],
    out: &Path,
    settings: &MergeSettings,
) -> Result<MergeReport, MergeError> {
    if shard_dirs.is_empty() {
        return Err(MergeError::NoShards);
    }
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    if let Some(d) = shard_dirs.iter().find(|d| same_dir(d, out)) {
        return Err(MergeError::OutIsShard { out: d.clone() });
    }
    let shards = shard_dirs
        .iter()
        .map(|d| ShardDir::read(d))
        .collect::<Result<Vec<_>, _>>()?;
    let plan = full_plan(&shards)?;
    let (report, records) = cover(&plan, &shards);
    if !report.is_exact() && !settings.allow_partial {
        return Err(MergeError::Coverage(report.coverage_text()));
    }
    let _lock = super::lock::LockFile::acquire(&out.join(files::LOCK)).map_err(SweepError::from)?;
    if out.join(files::PLAN).exists() {
        let stored = SweepPlan::load(out)?;
        if stored.scenario_hash != plan.scenario_hash {
            return Err(SweepError::ScenarioMismatch {
                dir: out.to_path_buf(),
                stored: stored.scenario_hash,
                given: plan.scenario_hash,
            }
            .into());
        }
    }
    plan.store(out)?;
    write_atomic(&out.join(files::SCENARIO), &shards[0].scenario_toml)?;
    write_atomic(&out.join(files::JOURNAL), &journal_image(&records))?;
    output::write_all(out, &plan, &records, &settings.output)?;
    let json = serde_json::to_string_pretty(&report).unwrap_or_default();
    write_atomic(&out.join(MERGE_REPORT), json.as_bytes())?;
    Ok(report)
}

/// The merge's coverage report in the output directory, JSON.
pub const MERGE_REPORT: &str = "merge.json";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{SweepSpec, TrivialRealizer, run_in_process};

    /// A fresh directory, removed when the guard drops.
    fn scratch(name: &str) -> (tempfile::TempDir, PathBuf) {
        crate::scratch::scratch_dir(&format!("merge-{name}"))
    }

    fn spec(fail_seeds: Vec<u64>) -> SweepSpec {
        let mut spec = SweepSpec::builtin("trivial").unwrap();
        spec.s_x.n = 3;
        spec.s_y.n = 3;
        spec.seeds = 5;
        if let super::super::RealizerConfig::Trivial(t) = &mut spec.realizer {
            *t = TrivialRealizer {
                fail_seeds,
                ..t.clone()
            };
        }
        spec
    }

    /// Runs `plan`'s jobs in process and lays the directory out as the coordinator does.
    fn run_dir(dir: &Path, spec: &SweepSpec, shard: Option<Shard>) -> Vec<SampleRecord> {
        std::fs::create_dir_all(dir).unwrap();
        let mut plan = spec.plan();
        plan.shard = shard;
        let super::super::RealizerConfig::Trivial(t) = &plan.realizer else {
            panic!("merge tests run the trivial realizer");
        };
        let recs = run_in_process(t, &plan.jobs(), 2);
        plan.store(dir).unwrap();
        write_atomic(&dir.join(files::SCENARIO), spec.to_toml().as_bytes()).unwrap();
        write_atomic(&dir.join(files::JOURNAL), &journal_image(&recs)).unwrap();
        output::write_all(dir, &plan, &recs, &OutputSettings::default()).unwrap();
        recs
    }

    fn shard_dirs(root: &Path, spec: &SweepSpec, count: u32) -> Vec<PathBuf> {
        (0..count)
            .map(|index| {
                let d = root.join(format!("shard-{index}"));
                run_dir(&d, spec, Some(Shard { index, count }));
                d
            })
            .collect()
    }

    const OUTPUTS: [&str; 6] = [
        files::FIELDS_CSV,
        files::FIELDS_JSON,
        files::MARGINALS_CSV,
        files::PROFILES_CSV,
        files::PLAN,
        files::SCENARIO,
    ];

    #[test]
    fn merged_outputs_are_byte_identical_to_a_single_machine_sweep() {
        let (_dir, root) = scratch("identical");
        // A failing seed exercises the failed-twice records too.
        let spec = spec(vec![3]);
        run_dir(&root.join("local"), &spec, None);
        for count in [1u32, 2, 3, 7] {
            let dirs = shard_dirs(&root.join(format!("n{count}")), &spec, count);
            let out = root.join(format!("merged-{count}"));
            let report = merge(&dirs, &out, &MergeSettings::default()).unwrap();
            assert!(report.is_exact());
            assert_eq!(report.covered_once, 45);
            assert_eq!(report.failed, 9);
            for f in OUTPUTS {
                let a = std::fs::read(root.join("local").join(f)).unwrap();
                let b = std::fs::read(out.join(f)).unwrap();
                assert!(a == b, "{f} differs for {count} shards");
            }
            // The merged journal holds one settled record per job.
            let j = journal::read::<SampleRecord>(&out.join(files::JOURNAL)).unwrap();
            assert_eq!(j.records.len(), 45);
        }
    }

    #[test]
    fn shard_fields_cover_every_grid_point_with_a_share_of_its_seeds() {
        let (_dir, root) = scratch("shares");
        let dirs = shard_dirs(&root, &spec(vec![]), 2);
        let mut total = 0;
        for d in &dirs {
            let text = std::fs::read_to_string(d.join(files::FIELDS_CSV)).unwrap();
            for line in text.lines().skip(1) {
                let n: usize = line.split(',').nth(3).unwrap().parse().unwrap();
                assert!(n == 2 || n == 3, "{line}");
                total += n;
            }
        }
        assert_eq!(total, 45);
    }

    #[test]
    fn a_missing_shard_is_reported_by_its_number_and_nothing_is_written() {
        let (_dir, root) = scratch("missing");
        let dirs = shard_dirs(&root, &spec(vec![]), 3);
        let out = root.join("merged");
        let given = [dirs[0].clone(), dirs[2].clone()];
        let e = merge(&given, &out, &MergeSettings::default()).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, MergeError::Coverage(_)), "{msg}");
        assert!(msg.contains("shard 2/3: 15 job(s) missing"), "{msg}");
        assert!(msg.contains("no directory of this shard"), "{msg}");
        assert!(!out.join(files::FIELDS_CSV).exists());
        // With --allow-partial the fields hold the 30 covered jobs.
        let settings = MergeSettings {
            allow_partial: true,
            ..MergeSettings::default()
        };
        let report = merge(&given, &out, &settings).unwrap();
        assert_eq!((report.covered_once, report.total_jobs), (30, 45));
        let text = std::fs::read_to_string(out.join(files::FIELDS_CSV)).unwrap();
        let n: usize = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(3).unwrap().parse::<usize>().unwrap())
            .sum();
        assert_eq!(n, 30);
    }

    #[test]
    fn an_unfinished_shard_reports_its_missing_jobs() {
        let (_dir, root) = scratch("unfinished");
        let spec = spec(vec![]);
        let dirs = shard_dirs(&root, &spec, 2);
        // Shard 2/2 lost its last two records (e.g. killed before they were written).
        let j = journal::read::<SampleRecord>(&dirs[1].join(files::JOURNAL)).unwrap();
        let kept = &j.records[..j.records.len() - 2];
        write_atomic(&dirs[1].join(files::JOURNAL), &journal_image(kept)).unwrap();
        let (report, _) = cover(
            &full_plan(&[ShardDir::read(&dirs[0]).unwrap()]).unwrap(),
            &dirs
                .iter()
                .map(|d| ShardDir::read(d).unwrap())
                .collect::<Vec<_>>(),
        );
        assert_eq!(report.missing.len(), 1);
        let m = &report.missing[0];
        assert_eq!((m.shard.as_str(), m.given, m.jobs.len()), ("2/2", true, 2));
        assert!(
            m.jobs
                .iter()
                .all(|&(g, k)| shard::owner(g, k, 2) == 1 && g == 8)
        );
    }

    #[test]
    fn overlapping_shards_are_reported_as_duplicates() {
        let (_dir, root) = scratch("dup");
        let spec = spec(vec![]);
        let mut dirs = shard_dirs(&root, &spec, 2);
        // An unsharded run of the same sweep overlaps both shards.
        let whole = root.join("whole");
        run_dir(&whole, &spec, None);
        dirs.push(whole.clone());
        let e = merge(&dirs, &root.join("merged"), &MergeSettings::default()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("45 job(s) settled by more than one"), "{msg}");
        assert!(msg.contains(&whole.display().to_string()), "{msg}");
    }

    #[test]
    fn shards_of_different_scenarios_or_extents_are_refused() {
        let (_dir, root) = scratch("mismatch");
        let a = root.join("a");
        run_dir(&a, &spec(vec![]), Some(Shard { index: 0, count: 2 }));
        let b = root.join("b");
        run_dir(&b, &spec(vec![1]), Some(Shard { index: 1, count: 2 }));
        let e = merge(
            &[a.clone(), b.clone()],
            &root.join("m"),
            &MergeSettings::default(),
        )
        .unwrap_err();
        assert!(matches!(e, MergeError::ScenarioMismatch { .. }), "{e}");
        let c = root.join("c");
        let mut more = spec(vec![]);
        more.seeds = 6;
        run_dir(&c, &more, Some(Shard { index: 1, count: 2 }));
        let e = merge(&[a.clone(), c], &root.join("m"), &MergeSettings::default()).unwrap_err();
        assert!(
            matches!(e, MergeError::PlanMismatch { field: "seeds", .. }),
            "{e}"
        );
        let e = merge(std::slice::from_ref(&a), &a, &MergeSettings::default()).unwrap_err();
        assert!(matches!(e, MergeError::OutIsShard { .. }), "{e}");
    }
}
