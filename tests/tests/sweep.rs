//! End-to-end tests of the sweep runner: the real `wheelwear` and `wheelwear-worker`
//! binaries, real worker processes and real iceoryx2 services, on the tiny scenario of
//! `tests/scenarios/tiny.toml` (why it is small: see the file).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use wheelwear::journal;
use wheelwear::protocol::SampleRecord;
use wheelwear::sweep::{RealizerConfig, SweepSpec, files, run_in_process};
use wheelwear_e2e::{
    assert_outputs_equal_in_process, bin_path, children_of, journal_records, multiplicity, read,
    run_wheelwear, scratch_dir, sigkill,
};

fn tiny() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/tiny.toml")
}

/// A copy of the tiny scenario with another per-job compute time, µs.
fn tiny_with_spin(dir: &Path, spin_us: u64) -> PathBuf {
    let mut spec = SweepSpec::read(&tiny()).unwrap();
    let RealizerConfig::Trivial(t) = &mut spec.realizer else {
        panic!("tiny.toml uses the trivial realizer")
    };
    t.spin_us = spin_us;
    let path = dir.join(format!("tiny-{spin_us}.toml"));
    std::fs::write(&path, spec.to_toml()).unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn start_sweep(scenario: &Path, out: &Path, workers: usize) -> Child {
    start_sweep_with(scenario, out, workers, &[])
}

fn start_sweep_with(scenario: &Path, out: &Path, workers: usize, extra: &[&str]) -> Child {
    Command::new(bin_path("wheelwear"))
        .args([
            "sweep",
            s(scenario),
            "--out",
            s(out),
            "--quiet",
            "--workers",
            &workers.to_string(),
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn wheelwear sweep")
}

fn wait_for_records(dir: &Path, n: usize) {
    wheelwear_e2e::wait_for_records(dir, n, Duration::from_secs(60));
}

fn wait_ok(child: Child) -> String {
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "sweep failed: {stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned() + &stderr
}

#[test]
fn tiny_sweep_with_two_workers_equals_in_process_aggregation() {
    let dir = scratch_dir("sweep-in-process");
    let (ok, stdout, stderr) =
        run_wheelwear(&["sweep", s(&tiny()), "--out", s(&dir), "--workers", "2"]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("sweep complete: 36 jobs"), "{stdout}");

    let plan = SweepSpec::read(&tiny()).unwrap().plan();
    let RealizerConfig::Trivial(realizer) = &plan.realizer else {
        panic!("tiny.toml uses the trivial realizer")
    };
    let local = run_in_process(realizer, &plan.jobs(), 2);
    assert_outputs_equal_in_process(&dir, &plan, &local);
    let fields: serde_json::Value = serde_json::from_str(&read(&dir, files::FIELDS_JSON)).unwrap();
    assert_eq!(fields.as_array().unwrap().len(), 9);
    assert!(dir.join(files::SCENARIO).exists() && dir.join(files::LOG).exists());

    let (ok, status, _) = run_wheelwear(&["status", s(&dir), "--json"]);
    assert!(ok);
    let st: serde_json::Value = serde_json::from_str(&status).unwrap();
    assert_eq!(
        (st["done"].as_u64(), st["pending"].as_u64()),
        (Some(36), Some(0))
    );
    assert!(st["coordinator_pid"].is_null());
}

#[test]
fn sigkilled_worker_loses_only_its_job_and_no_sample_is_doubled() {
    let dir = scratch_dir("sweep-kill-worker");
    let scenario = tiny_with_spin(&dir, 60_000);
    let out = dir.join("run");
    let child = start_sweep(&scenario, &out, 2);
    wait_for_records(&out, 4);
    let workers = children_of(child.id());
    assert!(!workers.is_empty(), "no worker processes found");
    sigkill(workers[0]);
    let log = wait_ok(child);
    let records = journal_records(&out);
    let m = multiplicity(&records);
    assert_eq!(m.len(), 36, "every job has a sample: {log}");
    assert!(
        m.values().all(|&n| n == 1),
        "a sample was journaled twice: {m:?}"
    );
    let sweep_log = read(&out, files::LOG);
    assert!(sweep_log.contains("worker lost"), "{sweep_log}");
    assert!(sweep_log.contains("starting a replacement"), "{sweep_log}");
}

/// A worker that hangs (SIGSTOP: its process and iceoryx2 node stay alive, it just
/// never answers) keeps its job only until the lease times out; then the job goes to
/// another worker and the sweep completes with every sample once.
#[test]
fn hung_worker_job_is_reissued_after_the_lease_timeout() {
    let dir = scratch_dir("sweep-hung-worker");
    let scenario = tiny_with_spin(&dir, 100_000);
    let out = dir.join("run");
    // 0.02 min = 1.2 s, far above the 0.1 s jobs, far below the test's patience.
    let child = start_sweep_with(&scenario, &out, 2, &["--lease-timeout-min", "0.02"]);
    wait_for_records(&out, 2);
    let workers = children_of(child.id());
    assert!(!workers.is_empty(), "no worker processes found");
    let stopped = workers[0];
    let ok = Command::new("kill")
        .args(["-STOP", &stopped.to_string()])
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "kill -STOP {stopped}");
    let log = wait_ok(child);
    // The coordinator kills the workers it spawned when it ends; make sure of it.
    let _ = Command::new("kill")
        .args(["-KILL", &stopped.to_string()])
        .stderr(Stdio::null())
        .status();
    let m = multiplicity(&journal_records(&out));
    assert_eq!(m.len(), 36, "every job has a sample: {log}");
    assert!(m.values().all(|&n| n == 1), "a sample was doubled: {m:?}");
    let sweep_log = read(&out, files::LOG);
    assert!(sweep_log.contains("lease expired"), "{sweep_log}");
}

#[test]
fn sigkilled_coordinator_resumes_to_byte_identical_fields() {
    let dir = scratch_dir("sweep-kill-coordinator");
    let scenario = tiny_with_spin(&dir, 40_000);
    let reference = dir.join("reference");
    wait_ok(start_sweep(&scenario, &reference, 2));

    let out = dir.join("killed");
    let child = start_sweep(&scenario, &out, 2);
    wait_for_records(&out, 2);
    let spawned = children_of(child.id());
    // A hand-started worker too: it must notice the coordinator's death by itself.
    let mut by_hand = Command::new(bin_path("wheelwear-worker"))
        .args(["--sweep", s(&out)])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_records(&out, 6);
    sigkill(child.id());
    let _ = child.wait_with_output();
    let deadline = Instant::now() + Duration::from_secs(10);
    while by_hand.try_wait().unwrap().is_none() {
        assert!(
            Instant::now() < deadline,
            "hand-started worker outlived its coordinator"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Spawned workers die with their parent (PR_SET_PDEATHSIG).
    while spawned
        .iter()
        .any(|&p| wheelwear::sweep::lock::pid_alive(p))
    {
        assert!(
            Instant::now() < deadline,
            "spawned workers outlived their coordinator"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let before = journal_records(&out).len();
    assert!(
        before < 36,
        "the sweep was not interrupted ({before} records)"
    );
    // The lock of the dead coordinator is stale: status says it is not running.
    let (_, status, _) = run_wheelwear(&["status", s(&out)]);
    assert!(status.contains("not running"), "{status}");
    // What is left is estimated from the journaled compute times, coordinator or not.
    let (_, status, _) = run_wheelwear(&["status", s(&out), "--json"]);
    let st: serde_json::Value = serde_json::from_str(&status).unwrap();
    let (mean, left) = (
        st["mean_compute_s"].as_f64().unwrap_or(0.0),
        st["remaining_core_s"].as_f64().unwrap_or(0.0),
    );
    let pending = st["pending"].as_f64().unwrap_or(0.0);
    assert!(mean > 0.0 && pending > 0.0, "{status}");
    assert!(
        (left - mean * pending).abs() < 1e-9 * left.max(1.0),
        "{status}"
    );

    let (ok, stdout, stderr) = run_wheelwear(&["resume", s(&out), "--workers", "2"]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("sweep complete"), "{stdout}");
    assert_eq!(
        read(&out, files::FIELDS_CSV),
        read(&reference, files::FIELDS_CSV)
    );
    assert_eq!(journal_records(&out).len(), 36);
}

#[test]
fn torn_journal_tail_is_discarded_and_its_job_redone() {
    let dir = scratch_dir("sweep-torn-journal");
    let scenario = tiny_with_spin(&dir, 0);
    let out = dir.join("run");
    wait_ok(start_sweep(&scenario, &out, 2));
    let fields = read(&out, files::FIELDS_CSV);
    let journal_path = out.join(files::JOURNAL);
    let len = std::fs::metadata(&journal_path).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&journal_path)
        .unwrap()
        .set_len(len - 5)
        .unwrap();

    let (_, status, _) = run_wheelwear(&["status", s(&out)]);
    assert!(
        status.contains("35 done") && status.contains("torn"),
        "{status}"
    );
    let (ok, stdout, stderr) = run_wheelwear(&["resume", s(&out), "--workers", "1"]);
    assert!(ok, "{stderr}");
    assert!(stderr.contains("torn"), "{stderr}");
    assert!(stdout.contains("(1 run now"), "{stdout}");
    let c = journal::read::<SampleRecord>(&journal_path).unwrap();
    assert_eq!((c.records.len(), c.torn_bytes), (36, 0));
    assert_eq!(read(&out, files::FIELDS_CSV), fields);
}

#[test]
fn extra_worker_started_mid_sweep_receives_jobs() {
    let dir = scratch_dir("sweep-extra-worker");
    let scenario = tiny_with_spin(&dir, 50_000);
    let out = dir.join("run");
    let child = start_sweep(&scenario, &out, 1);
    wait_for_records(&out, 2);

    // A second coordinator on the same directory is refused while the first runs.
    let (ok, _, stderr) =
        run_wheelwear(&["sweep", s(&scenario), "--out", s(&out), "--workers", "1"]);
    assert!(!ok && stderr.contains("already running"), "{stderr}");

    let extra = Command::new(bin_path("wheelwear-worker"))
        .args(["--sweep", s(&out)])
        .env("RUST_LOG", "info")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_ok(child);
    let out_extra = extra.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&out_extra.stderr);
    assert!(out_extra.status.success(), "{log}");
    let jobs_done: u64 = log
        .split("jobs_done=")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no job count in the worker's log: {log}"));
    assert!(jobs_done > 0, "{log}");
    assert_eq!(multiplicity(&journal_records(&out)).len(), 36);
}

#[test]
fn extending_four_to_eight_seeds_runs_only_the_new_jobs() {
    let dir = scratch_dir("sweep-extend");
    let scenario = tiny_with_spin(&dir, 0);
    let out = dir.join("run");
    let (ok, stdout, stderr) =
        run_wheelwear(&["sweep", s(&scenario), "--out", s(&out), "--workers", "2"]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("36 jobs (36 run now"), "{stdout}");
    let first = journal_records(&out);

    let (ok, stdout, stderr) = run_wheelwear(&[
        "sweep",
        s(&scenario),
        "--out",
        s(&out),
        "--workers",
        "2",
        "--seeds",
        "8",
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("72 jobs (36 run now"), "{stdout}");
    let all = journal_records(&out);
    assert_eq!(all.len(), 72);
    assert_eq!(
        &all[..36],
        &first[..],
        "the first 36 samples were kept as they were"
    );
    assert!(all[36..].iter().all(|r| r.seed >= 4), "only seeds 4..8 ran");

    // Another scenario on the same directory is refused, naming the reason.
    let other = tiny_with_spin(&dir, 1);
    let (ok, _, stderr) = run_wheelwear(&["sweep", s(&other), "--out", s(&out), "--workers", "1"]);
    assert!(!ok && stderr.contains("different scenario"), "{stderr}");
}

#[test]
fn failing_realization_is_retried_once_and_counted_as_failed() {
    let dir = scratch_dir("sweep-failures");
    let mut spec = SweepSpec::read(&tiny()).unwrap();
    let RealizerConfig::Trivial(t) = &mut spec.realizer else {
        panic!("tiny.toml uses the trivial realizer")
    };
    t.spin_us = 0;
    t.fail_seeds = vec![1];
    t.panic_seeds = vec![2];
    let scenario = dir.join("failing.toml");
    std::fs::write(&scenario, spec.to_toml()).unwrap();
    let out = dir.join("run");
    let (ok, stdout, stderr) =
        run_wheelwear(&["sweep", s(&scenario), "--out", s(&out), "--workers", "2"]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("36 jobs (54 run now, 18 failed)"),
        "{stdout}"
    );
    let fields = read(&out, files::FIELDS_CSV);
    for line in fields.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        assert_eq!(
            (c[3], c[4]),
            ("2", "2"),
            "n and failed per grid point: {line}"
        );
    }
    let records = journal_records(&out);
    let panicked = records.iter().find(|r| r.seed == 2).unwrap();
    assert!(panicked.outcome.as_ref().unwrap_err().contains("panicked"));
}
