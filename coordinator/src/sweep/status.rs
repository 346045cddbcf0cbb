//! `wheelwear status DIR [--json]`: what a sweep directory holds and whether a
//! coordinator is working on it. Reads only; never touches the journal.

use std::path::PathBuf;

use anyhow::bail;
use clap::Args;
use serde::Serialize;
use wheelwear::journal;
use wheelwear::protocol::SampleRecord;
use wheelwear::sweep::lock;
use wheelwear::sweep::output::{self, is_final};
use wheelwear::sweep::{SweepPlan, files};

#[derive(Args)]
pub struct StatusArgs {
    /// Sweep directory.
    pub dir: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct PointStatus {
    grid_index: u32,
    s_x_n_per_m: f64,
    s_y_n_per_m: f64,
    samples: usize,
    failed: usize,
}

#[derive(Serialize)]
struct Status {
    dir: PathBuf,
    total: usize,
    done: usize,
    failed: usize,
    pending: usize,
    torn_journal_bytes: u64,
    coordinator_pid: Option<u32>,
    workers_alive: Option<usize>,
    rate_jobs_per_s: Option<f64>,
    /// Mean worker compute time of the journaled realizations, s (None before the
    /// first): with `pending` it tells what is left whether or not a coordinator runs.
    mean_compute_s: Option<f64>,
    /// Records in the journal (every attempt, failed ones included).
    journaled_records: usize,
    /// pending × mean_compute_s, core-seconds.
    remaining_core_s: Option<f64>,
    grid: Vec<PointStatus>,
}

pub fn run_status(args: StatusArgs) -> anyhow::Result<()> {
    let dir = args.dir;
    if !dir.join(files::PLAN).exists() {
        bail!("{} holds no sweep (no {})", dir.display(), files::PLAN);
    }
    let plan = SweepPlan::load(&dir)?;
    let contents = journal::read::<SampleRecord>(&dir.join(files::JOURNAL))?;
    let records = contents.records;
    let settled = output::settle(&plan, &records);
    let (pending, done) = output::pending_jobs(&plan, &records);
    let fields = output::fields(&plan, &records);
    let failed = settled
        .records
        .values()
        .filter(|r| r.outcome.is_err() && is_final(r))
        .count();
    let mean_compute_s = (!records.is_empty())
        .then(|| records.iter().map(|r| r.compute_s).sum::<f64>() / records.len() as f64);
    let coordinator_pid = lock::holder(&dir.join(files::LOCK));
    let progress: Option<serde_json::Value> = coordinator_pid
        .and_then(|_| std::fs::read_to_string(dir.join(files::PROGRESS)).ok())
        .and_then(|t| serde_json::from_str(&t).ok());
    let status = Status {
        dir: dir.clone(),
        total: pending.len() + done,
        done,
        failed,
        pending: pending.len(),
        torn_journal_bytes: contents.torn_bytes,
        coordinator_pid,
        workers_alive: progress
            .as_ref()
            .and_then(|p| p["workers_alive"].as_u64())
            .map(|n| n as usize),
        rate_jobs_per_s: progress
            .as_ref()
            .and_then(|p| p["rate_jobs_per_s"].as_f64()),
        mean_compute_s,
        journaled_records: records.len(),
        remaining_core_s: mean_compute_s.map(|c| c * pending.len() as f64),
        grid: fields
            .iter()
            .map(|f| PointStatus {
                grid_index: f.grid_index,
                s_x_n_per_m: f.s_x_n_per_m,
                s_y_n_per_m: f.s_y_n_per_m,
                samples: f.n,
                failed: f.failed,
            })
            .collect(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&status)?);
        return Ok(());
    }
    println!(
        "sweep {}: {} jobs: {} done ({} failed), {} pending",
        dir.display(),
        status.total,
        status.done,
        status.failed,
        status.pending
    );
    match status.coordinator_pid {
        Some(pid) => println!(
            "coordinator: running (PID {pid}), {} workers alive, {:.1} jobs/s",
            status.workers_alive.unwrap_or(0),
            status.rate_jobs_per_s.unwrap_or(0.0)
        ),
        None if status.pending > 0 => {
            println!(
                "coordinator: not running; continue with `wheelwear resume {}`",
                dir.display()
            )
        }
        None => println!("coordinator: not running; sweep complete"),
    }
    if let (Some(c), Some(left)) = (status.mean_compute_s, status.remaining_core_s) {
        println!(
            "compute: {c:.2} s per realization (mean of {} journaled); pending work ≈ {:.1} core-min",
            status.journaled_records,
            left / 60.0
        );
    }
    if status.torn_journal_bytes > 0 {
        println!(
            "journal: torn last record ({} bytes), discarded on resume",
            status.torn_journal_bytes
        );
    }
    println!("grid_index  s_x_n_per_m  s_y_n_per_m  samples  failed");
    for p in &status.grid {
        println!(
            "{:>10}  {:>11}  {:>11}  {:>7}  {:>6}",
            p.grid_index, p.s_x_n_per_m, p.s_y_n_per_m, p.samples, p.failed
        );
    }
    Ok(())
}
