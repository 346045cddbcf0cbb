//! Helpers for the end-to-end tests in `tests/`: they run the real binaries that
//! `cargo test --workspace` builds next to the test executables.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use wheelwear::journal;
use wheelwear::protocol::SampleRecord;
use wheelwear::sweep::output::{self, OutputSettings};
use wheelwear::sweep::{SweepPlan, files};

/// Path of a workspace binary (`wheelwear`, `wheelwear-worker`) built in the same
/// profile as the running test.
///
/// Test executables live in `target/<profile>/deps/`; the binaries one level up.
/// `cargo test` builds the binaries of a package only for that package's own tests, so
/// on a fresh checkout they may be missing: then they are built once, here, with the
/// same cargo and profile (cargo no longer holds the build lock while tests run).
pub fn bin_path(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let profile_dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("test executable lives in target/<profile>/deps");
    let path = profile_dir.join(name);
    build_binaries(profile_dir);
    assert!(
        path.exists(),
        "{} not built: run `cargo build --workspace` first",
        path.display()
    );
    path
}

/// Brings the binaries up to date once per test process. `cargo test` compiles other
/// packages' binaries only as unit-test harnesses, so after a library edit the
/// `target/<profile>/wheelwear*` executables would be stale and the e2e tests would run
/// old code (a no-op build when they are current takes well under a second).
fn build_binaries(profile_dir: &std::path::Path) {
    static BUILT: std::sync::Mutex<bool> = std::sync::Mutex::new(false);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if *built {
        return;
    }
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = std::process::Command::new(cargo);
    cmd.args(["build", "--workspace", "--bins"])
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        cmd.arg("--release");
    }
    if let Some(target) = profile_dir.parent() {
        cmd.env("CARGO_TARGET_DIR", target);
    }
    let status = cmd.status().expect("run cargo build for the binaries");
    assert!(status.success(), "cargo build of the binaries failed");
    *built = true;
}

/// A fresh scratch directory under the target dir (kept after the test for inspection).
pub fn scratch_dir(test_name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let root = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("test executable lives in target/<profile>/deps")
        .join("e2e-scratch")
        .join(test_name);
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).expect("create scratch dir");
    root
}

/// Runs `wheelwear` with the given arguments and returns (exit success, stdout, stderr).
pub fn run_wheelwear(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(bin_path("wheelwear"))
        .args(args)
        .output()
        .expect("spawn wheelwear");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Reads a file of a run directory, naming it when it is missing.
pub fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.join(file).display()))
}

/// The records of a sweep directory's journal (empty while it does not exist).
pub fn journal_records(dir: &Path) -> Vec<SampleRecord> {
    journal::read::<SampleRecord>(&dir.join(files::JOURNAL))
        .map(|c| c.records)
        .unwrap_or_default()
}

/// Waits until the journal of `dir` holds at least `n` records (the sweep is mid-way).
pub fn wait_for_records(dir: &Path, n: usize, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while journal_records(dir).len() < n {
        assert!(
            Instant::now() < deadline,
            "sweep made no progress in {}",
            dir.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Number of journal records per (grid point, seed).
pub fn multiplicity(records: &[SampleRecord]) -> HashMap<(u32, u64), usize> {
    let mut m = HashMap::new();
    for r in records {
        *m.entry((r.grid_index, r.seed)).or_insert(0) += 1;
    }
    m
}

/// Child processes of `pid` (the worker processes a coordinator spawned).
pub fn children_of(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

/// Sends SIGKILL to `pid`.
pub fn sigkill(pid: u32) {
    let ok = Command::new("kill")
        .args(["-KILL", &pid.to_string()])
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "kill -KILL {pid}");
}

/// The outputs a sweep wrote into `dir` equal those aggregated from `local`, the same
/// jobs run in-process: fields.csv, marginals.csv and profiles.csv, byte for byte.
pub fn assert_outputs_equal_in_process(dir: &Path, plan: &SweepPlan, local: &[SampleRecord]) {
    assert_eq!(
        read(dir, files::FIELDS_CSV),
        output::fields_csv(&output::fields(plan, local))
    );
    assert_eq!(
        read(dir, files::MARGINALS_CSV),
        output::marginals_csv(plan, local, &OutputSettings::default())
    );
    assert_eq!(
        read(dir, files::PROFILES_CSV),
        output::profiles_csv(plan, local)
    );
}
