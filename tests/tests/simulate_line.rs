//! `wheelwear simulate --line` run as a user would run it: the built-in line at the
//! default stiffness, JSON keys as the issue names them, profile CSVs, and a one-line
//! error for a bad argument. With the default wear coefficients the line takes ~150
//! wear steps (minutes); the run here uses the built-in paper scenario, whose own
//! `[wear]` table pins coefficients ~20× the defaults (~10 steps), which exercises the
//! same command and output.

use wheelwear_e2e::{run_wheelwear, scratch_dir};

#[test]
fn simulate_line_json_reports_an_interpolated_mileage_and_its_governing_condition() {
    let dir = scratch_dir("simulate_line");
    let out = dir.join("profiles");
    let scenario = dir.join("fast_wear.toml");
    let toml = include_str!("../../shared/scenarios/paper.toml");
    assert!(
        toml.contains("k_r_mg_per_m_n = 5.3e-3"),
        "paper.toml pins fast wear"
    );
    std::fs::write(&scenario, toml).expect("write the scenario");
    let (ok, stdout, stderr) = run_wheelwear(&[
        "simulate",
        "--line",
        "--scenario",
        scenario.to_str().expect("utf-8 path"),
        "--json",
        "--profiles-out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(ok, "stderr: {stderr}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON output");
    let m = v["mileage_km"].as_f64().expect("mileage_km");
    let governing = v["governing"].as_str().expect("governing");
    assert!(["flange_height", "flange_thickness", "qr", "hollow"].contains(&governing));
    // M is the smallest μ_k and equals the governing one.
    let mu = &v["mu_km"];
    for k in ["flange_height", "flange_thickness", "qr", "hollow"] {
        if let Some(x) = mu[k].as_f64() {
            assert!(x >= m);
        }
    }
    assert_eq!(mu[governing].as_f64(), Some(m));
    let steps = v["steps"].as_u64().expect("steps") as usize;
    let per_step = v["per_step"].as_array().expect("per_step");
    assert_eq!(per_step.len(), steps);
    // Interpolated inside the last step: between its start and its end.
    let last = per_step[steps - 1]["distance_km"].as_f64().unwrap();
    let before = per_step[steps - 2]["distance_km"].as_f64().unwrap();
    assert_eq!(last - before, 375.0, "the paper scenario's wear step");
    assert!(
        m > before && m <= last,
        "{m} vs last step from {before} to {last}"
    );
    for s in per_step {
        for k in [
            "flange_height_mm",
            "flange_thickness_mm",
            "qr_mm",
            "hollow_mm",
        ] {
            assert!(s["worst"][k].as_f64().is_some(), "{k} missing in {s}");
        }
    }
    // The deepest update is reported, per step and for the run; the paper study's
    // fast wear takes updates far deeper than 0.05 mm, and the run says so on stderr.
    let deepest = v["max_update_depth_mm"]
        .as_f64()
        .expect("max_update_depth_mm");
    let per_step_max = per_step
        .iter()
        .map(|s| s["max_update_depth_mm"].as_f64().expect("per-step depth"))
        .fold(0.0, f64::max);
    assert_eq!(deepest, per_step_max);
    assert!(deepest > 0.05, "{deepest} mm");
    assert!(
        stderr.contains("profile updates wore up to") && stderr.contains("--update-tolerance-mm"),
        "no coarse-update warning in: {stderr}"
    );
    // One CSV per step plus the new profiles, 8 wheel columns.
    let csv =
        std::fs::read_to_string(out.join(format!("step_{steps:04}.csv"))).expect("last step CSV");
    assert!(csv.starts_with("y_mm,ws0_left,ws0_right,"));
    assert!(out.join("step_0000.csv").exists());
}

#[test]
fn reuse_and_mirroring_are_on_by_default_set_in_the_scenario_and_overridden_on_the_command_line() {
    // The paper scenario's fast line 3 (mostly straight: tread wear only, the profiles
    // move by hundredths of a millimetre per 500 km step), capped at 5000 km: at the
    // default 0.1 mm the first step's loads serve the whole run, and the reversed
    // vehicle's loads are the forward ones of the other hand, wheelsets end for end
    // (measured: 3 section runs, 27 loads reused, 30 mirrored); the scenario's 0 and
    // false are the naive loop, every load of both directions computed every step, and
    // the flags override the file.
    let dir = scratch_dir("simulate_reuse");
    let toml = include_str!("../../shared/scenarios/paper.toml");
    let capped = toml
        .replacen(
            "distance_cap_km = 2000000.0 ",
            "distance_cap_km = 5000.0 ",
            1,
        )
        .replacen("snapshot_km = [24000.0] ", "snapshot_km = [2000.0] ", 1);
    assert!(capped.contains("= 5000.0 ") && capped.contains("= [2000.0] "));
    let naive = capped
        .replacen(
            "# reuse_tolerance_mm = 0.0 ",
            "reuse_tolerance_mm = 0.0 ",
            1,
        )
        .replacen(
            "# mirror_reversed_runs = false ",
            "mirror_reversed_runs = false ",
            1,
        );
    assert!(naive.contains("\nreuse_tolerance_mm = 0.0 "));
    assert!(naive.contains("\nmirror_reversed_runs = false "));
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write the scenario");
        path
    };
    let (default_file, naive_file) = (write("default.toml", &capped), write("naive.toml", &naive));
    // (loads reused, loads mirrored, section runs) of a run.
    let run = |scenario: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "simulate",
            "--line",
            "--scenario",
            scenario.to_str().expect("utf-8 path"),
            "--line-name",
            "3",
            "--step-km",
            "500",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (ok, stdout, stderr) = run_wheelwear(&args);
        assert!(ok, "stderr: {stderr}");
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON output");
        let sum = |key: &str| -> u64 {
            v["per_step"]
                .as_array()
                .expect("per_step")
                .iter()
                .map(|s| s[key].as_u64().expect(key))
                .sum()
        };
        let runs = v["cost"]["section_runs"].as_u64().expect("section_runs");
        assert_eq!(v["capped"], true, "{v}");
        assert_eq!(v["steps"], 10, "{v}");
        (sum("loads_reused"), sum("loads_mirrored"), runs)
    };
    let (reused, mirrored, naive_runs) = run(&naive_file, &[]);
    assert_eq!((reused, mirrored), (0, 0));
    // 10 steps × 6 section kinds (straight and R 3000 m both hands, two directions).
    assert_eq!(naive_runs, 60);
    // Reuse alone (the flag over the file's 0), then mirroring alone (the file's 0
    // reuse with the default mirroring).
    let (reused, mirrored, runs) = run(&naive_file, &["--reuse-tolerance-mm", "0.1"]);
    assert_eq!(mirrored, 0);
    assert!(
        reused > naive_runs / 2,
        "{reused} of {naive_runs} loads reused"
    );
    assert_eq!(runs + reused, naive_runs);
    let (reused, mirrored, runs) = run(&default_file, &["--reuse-tolerance-mm", "0"]);
    assert_eq!((reused, mirrored, runs), (0, 30, 30));
    // Both by default; the flag runs both directions again.
    let (reused, mirrored, runs) = run(&default_file, &[]);
    assert_eq!(mirrored, 30);
    assert!(runs < 10, "{runs} runs");
    assert_eq!(runs + reused + mirrored, naive_runs);
    let (reused, mirrored, runs) = run(&default_file, &["--run-both-directions"]);
    assert_eq!(mirrored, 0);
    assert!(
        reused > naive_runs / 2,
        "{reused} of {naive_runs} loads reused"
    );
    assert_eq!(runs + reused, naive_runs);
}

/// `simulate` with `args` fails with one error line that contains every `part`.
fn assert_one_line_error(args: &[&str], parts: &[&str]) {
    let (ok, _, stderr) = run_wheelwear(args);
    assert!(!ok);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    for p in parts {
        assert!(stderr.contains(p), "`{p}` missing from: {stderr}");
    }
}

#[test]
fn simulate_rejects_a_bad_step_with_one_line() {
    assert_one_line_error(&["simulate", "--line", "--step-km=-5"], &["-5"]);
}

#[test]
fn simulate_rejects_a_negative_update_depth_bound_with_one_line() {
    assert_one_line_error(
        &["simulate", "--line", "--max-update-depth-mm=-0.1"],
        &["--max-update-depth-mm", "-0.1"],
    );
}

#[test]
fn simulate_rejects_a_negative_update_error_tolerance_with_one_line() {
    assert_one_line_error(
        &["simulate", "--line", "--update-tolerance-mm=-0.01"],
        &["--update-tolerance-mm", "-0.01"],
    );
}

#[test]
fn a_realization_on_two_section_threads_prints_the_same_result_as_on_one() {
    // The built-in paper scenario, one stochastic realization to exhaustion (~12 steps,
    // ~200 section runs): the threads only share out the section runs of each update.
    let run = |threads: &str| {
        let (ok, stdout, stderr) =
            run_wheelwear(&["simulate", "--seed", "2", "--json", "--threads", threads]);
        assert!(ok, "stderr: {stderr}");
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON output");
        v
    };
    let (one, two) = (run("1"), run("2"));
    assert!(one["mileage_km"].as_f64().is_some(), "{one}");
    assert!(one["cost"]["section_runs"].as_u64().unwrap() > 20, "{one}");
    assert_eq!(one, two);
}

#[test]
fn simulate_rejects_a_negative_reuse_tolerance_with_one_line() {
    assert_one_line_error(
        &["simulate", "--line", "--reuse-tolerance-mm=-0.1"],
        &["--reuse-tolerance-mm", "-0.1"],
    );
}

#[test]
fn simulate_rejects_zero_threads_with_one_line() {
    assert_one_line_error(&["simulate", "--line", "--threads", "0"], &["--threads"]);
}
