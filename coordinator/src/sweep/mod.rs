//! `wheelwear sweep`, `resume`, `status` and `bench ipc`: the coordinator of a sweep.
//!
//! tokio (a current-thread runtime: spawned workers are tied to the spawning thread by
//! PR_SET_PDEATHSIG, and a single thread keeps that thread the process's main thread)
//! runs the orchestration — worker processes, signals, timers, the journal writer and
//! progress — while [`ipc`] owns every iceoryx2 port on a thread of its own. The
//! scheduling, journal and output logic lives in the library (`wheelwear::sweep`).

pub mod bench;
mod ipc;
mod status;

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use tokio::signal::unix::{SignalKind, signal};
use wheelwear::journal::{self, JournalWriter};
use wheelwear::protocol::{self, SampleRecord};
use wheelwear::scenario::Scenario;
use wheelwear::sweep::lock::LockFile;
use wheelwear::sweep::output::{self, OutputSettings};
use wheelwear::sweep::schedule::{ScheduleSettings, Scheduler};
use wheelwear::sweep::{self, SweepError, SweepPlan, SweepSpec, files, write_atomic};

use ipc::{FromIpc, ToIpc};

pub use status::{StatusArgs, run_status};

#[derive(Args)]
pub struct SweepArgs {
    /// Scenario: a scenario TOML file or the built-in `paper`; or a runner spec (a TOML
    /// file with a `[realizer]` table, or the built-in `trivial`) for benchmarks.
    #[arg(default_value = "paper")]
    pub scenario: String,
    /// Sweep directory (created; an existing sweep of the same scenario is extended).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
    /// Seeds per grid point (overrides the scenario).
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Grid points NX,NY (overrides the scenario).
    #[arg(long, value_parser = parse_grid)]
    pub grid: Option<(usize, usize)>,
    /// Run only shard I of N of the job list (I 1-based, e.g. 2/4), or `slurm` for the
    /// array task's shard (SLURM_ARRAY_TASK_ID, _COUNT, _MIN); merge with `wheelwear merge`.
    #[arg(long)]
    pub shard: Option<wheelwear::sweep::shard::Shard>,
}

#[derive(Args)]
pub struct ResumeArgs {
    /// Sweep directory of a stopped or crashed sweep.
    pub dir: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Args, Clone)]
pub struct RunArgs {
    /// Worker processes to spawn (default: available cores; 0: only hand-started ones).
    #[arg(long)]
    pub workers: Option<usize>,
    /// The `wheelwear-worker` binary (default: beside this one).
    #[arg(long)]
    pub worker_bin: Option<PathBuf>,
    /// No progress bar and no summary on the terminal.
    #[arg(long)]
    pub quiet: bool,
    /// A job leased this long without an answer is handed to another worker, minutes
    /// (default 360: far above any realization; it only catches a worker that hangs
    /// while iceoryx2 still sees it alive — a dead one is noticed within a second).
    #[arg(long, default_value_t = 360.0, value_parser = parse_minutes)]
    pub lease_timeout_min: f64,
}

fn parse_minutes(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|m| m.is_finite() && *m > 0.0 && *m < 1.0e6)
        .ok_or_else(|| format!("`{s}` is not a positive number of minutes"))
}

fn parse_grid(s: &str) -> Result<(usize, usize), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("--grid `{s}`: expected NX,NY"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<usize>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("--grid `{s}`: `{v}` is not a positive integer"))
    };
    Ok((p(a)?, p(b)?))
}

/// The log file of a command, if it has one (the sweep directory's `sweep.log`).
pub fn log_file(dir: &Path) -> Option<PathBuf> {
    std::fs::create_dir_all(dir).ok()?;
    Some(dir.join(files::LOG))
}

/// What a run of the coordinator achieved.
pub struct RunReport {
    pub complete: bool,
    pub total: usize,
    pub settled: usize,
    pub failed: usize,
    pub new_records: usize,
    pub wall: Duration,
    /// Per settled job: dispatch → record durable, minus the worker's compute time, s.
    pub overhead_s: Vec<f64>,
}

/// Whether `arg` names a runner spec rather than a physics scenario.
pub(crate) fn is_runner_spec(arg: &str) -> bool {
    if arg == "trivial" {
        return true;
    }
    std::fs::read_to_string(arg)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key("realizer"))
}

/// The plan and the `scenario.toml` text of a sweep request, overrides applied.
fn plan_of(args: &SweepArgs) -> anyhow::Result<(SweepPlan, String)> {
    if args.seeds == Some(0) {
        bail!("--seeds 0: at least one seed is needed");
    }
    if is_runner_spec(&args.scenario) {
        let mut spec = SweepSpec::from_arg(&args.scenario)?;
        if let Some(k) = args.seeds {
            spec.seeds = k;
        }
        if let Some((nx, ny)) = args.grid {
            spec.s_x.n = nx;
            spec.s_y.n = ny;
        }
        return Ok((spec.plan(), spec.to_toml()));
    }
    let mut scenario = Scenario::from_name_or_path(&args.scenario)?;
    if let Some(k) = args.seeds {
        scenario.sweep.seeds = k as usize;
    }
    if let Some((nx, ny)) = args.grid {
        scenario.sweep.grid = [nx, ny];
    }
    scenario.check()?;
    Ok((
        sweep::plan_from_scenario(&scenario)?,
        scenario.to_toml_string()?,
    ))
}

pub fn run_sweep(args: SweepArgs) -> anyhow::Result<()> {
    let (plan, scenario_toml) = plan_of(&args)?;
    let dir = args.out;
    std::fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
    let _lock = LockFile::acquire(&dir.join(files::LOCK))?;
    let mut plan = plan;
    plan.shard = args.shard;
    if dir.join(files::PLAN).exists() {
        let stored = SweepPlan::load(&dir)?;
        wheelwear::sweep::shard::check_stored(&dir, stored.shard, plan.shard)?;
        if stored.scenario_hash != plan.scenario_hash {
            return Err(SweepError::ScenarioMismatch {
                dir: dir.clone(),
                stored: stored.scenario_hash,
                given: plan.scenario_hash,
            }
            .into());
        }
    }
    plan.store(&dir)?;
    write_atomic(&dir.join(files::SCENARIO), scenario_toml.as_bytes())?;
    let report = run_plan(&dir, &plan, &args.run)?;
    finish(&dir, &report, args.run.quiet)
}

pub fn run_resume(args: ResumeArgs) -> anyhow::Result<()> {
    let dir = args.dir;
    if !dir.join(files::PLAN).exists() {
        bail!("{} holds no sweep (no {})", dir.display(), files::PLAN);
    }
    let _lock = LockFile::acquire(&dir.join(files::LOCK))?;
    let plan = SweepPlan::load(&dir)?;
    let report = run_plan(&dir, &plan, &args.run)?;
    finish(&dir, &report, args.run.quiet)
}

fn finish(dir: &Path, report: &RunReport, quiet: bool) -> anyhow::Result<()> {
    if !report.complete {
        bail!(
            "sweep stopped with {} of {} jobs done; continue it with `wheelwear resume {}`",
            report.settled,
            report.total,
            dir.display()
        );
    }
    if !quiet {
        println!(
            "sweep complete: {} jobs ({} run now, {} failed); fields in {}",
            report.total,
            report.new_records,
            report.failed,
            dir.join(files::FIELDS_CSV).display()
        );
    }
    // The figures are a view of the fields: a failure to draw them must not fail a
    // finished sweep, whose samples and fields are already on disk.
    match wheelwear::report::sweep::write_sweep_report(dir) {
        Ok(files) if !quiet => println!("report: {}", files.index_html.display()),
        Ok(_) => {}
        Err(e) => tracing::warn!("report not written: {e}"),
    }
    Ok(())
}

/// Recovers the journal, runs the plan's missing jobs and writes the outputs.
pub fn run_plan(dir: &Path, plan: &SweepPlan, run: &RunArgs) -> anyhow::Result<RunReport> {
    // Fail here, once, rather than in every worker.
    sweep::realizer_for(dir)?;
    let journal_path = dir.join(files::JOURNAL);
    let recovered = journal::recover::<SampleRecord>(&journal_path)?;
    if recovered.torn_bytes > 0 {
        tracing::warn!(
            bytes = recovered.torn_bytes,
            "discarded a torn last record of {}; its job is redone",
            journal_path.display()
        );
        if !run.quiet {
            eprintln!(
                "note: discarded a torn last journal record ({} bytes); its job is redone",
                recovered.torn_bytes
            );
        }
    }
    let workers = run.workers.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let worker_bin = match &run.worker_bin {
        Some(p) => p.clone(),
        None => std::env::current_exe()
            .context("locate the wheelwear binary")?
            .with_file_name("wheelwear-worker"),
    };
    if workers > 0 && !worker_bin.exists() {
        bail!(
            "worker binary {} not found (use --worker-bin)",
            worker_bin.display()
        );
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("start the tokio runtime")?;
    let opts = Orchestration {
        dir: dir.to_path_buf(),
        plan: plan.clone(),
        workers,
        worker_bin,
        quiet: run.quiet,
        lease_timeout: Duration::from_secs_f64(run.lease_timeout_min * 60.0),
    };
    let (report, records) = rt.block_on(orchestrate(opts, recovered.records))?;
    output::write_all(dir, plan, &records, &OutputSettings::default())?;
    Ok(report)
}

struct Orchestration {
    dir: PathBuf,
    plan: SweepPlan,
    workers: usize,
    worker_bin: PathBuf,
    quiet: bool,
    lease_timeout: Duration,
}

#[derive(serde::Serialize)]
struct Progress {
    pid: u32,
    total: usize,
    settled: usize,
    failed: usize,
    workers_alive: usize,
    rate_jobs_per_s: f64,
    updated_unix_s: u64,
}

fn spawn_worker(
    o: &Orchestration,
    exits: &tokio::sync::mpsc::UnboundedSender<(u32, bool)>,
) -> anyhow::Result<()> {
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(o.dir.join("workers.log"))
        .context("open workers.log")?;
    let mut child = tokio::process::Command::new(&o.worker_bin)
        .arg("--sweep")
        .arg(&o.dir)
        .arg("--parent-pid")
        .arg(std::process::id().to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(log))
        // Own process group: a terminal's Ctrl-C reaches only the coordinator, which
        // then lets the running jobs finish.
        .process_group(0)
        .kill_on_drop(true)
        .spawn()
        .with_context(|| format!("spawn {}", o.worker_bin.display()))?;
    let pid = child.id().unwrap_or(0);
    let exits = exits.clone();
    tokio::spawn(async move {
        let status = child.wait().await;
        tracing::info!(pid, ?status, "worker process exited");
        // Exit status 0: the worker was told the sweep is over (or saw the coordinator
        // go); anything else (a signal, an error) is a loss to replace.
        let _ = exits.send((pid, status.map(|s| s.success()).unwrap_or(false)));
    });
    Ok(())
}

async fn orchestrate(
    o: Orchestration,
    mut records: Vec<SampleRecord>,
) -> anyhow::Result<(RunReport, Vec<SampleRecord>)> {
    let start = Instant::now();
    let (pending, already) = output::pending_jobs(&o.plan, &records);
    let total = pending.len() + already;
    let mut report = RunReport {
        complete: pending.is_empty(),
        total,
        settled: already,
        failed: 0,
        new_records: 0,
        wall: Duration::ZERO,
        overhead_s: Vec::new(),
    };
    if pending.is_empty() {
        return Ok((report, records));
    }
    tracing::info!(
        total,
        pending = pending.len(),
        workers = o.workers,
        "sweep starts in {}",
        o.dir.display()
    );
    let sched = Scheduler::new(
        pending,
        already,
        ScheduleSettings {
            lease_timeout: o.lease_timeout,
        },
    );
    let (cmd_tx, cmd_rx) = std::sync::mpsc::channel();
    let (ev_tx, mut ev_rx) = tokio::sync::mpsc::unbounded_channel();
    let key = protocol::sweep_key(&o.dir);
    let ipc_thread = std::thread::Builder::new()
        .name("iceoryx2".into())
        .spawn(move || ipc::run(key, sched, cmd_rx, ev_tx))
        .context("start the IPC thread")?;
    match ev_rx.recv().await {
        Some(FromIpc::Ready) => {}
        Some(FromIpc::Fatal(msg)) => bail!("{msg}"),
        other => bail!("IPC thread failed to start ({other:?})"),
    }

    let mut journal = JournalWriter::open(&o.dir.join(files::JOURNAL))?;
    let mut settled = output::settled_keys(&records);
    let (exit_tx, mut exit_rx) = tokio::sync::mpsc::unbounded_channel();
    for _ in 0..o.workers {
        spawn_worker(&o, &exit_tx)?;
    }
    let mut children = o.workers;
    // Crash-looping workers must not spawn forever.
    let mut replacements_left = 2 * o.workers + 2;

    let mut sigint = signal(SignalKind::interrupt()).context("install SIGINT handler")?;
    let mut sigterm = signal(SignalKind::terminate()).context("install SIGTERM handler")?;
    let bar = if o.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(total as u64);
        b.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} jobs  {per_sec}  ETA {eta}  {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    bar.set_position(already as u64);
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    let mut alive = 0usize;
    let mut stopping = 0u8;
    let mut durable_since_start = 0usize;
    let mut finished = None;
    let mut latencies: Vec<(Instant, f64)> = Vec::new();

    while finished.is_none() {
        tokio::select! {
            ev = ev_rx.recv() => {
                let Some(first) = ev else { bail!("the IPC thread ended unexpectedly") };
                let mut batch = vec![first];
                while let Ok(e) = ev_rx.try_recv() {
                    batch.push(e);
                }
                let mut wrote = false;
                for ev in batch {
                    match ev {
                        FromIpc::Record { record, final_, dispatched } => {
                            let key = record.key();
                            if settled.contains(&key) {
                                continue;
                            }
                            journal.append(&record)?;
                            wrote = true;
                            if final_ {
                                settled.insert(key);
                                report.settled += 1;
                                durable_since_start += 1;
                                if record.outcome.is_err() {
                                    report.failed += 1;
                                }
                                latencies.push((dispatched, record.compute_s));
                            }
                            report.new_records += 1;
                            records.push(record);
                        }
                        FromIpc::WorkerJoined { tag, alive: n } => {
                            alive = n;
                            tracing::info!(tag, alive, "worker joined");
                        }
                        FromIpc::WorkerLost { tag, requeued, alive: n } => {
                            alive = n;
                            tracing::warn!(tag, requeued, alive, "worker lost; its jobs are re-issued");
                        }
                        FromIpc::Finished { complete, abandoned } => {
                            finished = Some(complete);
                            if abandoned > 0 {
                                tracing::warn!(abandoned, "running jobs abandoned; resume redoes them");
                            }
                        }
                        FromIpc::Fatal(msg) => bail!("{msg}"),
                        FromIpc::Ready => {}
                    }
                }
                if wrote {
                    // Group commit: one fsync for every record of the batch; only now
                    // do they count as done.
                    journal.sync()?;
                    let now = Instant::now();
                    for (d, c) in latencies.drain(..) {
                        report.overhead_s.push((now - d).as_secs_f64() - c);
                    }
                    bar.set_position(report.settled as u64);
                }
            }
            Some((pid, clean)) = exit_rx.recv() => {
                children -= 1;
                if !clean && stopping == 0 && finished.is_none() {
                    if replacements_left > 0 {
                        replacements_left -= 1;
                        tracing::warn!(pid, "worker process ended early; starting a replacement");
                        spawn_worker(&o, &exit_tx)?;
                        children += 1;
                    } else if children == 0 && alive == 0 {
                        let _ = cmd_tx.send(ToIpc::Abandon);
                        bail!("worker processes keep failing; see {}", o.dir.join("workers.log").display());
                    }
                }
            }
            _ = sigint.recv() => stopping = on_signal(stopping, &cmd_tx, &bar),
            _ = sigterm.recv() => stopping = on_signal(stopping, &cmd_tx, &bar),
            _ = tick.tick() => {
                let secs = start.elapsed().as_secs_f64();
                let rate = if secs > 0.0 { durable_since_start as f64 / secs } else { 0.0 };
                bar.set_message(format!("{alive} workers"));
                let p = Progress {
                    pid: std::process::id(),
                    total,
                    settled: report.settled,
                    failed: report.failed,
                    workers_alive: alive,
                    rate_jobs_per_s: rate,
                    updated_unix_s: std::time::SystemTime::now()
                        .duration_since(std::time::UNIX_EPOCH)
                        .map(|d| d.as_secs())
                        .unwrap_or(0),
                };
                let _ = write_atomic(&o.dir.join(files::PROGRESS), serde_json::to_string(&p).unwrap_or_default().as_bytes());
            }
        }
    }
    bar.finish_and_clear();
    let _ = ipc_thread.join();
    // Workers got their shutdown request; give them a moment, then kill_on_drop.
    let deadline = tokio::time::Instant::now() + Duration::from_secs(2);
    while children > 0 {
        match tokio::time::timeout_at(deadline, exit_rx.recv()).await {
            Ok(Some(_)) => children -= 1,
            _ => break,
        }
    }
    let _ = std::fs::remove_file(o.dir.join(files::PROGRESS));
    report.complete = finished == Some(true) && report.settled == total;
    report.wall = start.elapsed();
    tracing::info!(
        settled = report.settled,
        total,
        complete = report.complete,
        "sweep ends"
    );
    Ok((report, records))
}

fn on_signal(stopping: u8, cmd: &std::sync::mpsc::Sender<ToIpc>, bar: &ProgressBar) -> u8 {
    if stopping == 0 {
        let _ = cmd.send(ToIpc::StopDispatch);
        bar.suspend(|| {
            eprintln!(
                "stopping: no new jobs; waiting for the running ones (signal again to abandon them)"
            )
        });
        tracing::warn!("stop requested: dispatch stopped");
    } else {
        let _ = cmd.send(ToIpc::Abandon);
        tracing::warn!("second stop request: abandoning running jobs");
    }
    stopping.saturating_add(1)
}
