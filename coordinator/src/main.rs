//! `wheelwear`: the command line. It parses arguments, calls the library and prints;
//! every computation lives in the `wheelwear` library crate.

mod inspect;
mod merge;
mod operation;
mod optimize;
mod scenario_cmd;
mod simulate;
mod sweep;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "wheelwear",
    version,
    about = "Railway wheel-profile wear under stochastic operation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect profiles, contact geometry, Hertz contact and curving of one section.
    Inspect {
        #[command(subcommand)]
        what: inspect::InspectCommand,
    },
    /// Sweep the guidance stiffness grid × seeds over worker processes.
    Sweep(sweep::SweepArgs),
    /// Continue a stopped or crashed sweep.
    Resume(sweep::ResumeArgs),
    /// Jobs done, failed and pending of a sweep, and whether it is running.
    Status(sweep::StatusArgs),
    /// Merge the shard directories of a sharded sweep into one sweep directory.
    Merge(merge::MergeArgs),
    /// Measure the sweep runner's performance figures.
    Bench {
        #[command(subcommand)]
        what: sweep::bench::BenchCommand,
    },
    /// Write the figures and index.html of a sweep directory (also done after `sweep`).
    Report {
        /// The sweep directory.
        dir: std::path::PathBuf,
    },
    /// Simulate the semi-Markov operation process on the scenario's network.
    Operation(operation::OperationArgs),
    /// Show the built-in scenario or check a scenario file.
    Scenario {
        #[command(subcommand)]
        what: scenario_cmd::ScenarioCommand,
    },
    /// One wear-to-exhaustion run: on a line (`--line`) or a stochastic realization.
    Simulate(simulate::SimulateArgs),
    /// Maximise the expected mileage over the axle-box stiffnesses (eq 11, 22, 23) with
    /// the sweep runner, or the mileage on a line (`--line`).
    Optimize(Box<optimize::OptimizeArgs>),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing(match &cli.command {
        Command::Sweep(a) => sweep::log_file(&a.out),
        Command::Resume(a) => sweep::log_file(&a.dir),
        Command::Optimize(a) => a.out.as_deref().and_then(sweep::log_file),
        _ => None,
    });
    wheelwear::protocol::ipc::quiet_logging();
    let result = match cli.command {
        Command::Inspect { what } => inspect::run(what),
        Command::Sweep(args) => sweep::run_sweep(args),
        Command::Resume(args) => sweep::run_resume(args),
        Command::Status(args) => sweep::run_status(args),
        Command::Bench { what } => sweep::bench::run(what),
        Command::Report { dir } => wheelwear::report::sweep::write_sweep_report(&dir)
            .map(|f| println!("report: {}", f.index_html.display()))
            .map_err(anyhow::Error::from),
        Command::Operation(args) => operation::run(args),
        Command::Scenario { what } => scenario_cmd::run(what),
        Command::Simulate(args) => simulate::run(args),
        Command::Optimize(args) => optimize::run(*args),
        Command::Merge(args) => merge::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line, the whole cause chain, never a backtrace.
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Logs to stderr (level from `RUST_LOG`, default warn) and, for commands that have one,
/// to a log file at info level.
fn init_tracing(log_file: Option<std::path::PathBuf>) {
    use tracing_subscriber::prelude::*;
    use tracing_subscriber::{EnvFilter, fmt};
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("warn"));
    let stderr = fmt::layer()
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .with_filter(filter);
    let file = log_file
        .and_then(|p| {
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(p)
                .ok()
        })
        .map(|f| {
            fmt::layer()
                .with_ansi(false)
                .with_writer(std::sync::Mutex::new(f))
                .with_filter(EnvFilter::new("info"))
        });
    tracing_subscriber::registry()
        .with(stderr)
        .with(file)
        .init();
}
