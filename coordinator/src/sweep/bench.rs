//! `wheelwear bench ipc`: the runner's two performance figures, measured with the
//! trivial realizer (README, performance section):
//! 1. throughput of a sweep over iceoryx2 with N worker processes divided by the
//!    throughput of the same jobs run in-process on N threads (goal ≥ 0.97), wall clock
//!    of the whole command path (process start, journal with fsync, outputs) included;
//! 2. the coordinator's per-job overhead with a zero-compute job: from dispatch to the
//!    record being durable in the journal, minus the worker's compute time (goal ≤ 100 µs).

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};
use wheelwear::sweep::{self, RealizerConfig, SweepSpec, TrivialRealizer};

use super::{RunArgs, run_plan};

#[derive(Subcommand)]
pub enum BenchCommand {
    /// IPC throughput ratio and per-job overhead of the sweep runner.
    Ipc(IpcBenchArgs),
}

#[derive(Args)]
pub struct IpcBenchArgs {
    /// Jobs of the throughput comparison.
    #[arg(long, default_value_t = 400)]
    pub jobs: u64,
    /// Compute time per job of the throughput comparison, µs (busy-spin).
    #[arg(long, default_value_t = 10_000)]
    pub spin_us: u64,
    /// Workers (processes) and threads (in-process).
    #[arg(long, default_value_t = 2)]
    pub workers: usize,
    /// Zero-compute jobs of the overhead measurement.
    #[arg(long, default_value_t = 20_000)]
    pub overhead_jobs: u64,
    /// The `wheelwear-worker` binary (default: beside this one).
    #[arg(long)]
    pub worker_bin: Option<PathBuf>,
}

fn spec(jobs: u64, spin_us: u64) -> SweepSpec {
    let mut spec = SweepSpec::builtin("trivial").unwrap_or_else(|_| unreachable!("built-in"));
    spec.realizer = RealizerConfig::Trivial(TrivialRealizer {
        spin_us,
        ..TrivialRealizer::default()
    });
    spec.s_x.n = 10;
    spec.s_y.n = 1;
    spec.seeds = jobs.div_ceil(10).max(1);
    spec
}

/// A fresh sweep directory for one measurement, removed when it drops (each bench run
/// left two behind in the system's temporary directory).
fn scratch(name: &str) -> anyhow::Result<tempfile::TempDir> {
    Ok(tempfile::Builder::new()
        .prefix(&format!("wheelwear-bench-{name}-"))
        .tempdir()?)
}

pub fn run(cmd: BenchCommand) -> anyhow::Result<()> {
    let BenchCommand::Ipc(a) = cmd;
    let run = RunArgs {
        workers: Some(a.workers),
        worker_bin: a.worker_bin.clone(),
        quiet: true,
        lease_timeout_min: 360.0,
    };

    let plan = spec(a.jobs, a.spin_us).plan();
    let jobs = plan.jobs();
    let n = jobs.len() as f64;
    let RealizerConfig::Trivial(realizer) = &plan.realizer else {
        unreachable!("the bench plan uses the trivial realizer")
    };
    let t = Instant::now();
    let local = sweep::run_in_process(realizer, &jobs, a.workers);
    let in_process_s = t.elapsed().as_secs_f64();
    assert_eq!(local.len(), jobs.len());

    let scratch_dir = scratch("throughput")?;
    let dir = scratch_dir.path();
    plan.store(dir)?;
    let t = Instant::now();
    let report = run_plan(dir, &plan, &run)?;
    let ipc_s = t.elapsed().as_secs_f64();
    println!(
        "throughput: {} jobs of {} µs on {} workers: in-process {:.1} jobs/s ({:.3} s), iceoryx2 {:.1} jobs/s ({:.3} s), ratio {:.3} (goal ≥ 0.97)",
        jobs.len(),
        a.spin_us,
        a.workers,
        n / in_process_s,
        in_process_s,
        n / ipc_s,
        ipc_s,
        in_process_s / ipc_s
    );
    if !report.complete {
        anyhow::bail!("throughput sweep did not complete");
    }

    let plan = spec(a.overhead_jobs, 0).plan();
    let scratch_dir = scratch("overhead")?;
    let dir = scratch_dir.path();
    plan.store(dir)?;
    let run1 = RunArgs {
        workers: Some(1),
        ..run
    };
    let report = run_plan(dir, &plan, &run1)?;
    let mut o = report.overhead_s.clone();
    o.sort_by(f64::total_cmp);
    let mean = o.iter().sum::<f64>() / o.len().max(1) as f64;
    let pct = |q: f64| {
        o.get(((o.len() as f64 - 1.0) * q) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    println!(
        "per-job overhead: {} zero-compute jobs, 1 worker: dispatch→durable mean {:.1} µs, median {:.1} µs, p99 {:.1} µs; wall/job {:.1} µs (goal ≤ 100 µs)",
        o.len(),
        mean * 1e6,
        pct(0.5) * 1e6,
        pct(0.99) * 1e6,
        report.wall.as_secs_f64() / o.len().max(1) as f64 * 1e6
    );
    Ok(())
}
