//! The sweep runner on the real physics: `wheelwear sweep` of the tiny physics scenario
//! (`tests/scenarios/tiny_physics.toml`, small on purpose: see the file) with two real
//! worker processes over iceoryx2, each running full wear-to-exhaustion realizations.
//! Its fields must equal the same jobs run in-process, bit for bit.

use std::path::{Path, PathBuf};

use wheelwear::scenario::Scenario;
use wheelwear::sweep::output::{self, OutputSettings};
use wheelwear::sweep::physics::PhysicsRealizer;
use wheelwear::sweep::{files, plan_from_scenario, run_in_process};
use wheelwear_e2e::{run_wheelwear, scratch_dir};

fn tiny_physics() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/tiny_physics.toml")
}

fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.join(file).display()))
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
    let fields_csv = read(&dir, files::FIELDS_CSV);
    assert_eq!(
        fields_csv,
        output::fields_csv(&output::fields(&plan, &local))
    );
    assert_eq!(
        read(&dir, files::MARGINALS_CSV),
        output::marginals_csv(&plan, &local, &OutputSettings::default())
    );
    assert_eq!(
        read(&dir, files::PROFILES_CSV),
        output::profiles_csv(&plan, &local)
    );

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
