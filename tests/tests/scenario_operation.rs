//! End-to-end: `wheelwear scenario show|check` and `wheelwear operation` as a user runs
//! them.

use serde_json::Value;
use wheelwear::scenario::Scenario;
use wheelwear_e2e::{run_wheelwear, scratch_dir};

fn operation_json(args: &[&str]) -> Value {
    let mut all = vec!["operation", "--json"];
    all.extend_from_slice(args);
    let (ok, out, err) = run_wheelwear(&all);
    assert!(ok, "wheelwear {all:?} failed: {err}");
    serde_json::from_str(&out).expect("operation --json prints JSON")
}

#[test]
fn the_shown_paper_scenario_checks_and_is_the_built_in_one() {
    let dir = scratch_dir("scenario_show_check");
    let (ok, toml, err) = run_wheelwear(&["scenario", "show", "paper"]);
    assert!(ok, "{err}");
    assert!(
        toml.contains("# "),
        "the shown scenario carries its comments"
    );
    let path = dir.join("my.toml");
    std::fs::write(&path, &toml).unwrap();
    let (ok, out, err) = run_wheelwear(&["scenario", "check", path.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.starts_with("ok: ") && out.contains("5 states"), "{out}");
    let loaded = Scenario::load(&path).unwrap();
    assert_eq!(
        loaded.hash_hex().unwrap(),
        Scenario::paper().hash_hex().unwrap()
    );
    // --full prints the canonical form, which checks and hashes the same.
    let (ok, full, _) = run_wheelwear(&["scenario", "show", "--full", "paper"]);
    assert!(ok && full.contains("[vehicle.primary.x]") && full.contains("\n[smoothing]\n"));
    assert!(full.contains("\n[contact]\nconformal_penetration_share = 0.55\n"));
    let canonical = Scenario::from_toml_str(&full, "full.toml").unwrap();
    assert_eq!(canonical.hash_hex().unwrap(), loaded.hash_hex().unwrap());
}

#[test]
fn an_invalid_scenario_fails_the_check_with_one_line_naming_file_and_key() {
    let dir = scratch_dir("scenario_check_invalid");
    let (_, toml, _) = run_wheelwear(&["scenario", "show", "paper"]);
    let bad = toml.replacen(
        "[0.05, 0.9,  0.0, 0.05, 0.0]",
        "[0.05, 0.9, 0.0, 0.0, 0.0]",
        1,
    );
    assert_ne!(bad, toml);
    let path = dir.join("bad.toml");
    std::fs::write(&path, bad).unwrap();
    let (ok, out, err) = run_wheelwear(&["scenario", "check", path.to_str().unwrap()]);
    assert!(!ok);
    assert!(out.is_empty(), "{out}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    for part in ["bad.toml", "operation.transition[2]", "sums to 0.95"] {
        assert!(lines[0].contains(part), "`{part}` missing: {err}");
    }
    // A typo in a key is an error, not silently ignored.
    let typo = toml.replacen("grid = [3, 3]", "gird = [3, 3]", 1);
    std::fs::write(&path, typo).unwrap();
    let (ok, _, err) = run_wheelwear(&["scenario", "check", path.to_str().unwrap()]);
    assert!(
        !ok && err.contains("unknown field `gird`") && err.contains("[sweep]"),
        "{err}"
    );
    // The commented [smoothing] and [contact] blocks, switched on with a bad value.
    let cases = [
        (
            "smoothing",
            "spline_length_mm = 4.0 ",
            "spline_length_mm = -4.0 ",
            "-4",
        ),
        (
            "contact",
            "conformal_penetration_share = 0.55 ",
            "conformal_penetration_share = 1.5 ",
            "1.5",
        ),
    ];
    for (table, line, bad_line, value) in cases {
        let switched = toml
            .replacen(&format!("# [{table}]"), &format!("[{table}]"), 1)
            .replacen(&format!("# {line}"), bad_line, 1);
        assert_eq!(switched.matches(&format!("\n[{table}]")).count(), 1);
        std::fs::write(&path, switched).unwrap();
        let (ok, _, err) = run_wheelwear(&["scenario", "check", path.to_str().unwrap()]);
        assert!(!ok && err.lines().count() == 1, "{err}");
        let key = format!("{table}.{}", bad_line.split(' ').next().unwrap_or_default());
        for part in ["bad.toml", key.as_str(), value] {
            assert!(err.contains(part), "`{part}` missing: {err}");
        }
    }
}

#[test]
fn operation_reports_shares_visits_transitions_and_a_contiguous_trace() {
    let v = operation_json(&["--distance-km", "5000", "--seed", "7", "--trace"]);
    let fractions = v["fraction_by_state"].as_object().unwrap();
    let keys: Vec<&str> = fractions.keys().map(String::as_str).collect();
    assert_eq!(keys, ["1", "2", "3", "4", "5"]);
    let total: f64 = fractions.values().map(|f| f.as_f64().unwrap()).sum();
    assert!((total - 1.0).abs() < 1e-9, "shares sum to {total}");
    let visits: u64 = v["visits_by_state"]
        .as_object()
        .unwrap()
        .values()
        .map(|n| n.as_u64().unwrap())
        .sum();
    let t = v["transitions"].as_array().unwrap();
    assert_eq!(t.len(), 5);
    let jumps: u64 = t
        .iter()
        .flat_map(|r| r.as_array().unwrap())
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert_eq!(visits, jumps + 1);
    let trace = v["trace"].as_array().unwrap();
    assert_eq!(trace.len() as u64, visits);
    assert_eq!(trace[0]["start_km"].as_f64(), Some(0.0));
    for w in trace.windows(2) {
        assert_eq!(w[0]["end_km"], w[1]["start_km"]);
    }
    let end = trace.last().unwrap()["end_km"].as_f64().unwrap();
    assert!((end - 5000.0).abs() < 1e-6, "{end}");
}

#[test]
fn operation_is_reproducible_from_its_seed_and_from_a_copied_scenario_file() {
    let a = operation_json(&["--distance-km", "20000", "--seed", "3"]);
    let b = operation_json(&["--distance-km", "20000", "--seed", "3"]);
    assert_eq!(a, b);
    let c = operation_json(&["--distance-km", "20000", "--seed", "4"]);
    assert_ne!(a["fraction_by_state"], c["fraction_by_state"]);
    let dir = scratch_dir("operation_from_file");
    let (_, toml, _) = run_wheelwear(&["scenario", "show", "paper"]);
    let path = dir.join("copy.toml");
    std::fs::write(&path, toml).unwrap();
    let f = operation_json(&[
        "--scenario",
        path.to_str().unwrap(),
        "--distance-km",
        "20000",
        "--seed",
        "3",
    ]);
    assert_eq!(f["fraction_by_state"], a["fraction_by_state"]);
    assert_eq!(f["scenario_hash"], a["scenario_hash"]);
}

#[test]
fn operation_segments_add_up_to_the_wear_step() {
    let v = operation_json(&["--distance-km", "4000", "--seed", "1", "--segments"]);
    let segs = v["segments"].as_array().unwrap();
    // The paper scenario's wear step is 375 km: 10 × 375 + 250 km.
    let expected: Vec<f64> = [375.0; 10].into_iter().chain([250.0]).collect();
    assert_eq!(segs.len(), expected.len());
    for (s, &km) in segs.iter().zip(&expected) {
        let m: f64 = s["lengths"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l["length_m"].as_f64().unwrap())
            .sum();
        assert!((m - km * 1e3).abs() < 1e-3, "{m} m in a {km} km segment");
    }
}

#[test]
fn a_non_positive_distance_is_refused() {
    let (ok, _, err) = run_wheelwear(&["operation", "--distance-km", "-3", "--seed", "1"]);
    assert!(!ok);
    assert!(err.starts_with("error: ") && err.contains("-3"), "{err}");
}
