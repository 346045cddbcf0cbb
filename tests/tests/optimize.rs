//! End-to-end tests of `wheelwear optimize`: the stochastic gradient search run by the
//! real coordinator and two real `wheelwear-worker` processes over iceoryx2, on the
//! trivial realizer of `tests/scenarios/tiny_optimum.toml` (known optimum (1.5, 2.5)
//! MN/m; why it is small: see the file).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use wheelwear::journal;
use wheelwear::protocol::SampleRecord;
use wheelwear::sweep::files;
use wheelwear::sweep::optimize::{OPTIMUM_JSON, OptimumFile};
use wheelwear_e2e::{bin_path, run_wheelwear, scratch_dir};

fn scenario() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/tiny_optimum.toml")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn records(dir: &Path) -> Vec<SampleRecord> {
    journal::read::<SampleRecord>(&dir.join(files::JOURNAL))
        .map(|c| c.records)
        .unwrap_or_default()
}

fn optimize_args<'a>(scenario: &'a Path, out: &'a Path) -> Vec<&'a str> {
    vec![
        "optimize",
        s(scenario),
        "--out",
        s(out),
        "--workers",
        "2",
        "--start",
        "4,0.5",
    ]
}

#[test]
fn optimize_over_worker_processes_ends_at_the_known_optimum() {
    let dir = scratch_dir("optimize-known");
    let sc = scenario();
    let (ok, stdout, stderr) = run_wheelwear(&optimize_args(&sc, &dir));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("optimum s* = ("), "{stdout}");
    let f = OptimumFile::load(&dir).unwrap();
    let o = f.optimum.stiffness_mn_per_m;
    // The search's documented tolerance (Δs halved below min_step along the gradient)
    // plus the h-wide difference bias on the curved ridge: 2 × min_step per axis.
    let tol = 2.0 * f.settings.min_step_mn_per_m;
    assert!(
        (o[0] - 1.5).abs() < tol && (o[1] - 2.5).abs() < tol,
        "s* = {o:?}, tolerance {tol}"
    );
    assert_eq!(f.optimum.n, 4);
    assert!(f.optimum.standard_error_km.is_some() && f.optimum.deviation_km.is_some());
    assert_eq!(f.path[0].estimate.stiffness_mn_per_m, [4.0, 0.5]);
    // Every evaluation point ran all 4 common seeds, once each.
    let recs = records(&dir);
    assert_eq!(recs.len(), 4 * f.points_evaluated);
    // The report follows: the Eμ map is not available without a grid, the path and the
    // optimum are in index.html's key numbers.
    let index = std::fs::read_to_string(dir.join("report/index.html")).unwrap();
    assert!(
        index.contains("Optimum s* of the gradient search"),
        "{index}"
    );
    assert!(index.contains("Eq 23 region"), "{index}");
}

#[test]
fn optimize_killed_and_rerun_gives_the_same_optimum_without_rerunning_jobs() {
    let sc = scenario();
    let reference = scratch_dir("optimize-uninterrupted");
    let (ok, _, stderr) = run_wheelwear(&optimize_args(&sc, &reference));
    assert!(ok, "{stderr}");
    let total = records(&reference).len();

    let dir = scratch_dir("optimize-killed");
    let mut child = Command::new(bin_path("wheelwear"))
        .args(optimize_args(&sc, &dir))
        .arg("--quiet")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while records(&dir).len() < total / 3 {
        assert!(Instant::now() < deadline, "the search made no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let before = records(&dir).len();
    assert!(before < total, "killed after the end ({before} of {total})");

    let (ok, _, stderr) = run_wheelwear(&optimize_args(&sc, &dir));
    assert!(ok, "{stderr}");
    assert_eq!(
        std::fs::read(dir.join(OPTIMUM_JSON)).unwrap(),
        std::fs::read(reference.join(OPTIMUM_JSON)).unwrap()
    );
    // No job ran twice: one record per (stiffness, seed), as many as uninterrupted.
    let recs = records(&dir);
    let mut keys: Vec<_> = recs.iter().map(|r| r.key()).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), recs.len());
    assert_eq!(recs.len(), total);
}

#[test]
fn optimize_from_a_sweep_starts_at_its_best_point_and_reuses_its_samples() {
    let sc = scenario();
    let sweep = scratch_dir("optimize-source-sweep");
    let (ok, _, stderr) = run_wheelwear(&[
        "sweep",
        s(&sc),
        "--out",
        s(&sweep),
        "--workers",
        "2",
        "--quiet",
    ]);
    assert!(ok, "{stderr}");
    let dir = scratch_dir("optimize-from-sweep");
    let (ok, stdout, stderr) = run_wheelwear(&[
        "optimize",
        s(&sc),
        "--out",
        s(&dir),
        "--workers",
        "2",
        "--from-sweep",
        s(&sweep),
    ]);
    assert!(ok, "{stderr}");
    let f = OptimumFile::load(&dir).unwrap();
    // Best grid point of the 3 × 3 grid over 0.2–5 MN/m around the ridge at (1.5, 2.5):
    // (2.6, 2.6) MN/m.
    let start = f.path[0].estimate.stiffness_mn_per_m;
    assert!(
        (start[0] - 2.6).abs() < 1e-9 && (start[1] - 2.6).abs() < 1e-9,
        "{start:?}"
    );
    // Its four samples were copied from the sweep's journal, not recomputed: the very
    // same records (compute time included).
    let src = records(&sweep);
    let own = records(&dir);
    let at_start: Vec<&SampleRecord> = own
        .iter()
        .filter(|r| (r.stiffness.s_x_n_per_m - 2.6e6).abs() < 1e-3)
        .filter(|r| (r.stiffness.s_y_n_per_m - 2.6e6).abs() < 1e-3)
        .collect();
    assert_eq!(at_start.len(), 4);
    for r in at_start {
        assert!(src.contains(r), "{r:?} not from the sweep");
    }
    let region = f.region.as_ref().unwrap();
    assert!(region.source.contains("grid of"), "{}", region.source);
    assert!(stdout.contains("eq 23 region"), "{stdout}");
    // The report draws the path over the sweep's maps.
    let svg = std::fs::read_to_string(dir.join("report/fig10_mean.svg")).unwrap();
    assert!(svg.contains("<polyline"), "path missing from the Eμ map");

    // A sweep of another scenario is refused, naming both hashes.
    let other = scratch_dir("optimize-other-sweep");
    let tiny = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/tiny.toml");
    let (ok, _, stderr) = run_wheelwear(&[
        "sweep",
        s(&tiny),
        "--out",
        s(&other),
        "--workers",
        "2",
        "--quiet",
    ]);
    assert!(ok, "{stderr}");
    let refused = scratch_dir("optimize-refused");
    let (ok, _, stderr) = run_wheelwear(&[
        "optimize",
        s(&sc),
        "--out",
        s(&refused),
        "--from-sweep",
        s(&other),
    ]);
    assert!(!ok);
    assert!(stderr.contains("another scenario"), "{stderr}");
}

/// `optimize --line EXTRA.. --grid 0 --max-evaluations 1 --json`: one evaluation at the
/// start point, no coarse grid before it.
fn one_line_evaluation(extra: &[&str]) -> (bool, String, String) {
    let mut args = vec!["optimize", "--line"];
    args.extend_from_slice(extra);
    args.extend(["--grid", "0", "--max-evaluations", "1", "--json"]);
    run_wheelwear(&args)
}

#[test]
fn optimize_line_mode_still_runs_eq11_on_the_line() {
    // One wear-to-exhaustion run on the built-in regional line, then the evaluation
    // budget ends the deterministic search: the CLI of `optimize --line` is unchanged.
    // `--grid 0`: no coarse grid first, eq 11 starts at the vehicle's stiffness.
    let (ok, stdout, stderr) = one_line_evaluation(&[]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["stop"], "evaluation_budget");
    assert_eq!(v["evaluations"], 1);
    assert_eq!(v["grid"], serde_json::json!([]));
    assert_eq!(v["path"][0]["stiffness_mn_per_m"], v["start_mn_per_m"]);
    let m = v["mileage_km"].as_f64().unwrap();
    assert!(m > 0.0 && m.is_finite(), "{m}");
    // The plain 1500 km loop wears up to ≈ 0.18 mm per update on this line, within the
    // 0.7 mm that the 4 mm smoothing spline converges at: no warning.
    assert!(
        !stderr.contains("the first evaluation that did"),
        "coarse-update warning in: {stderr}"
    );
    // The paper scenario's fast wear on the same line reaches ≈ 0.9 mm in its 375 km
    // steps: the search says its mileages may not be converged in the update length.
    let (ok, _, stderr) = one_line_evaluation(&["--scenario", "paper"]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("the first evaluation that did")
            && stderr.contains("above 0.7 mm with a 4 mm smoothing spline")
            && stderr.contains("--update-tolerance-mm"),
        "no coarse-update warning in: {stderr}"
    );
}

#[test]
fn optimize_line_over_seeds_evaluates_the_mean_of_the_seeds_runs() {
    // `--seeds 2`: each point's M is the mean of the line runs on irregularity seeds 3
    // and 4, the runs `simulate --line --seed 3 / 4` print.
    let (ok, stdout, stderr) = one_line_evaluation(&["--seed", "3", "--seeds", "2"]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["seeds"], serde_json::json!([3, 4]));
    assert_eq!(v["evaluations"], 1);
    let mean = v["mileage_km"].as_f64().unwrap();
    let single = |seed: &str| {
        let (ok, stdout, stderr) = run_wheelwear(&["simulate", "--line", "--seed", seed, "--json"]);
        assert!(ok, "{stderr}");
        let r: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
        r["mileage_km"].as_f64().unwrap()
    };
    let (a, b) = (single("3"), single("4"));
    assert_ne!(a, b, "two seeds, two draws");
    assert!(
        (mean - 0.5 * (a + b)).abs() <= 1e-9 * mean,
        "{mean} vs {a}, {b}"
    );
    let (ok, _, stderr) = run_wheelwear(&["optimize", "--line", "--seeds", "0"]);
    assert!(!ok);
    assert!(stderr.contains("--seeds 0"), "{stderr}");
}

#[test]
fn optimize_line_starts_from_the_best_point_of_a_coarse_grid_and_finds_the_soft_sx_edge() {
    // By default a 3×3 grid over E (edges included) is run first and eq 11 starts at its
    // best point. On the built-in line M rises by ≈ 20 % from s_x = 31 to 5 MN/m but by
    // only ≈ 0.1 % per MN/m near 31, less than the runs' noise, so from the vehicle's
    // stiffness alone eq 11 stays where it starts (docs/measurements.md); from the
    // grid it ends on E's soft s_x edge, ≥ 15 % above every grid point with s_x ≥ 32.5.
    let (ok, stdout, stderr) = run_wheelwear(&["optimize", "--line", "--json"]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let grid = v["grid"].as_array().unwrap();
    let at = |p: &serde_json::Value| {
        let s = p["stiffness_mn_per_m"].as_array().unwrap();
        [s[0].as_f64().unwrap(), s[1].as_f64().unwrap()]
    };
    let points: Vec<[f64; 2]> = grid.iter().map(at).collect();
    let mut expected = Vec::new();
    for sy in [1.0, 10.5, 20.0] {
        for sx in [5.0, 32.5, 60.0] {
            expected.push([sx, sy]);
        }
    }
    assert_eq!(points, expected);
    let m: Vec<f64> = grid
        .iter()
        .map(|p| p["mileage_km"].as_f64().unwrap())
        .collect();
    let best = (0..m.len()).max_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap();
    assert_eq!(
        at(&v["path"][0]),
        points[best],
        "eq 11 starts at the grid's best"
    );
    assert_eq!(v["path"][0]["mileage_km"].as_f64(), Some(m[best]));
    let optimum = v["optimum_mn_per_m"].as_array().unwrap();
    assert_eq!(optimum[0].as_f64(), Some(5.0), "{stdout}");
    let found = v["mileage_km"].as_f64().unwrap();
    assert!(
        m.iter().all(|&g| found >= g),
        "{found} below a grid point: {m:?}"
    );
    let stiff_best = (0..m.len())
        .filter(|&i| points[i][0] > 30.0)
        .map(|i| m[i])
        .fold(0.0, f64::max);
    assert!(found > 1.15 * stiff_best, "{found} vs {stiff_best}");
    // A grid point's M is the line run `simulate --line` gives at that stiffness.
    let (ok, stdout, stderr) = run_wheelwear(&[
        "simulate",
        "--line",
        "--sx-mn-per-m",
        "60",
        "--sy-mn-per-m",
        "20",
        "--json",
    ]);
    assert!(ok, "{stderr}");
    let r: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(r["mileage_km"].as_f64(), Some(m[8]));
    // The grid is a line-mode start; a bad count names the flag.
    let (ok, _, stderr) = run_wheelwear(&["optimize", "--line", "--grid", "3,0"]);
    assert!(!ok);
    assert!(
        stderr.contains("--grid") && stderr.contains("`0`"),
        "{stderr}"
    );
}

#[test]
fn optimize_without_out_or_line_says_what_it_needs() {
    let (ok, _, stderr) = run_wheelwear(&["optimize", "trivial"]);
    assert!(!ok);
    assert!(stderr.contains("--out DIR"), "{stderr}");
}
