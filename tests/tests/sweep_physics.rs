//! The sweep runner on the real physics: `wheelwear sweep` of the tiny physics scenario
//! (`tests/scenarios/tiny_physics.toml`, small on purpose: see the file) with two real
//! worker processes over iceoryx2, each running full wear-to-exhaustion realizations.
//! Its fields must equal the same jobs run in-process, bit for bit.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use wheelwear::scenario::Scenario;
use wheelwear::sweep::physics::PhysicsRealizer;
use wheelwear::sweep::{files, plan_from_scenario, run_in_process};
use wheelwear_e2e::{
    assert_outputs_equal_in_process, bin_path, children_of, journal_records, multiplicity, read,
    run_wheelwear, scratch_dir, sigkill,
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

/// A worker killed while it runs a real wear-to-exhaustion realization loses only that
/// job: the coordinator re-issues it to the replacement worker it spawns, and the fields
/// come out exactly as those of an undisturbed sweep (the same scenario run in-process
/// by the test above; here compared with a second, undisturbed sweep directory).
#[test]
fn worker_sigkilled_mid_realization_loses_only_its_job() {
    let dir = scratch_dir("sweep-physics-kill-worker");
    let path = tiny_physics();
    let p = path.to_str().unwrap();
    let out = dir.join("killed");
    let child = Command::new(bin_path("wheelwear"))
        .args(["sweep", p, "--out", out.to_str().unwrap(), "--workers", "2"])
        .arg("--quiet")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn wheelwear sweep");
    // Both workers exist once the coordinator has spawned them; a realization of the
    // tiny scenario runs for about a second, so 300 ms after both appear each is inside
    // its first job and no sample is journaled yet.
    let deadline = Instant::now() + Duration::from_secs(60);
    let workers = loop {
        let w = children_of(child.id());
        if w.len() >= 2 {
            break w;
        }
        assert!(Instant::now() < deadline, "the sweep spawned no workers");
        std::thread::sleep(Duration::from_millis(10));
    };
    std::thread::sleep(Duration::from_millis(300));
    let journaled_before_kill = journal_records(&out).len();
    sigkill(workers[0]);
    let done = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");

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
