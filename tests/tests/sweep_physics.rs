//! The sweep runner on the real physics: `wheelwear sweep` of the tiny physics scenario
//! (`tests/scenarios/tiny_physics.toml`, small on purpose: see the file) with two real
//! worker processes over iceoryx2, each running full wear-to-exhaustion realizations.
//! Its fields must equal the same jobs run in-process, bit for bit.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc::channel;
use std::time::{Duration, Instant};

use wheelwear::scenario::Scenario;
use wheelwear::sweep::physics::PhysicsRealizer;
use wheelwear::sweep::{files, plan_from_scenario, run_in_process};
use wheelwear_e2e::{
    assert_outputs_equal_in_process, bin_path, journal_records, multiplicity, read, run_wheelwear,
    scratch_dir, sigkill,
};

fn tiny_physics() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/tiny_physics.toml")
}

#[test]
fn physics_sweep_over_worker_processes_equals_in_process_realizations() {
    let dir = scratch_dir("sweep-physics");
    let path = tiny_physics();
    let p = path.to_str().unwrap();
    let (ok, stdout, stderr) =
        run_wheelwear(&["sweep", p, "--out", dir.to_str().unwrap(), "--workers", "2"]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("sweep complete: 4 jobs"), "{stdout}");
    // The report follows the sweep: index.html and the Eμ map exist and are non-empty.
    assert!(stdout.contains("report: "), "{stdout}");
    let index = read(&dir.join("report"), "index.html");
    assert!(index.contains("<html") && index.contains(".png"), "{index}");

    let scenario = Scenario::load(&path).unwrap();
    let plan = plan_from_scenario(&scenario).unwrap();
    let realizer = PhysicsRealizer::new(scenario).unwrap();
    let local = run_in_process(&realizer, &plan.jobs(), 2);
    assert!(
        local.iter().all(|r| r.outcome.is_ok()),
        "every realization of the tiny scenario succeeds: {:?}",
        local
            .iter()
            .filter_map(|r| r.outcome.as_ref().err())
            .collect::<Vec<_>>()
    );
    assert_outputs_equal_in_process(&dir, &plan, &local);

    // Fig. 8: seed 0 at the snapshot point carries the profiles after every wear step
    // (the physics realizer adds them); the report draws every k-th of them, m curves
    // and m − 1 radius decrements.
    let at = plan.snapshot_points[0];
    let seq = local
        .iter()
        .find(|r| r.seed == plan.first_seed && r.stiffness == at)
        .and_then(|r| r.outcome.as_ref().ok())
        .unwrap();
    let mut km: Vec<f64> = seq.snapshots.iter().map(|q| q.distance_km).collect();
    km.sort_by(f64::total_cmp);
    km.dedup();
    assert!(
        km.len() as u32 > seq.steps,
        "new profile + one per step: {km:?}"
    );
    let m = wheelwear::report::selected_steps(km.len(), 11).len();
    let fig8 = read(&dir.join("report"), "fig8_profiles.svg");
    let curves = fig8
        .split("<polyline")
        .skip(1)
        .filter(|e| {
            e.split("points=\"")
                .nth(1)
                .and_then(|p| p.split('"').next())
                .is_some_and(|p| p.split_whitespace().count() > 2)
        })
        .count();
    assert_eq!(curves, 2 * m - 1, "{m} profiles drawn");

    // The fields hold real mileages: two grid points, two samples each, every one a
    // finite distance inside the cap, governed by one of the four permitted dimensions.
    let fields: serde_json::Value = serde_json::from_str(&read(&dir, files::FIELDS_JSON)).unwrap();
    let points = fields.as_array().unwrap();
    assert_eq!(points.len(), 2);
    for r in &local {
        let s = r.outcome.as_ref().unwrap();
        assert!(
            s.exhausted,
            "a tight-curve shuttle wears out before the cap"
        );
        assert!(s.mu_km > 0.0 && s.mu_km < 60_000.0, "μ = {} km", s.mu_km);
        assert!(s.governing.is_some());
    }
}

/// The tiny scenario made slow enough that a job outlives the test's reaction to its
/// dispatch by a wide margin on a loaded machine: every load update afresh and both
/// travel directions run (≈ 0.5 s a realization here, against ≈ 0.06 s for the tiny
/// scenario itself, whose realizations a fixed wait could no longer catch).
fn slow_tiny_physics(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(tiny_physics()).unwrap();
    let marker = "[sweep]\n";
    assert!(
        text.contains(marker),
        "the tiny scenario has a [sweep] table"
    );
    let slow = text.replace(
        marker,
        "[sweep]\ncontinued_sample_m = 0.0\nmirror_reversed_runs = false\n",
    );
    let path = dir.join("slow_tiny_physics.toml");
    std::fs::write(&path, slow).unwrap();
    path
}

/// The pid of the worker that a coordinator's `job dispatched` line (logged at debug
/// level) names; worker tags are `<pid>-<nonce>`.
fn dispatched_to(line: &str) -> Option<u32> {
    if !line.contains("job dispatched") {
        return None;
    }
    let tag = line.split("tag=").nth(1)?.trim_start_matches('"');
    tag.split('-').next()?.parse().ok()
}

/// A worker killed while it runs a real wear-to-exhaustion realization loses only that
/// job: the coordinator re-issues it to the replacement worker it spawns, and the fields
/// come out exactly as those of an undisturbed sweep of the same scenario.
#[test]
fn worker_sigkilled_mid_realization_loses_only_its_job() {
    let dir = scratch_dir("sweep-physics-kill-worker");
    let path = slow_tiny_physics(&dir);
    let p = path.to_str().unwrap();
    let out = dir.join("killed");
    let mut child = Command::new(bin_path("wheelwear"))
        .args(["sweep", p, "--out", out.to_str().unwrap(), "--workers", "2"])
        .arg("--quiet")
        .env("RUST_LOG", "wheelwear::sweep::ipc=debug")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn wheelwear sweep");
    // Killed the moment its first job is sent, the worker holds that job (and the one
    // prefetched behind it) for a realization's time, ≈ 0.5 s, before any sample of it
    // can be journaled.
    let stderr = BufReader::new(child.stderr.take().unwrap());
    let (tx, rx) = channel();
    // Drained to the end so that the coordinator never blocks on a full pipe.
    std::thread::spawn(move || {
        for line in stderr.lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut seen = Vec::new();
    let victim = loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let line = rx
            .recv_timeout(left)
            .unwrap_or_else(|e| panic!("no job dispatched ({e}): {}", seen.join("\n")));
        if let Some(pid) = dispatched_to(&line) {
            break pid;
        }
        seen.push(line);
    };
    let journaled_before_kill = journal_records(&out).len();
    sigkill(victim);
    let status = child.wait().unwrap();
    seen.extend(rx.try_iter());
    assert!(status.success(), "{}", seen.join("\n"));

    let records = journal_records(&out);
    let m = multiplicity(&records);
    assert_eq!(
        m.len(),
        4,
        "every job of the 2×1 grid × 2 seeds has a sample"
    );
    assert!(m.values().all(|&n| n == 1), "a sample was doubled: {m:?}");
    assert!(
        records.iter().all(|r| r.outcome.is_ok()),
        "a killed worker's job is re-issued, not failed"
    );
    let log = read(&out, files::LOG);
    assert!(log.contains("worker lost"), "{log}");
    // The killed worker held leased jobs (its running one and its prefetched one):
    // they were handed out again, which is what the sample count above proves safe.
    let requeued: usize = log
        .lines()
        .filter(|l| l.contains("worker lost"))
        .filter_map(|l| l.split("requeued=").nth(1))
        .filter_map(|v| v.split_whitespace().next()?.parse().ok())
        .max()
        .unwrap_or(0);
    assert!(requeued >= 1, "the worker died holding no job: {log}");
    assert!(
        journaled_before_kill < 4,
        "the kill came after the sweep's end"
    );

    let calm = dir.join("calm");
    let (ok, _, stderr) = run_wheelwear(&[
        "sweep",
        p,
        "--out",
        calm.to_str().unwrap(),
        "--workers",
        "2",
        "--quiet",
    ]);
    assert!(ok, "{stderr}");
    assert_eq!(
        read(&out, files::FIELDS_CSV),
        read(&calm, files::FIELDS_CSV)
    );
    assert_eq!(
        read(&out, files::PROFILES_CSV),
        read(&calm, files::PROFILES_CSV)
    );
}
