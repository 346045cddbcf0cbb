//! The built-in scenario and one test per validation error kind (issue 5), each
//! checking that the message names the file, the key and the value.

use super::*;
use crate::mileage::MileageSettings;
use crate::network::CycleDistribution;
use crate::network::semi_markov::Run;

/// The paper scenario with `from` replaced by `to` (exactly once).
fn edited(from: &str, to: &str) -> String {
    assert_eq!(
        PAPER_TOML.matches(from).count(),
        1,
        "`{from}` must occur once"
    );
    PAPER_TOML.replacen(from, to, 1)
}

/// [`edited`], parsed (it must be valid).
fn edited_scenario(from: &str, to: &str) -> Scenario {
    match Scenario::from_toml_str(&edited(from, to), "paper.toml") {
        Ok(s) => s,
        Err(e) => panic!("`{from}` → `{to}`: {e}"),
    }
}

fn error_of(text: &str) -> String {
    match Scenario::from_toml_str(text, "paper.toml") {
        Ok(_) => panic!("accepted an invalid scenario"),
        Err(e) => e.to_string(),
    }
}

fn assert_names(msg: &str, parts: &[&str]) {
    assert!(!msg.contains('\n'), "not one line: {msg}");
    assert!(msg.starts_with("paper.toml: "), "no file name: {msg}");
    for p in parts {
        assert!(msg.contains(p), "`{p}` missing from: {msg}");
    }
}

#[test]
fn paper_scenario_has_the_network_and_matrices_of_the_paper() {
    let s = Scenario::paper();
    assert!(s.warnings().is_empty(), "{:?}", s.warnings());
    // Π exactly as eq 18.
    let pi18 = [
        [0.0, 0.5, 0.0, 0.5, 0.0],
        [0.0, 0.0, 0.9, 0.0, 0.1],
        [0.05, 0.9, 0.0, 0.05, 0.0],
        [0.0, 0.0, 0.1, 0.0, 0.9],
        [0.05, 0.05, 0.0, 0.9, 0.0],
    ];
    for (row, expected) in s.operation.transition.iter().zip(pi18) {
        assert_eq!(row.as_slice(), expected.as_slice());
    }
    // F as eq 20: steps where Π > 0 except F31, F51 piecewise linear.
    for (i, row) in s.operation.cycles.iter().enumerate() {
        for (j, f) in row.iter().enumerate() {
            match (pi18[i][j] > 0.0, j == 0) {
                (false, _) => assert_eq!(*f, CycleDistribution::Never),
                (true, false) => assert_eq!(*f, CycleDistribution::Step(1)),
                (true, true) => assert!(matches!(f, CycleDistribution::PiecewiseLinear(_))),
            }
        }
    }
    let runs: Vec<(&str, Run)> = s
        .operation
        .states
        .iter()
        .map(|st| (st.line.as_str(), st.run))
        .collect();
    assert_eq!(
        runs,
        [
            ("1", Run::RoundTrip),
            ("2", Run::AToB),
            ("2", Run::BToA),
            ("3", Run::AToB),
            ("3", Run::BToA)
        ]
    );
    // The line lengths documented in the file's comments.
    let g = s.network_graph();
    let km = |name: &str| g.line(name).unwrap().length_m() / 1e3;
    assert!((km("1") - 21.05).abs() < 1e-9);
    assert!((km("2") - 82.0).abs() < 1e-9);
    assert!((km("3") - 118.0).abs() < 1e-9);
    assert_eq!(g.line("1").unwrap().to, None);
    assert_eq!(s.operation_model().states()[0].cycle_length_m, 42_100.0);
    // The documented means of F31 and F51.
    assert!((s.operation.cycles[2][0].mean() - 1.9).abs() < 1e-12);
    assert!((s.operation.cycles[4][0].mean() - 2.4).abs() < 1e-12);
    assert_eq!(s.wheel_profile(), ProfileSource::Builtin("s1002"));
    assert_eq!(s.rail_profile(), ProfileSource::Builtin("uic60"));
    assert_eq!(s.sweep.grid_points().len(), 9);
    // The built-in study pins the USFD mild slope (its reason is in paper.toml).
    assert!(matches!(
        s.wear,
        crate::wear::laws::WearLawConfig::Energy(e)
            if e.k_r_mg_per_m_n == 5.3e-3 && e.k_s_mg_per_m_n == 5.3e-2
    ));
}

#[test]
fn canonical_form_round_trips_to_the_same_hash() {
    let s = Scenario::paper();
    let text = s.to_toml_string().unwrap();
    let back = Scenario::from_toml_str(&text, "canonical.toml").unwrap();
    assert_eq!(back.hash_hex().unwrap(), s.hash_hex().unwrap());
    assert_eq!(back.to_toml_string().unwrap(), text);
    assert_eq!(s.hash_hex().unwrap().len(), 16);
    // The origin is not content: the same file under another name hashes the same.
    let renamed = Scenario::from_toml_str(PAPER_TOML, "other.toml").unwrap();
    assert_eq!(renamed.hash_hex().unwrap(), s.hash_hex().unwrap());
}

#[test]
fn any_change_of_content_changes_the_hash_but_seeds_leave_the_physics_hash() {
    let s = Scenario::paper();
    let changed = Scenario::from_toml_str(
        &edited("[0.0,  0.0,  0.9, 0.0,  0.1]", "[0.0, 0.0, 0.8, 0.0, 0.2]"),
        "p",
    )
    .unwrap();
    assert_ne!(changed.hash_hex().unwrap(), s.hash_hex().unwrap());
    let more_seeds = edited_scenario("seeds = 2 ", "seeds = 8 ");
    assert_ne!(more_seeds.hash_hex().unwrap(), s.hash_hex().unwrap());
    assert_eq!(
        more_seeds.physics_hash_hex().unwrap(),
        s.physics_hash_hex().unwrap()
    );
    assert_ne!(
        changed.physics_hash_hex().unwrap(),
        s.physics_hash_hex().unwrap()
    );
    // The physics hash carries the model revision: the same text read by a build with
    // other defaults (revision 1 hashed the bare canonical form) is another physics.
    const { assert!(super::MODEL_REVISION >= 2) };
    assert_ne!(s.physics_hash_hex().unwrap(), {
        let mut bare = s.clone();
        bare.sweep.grid = super::SweepSpec::default().grid;
        bare.sweep.seeds = super::SweepSpec::default().seeds;
        bare.hash_hex().unwrap()
    });
}

#[test]
fn grid_points_cover_the_domain_with_sx_varying_fastest() {
    let s = Scenario::paper();
    let g = s.sweep.grid_points();
    assert_eq!(
        g[0],
        Stiffness {
            sx_mn_per_m: 5.0,
            sy_mn_per_m: 1.0
        }
    );
    assert_eq!(g[1].sx_mn_per_m, 32.5);
    assert_eq!(g[2].sx_mn_per_m, 60.0);
    assert_eq!(g[2].sy_mn_per_m, 1.0);
    assert_eq!(g[3].sy_mn_per_m, 6.5);
    assert_eq!(
        g[8],
        Stiffness {
            sx_mn_per_m: 60.0,
            sy_mn_per_m: 12.0
        }
    );
    assert_eq!(s.sweep.seed_list(), vec![0, 1]);
    // Default reference = the vehicle's own stiffness (benchmark vehicle 1).
    let r = s.reference_stiffness();
    assert!((r.sx_mn_per_m - 31.391).abs() < 1e-9 && (r.sy_mn_per_m - 3.884).abs() < 1e-9);
}

#[test]
fn a_row_of_pi_not_summing_to_one_is_rejected() {
    let e = error_of(&edited(
        "[0.05, 0.9,  0.0, 0.05, 0.0]",
        "[0.05, 0.9, 0.0, 0.0, 0.0]",
    ));
    assert_names(
        &e,
        &[
            "operation.transition[2]",
            "state 3",
            "sums to 0.95,",
            "not 1",
            "1e-9",
        ],
    );
}

#[test]
fn a_row_within_the_tolerance_is_accepted() {
    let text = edited(
        "[0.05, 0.9,  0.0, 0.05, 0.0]",
        "[0.05, 0.9, 0.0, 0.0500000000001, 0.0]",
    );
    assert!(Scenario::from_toml_str(&text, "paper.toml").is_ok());
}

#[test]
fn a_negative_probability_is_rejected() {
    let e = error_of(&edited(
        "[0.0,  0.0,  0.9, 0.0,  0.1]",
        "[0.0, 0.0, 1.1, 0.0, -0.1]",
    ));
    assert_names(
        &e,
        &["operation.transition[1][2]", "1.1", "not a probability"],
    );
    let e = error_of(&edited(
        "[0.0,  0.0,  0.9, 0.0,  0.1]",
        "[0.0, 0.0, 0.9, 0.2, -0.1]",
    ));
    assert_names(&e, &["operation.transition[1][4]", "-0.1"]);
}

#[test]
fn a_non_finite_probability_is_rejected() {
    let e = error_of(&edited(
        "[0.0,  0.0,  0.9, 0.0,  0.1]",
        "[0.0, 0.0, nan, 0.0, 0.1]",
    ));
    assert_names(
        &e,
        &["operation.transition[1][2]", "NaN", "not a probability"],
    );
}

#[test]
fn a_decreasing_cycle_distribution_is_rejected() {
    let e = error_of(&edited("[0.0, 0.0, 0.6, 1.0]", "[0.0, 0.7, 0.6, 1.0]"));
    assert_names(
        &e,
        &[
            "operation.cycles[2][0]",
            "decreasing",
            "F(2) = 0.6",
            "F(1) = 0.7",
        ],
    );
}

#[test]
fn a_cycle_distribution_outside_the_unit_interval_is_rejected() {
    let e = error_of(&edited("[0.0, 0.0, 0.6, 1.0]", "[0.0, 0.0, 1.6, 1.0]"));
    assert_names(
        &e,
        &["operation.cycles[2][0]", "F(2) = 1.6", "outside [0, 1]"],
    );
}

#[test]
fn a_cycle_distribution_not_reaching_one_is_rejected() {
    let e = error_of(&edited(
        "[0.0, 0.0, 0.3, 0.8, 1.0]",
        "[0.0, 0.0, 0.3, 0.8, 0.9]",
    ));
    assert_names(&e, &["operation.cycles[4][0]", "does not reach 1", "0.9"]);
}

#[test]
fn a_missing_distribution_for_a_possible_transition_is_rejected() {
    let e = error_of(&edited(
        "[[0.0, 0.0, 0.6, 1.0],      \"step1\"",
        "[0,      \"step1\"",
    ));
    assert_names(&e, &["operation.cycles[2][0]", "is 0", "0.05"]);
}

#[test]
fn a_state_naming_an_unknown_line_is_rejected() {
    let e = error_of(&edited(
        "line = \"3\"\nrun = \"a_to_b\"",
        "line = \"7\"\nrun = \"a_to_b\"",
    ));
    assert_names(&e, &["operation.states[3].line", "`7`", "lines: 1, 2, 3"]);
}

#[test]
fn a_line_at_an_unknown_node_is_rejected() {
    let e = error_of(&edited(
        "name = \"3\"\nfrom = \"A\"",
        "name = \"3\"\nfrom = \"C\"",
    ));
    assert_names(&e, &["network.lines[2].from", "`C`", "nodes: A, B"]);
}

#[test]
fn a_negative_stiffness_is_rejected() {
    let e = error_of(&edited(
        "{ min = 5.0, max = 60.0 }",
        "{ min = -5.0, max = 60.0 }",
    ));
    assert_names(&e, &["sweep.sx_mn_per_m.min", "-5", "negative"]);
    let e = error_of(&edited(
        "# reference = { sx_mn_per_m = 31.391",
        "reference = { sx_mn_per_m = -31.391",
    ));
    assert_names(&e, &["sweep.reference.sx_mn_per_m", "-31.391", "negative"]);
}

#[test]
fn a_negative_length_is_rejected() {
    let e = error_of(&edited(
        "{ length_m = 600.0, speed_kmh = 80.0 }",
        "{ length_m = -600.0, speed_kmh = 80.0 }",
    ));
    assert_names(
        &e,
        &["network.lines[0].sections[4].length_m", "-600", "negative"],
    );
    let e = error_of(&edited("{ length_m = 8000.0,", "{ length_m = -8000.0,"));
    assert_names(&e, &["network.lines[1].histogram[2].length_m", "-8000"]);
}

#[test]
fn an_empty_grid_is_rejected() {
    let e = error_of(&edited("grid = [3, 3]", "grid = [3, 0]"));
    assert_names(&e, &["sweep.grid", "[3, 0]", "empty grid"]);
    let e = error_of(&edited("seeds = 2 ", "seeds = 0 "));
    assert_names(&e, &["sweep.seeds", "= 0"]);
}

#[test]
fn an_empty_stiffness_domain_is_rejected() {
    let e = error_of(&edited(
        "{ min = 1.0, max = 12.0 }",
        "{ min = 12.0, max = 12.0 }",
    ));
    assert_names(
        &e,
        &[
            "sweep.sy_mn_per_m",
            "min = 12",
            "max = 12",
            "domain E is empty",
        ],
    );
}

#[test]
fn a_reference_outside_the_domain_is_rejected() {
    let e = error_of(&edited(
        "# reference = { sx_mn_per_m = 31.391",
        "reference = { sx_mn_per_m = 80.0",
    ));
    assert_names(&e, &["sweep.reference.sx_mn_per_m", "80", "[5, 60]"]);
}

#[test]
fn unknown_keys_are_rejected_with_their_place() {
    let e = error_of(&edited("seeds = 2 ", "seed = 2 "));
    assert_names(&e, &["unknown field `seed`", "in [sweep]", "line "]);
    let line = PAPER_TOML
        .lines()
        .position(|l| l.starts_with("seeds = 2"))
        .unwrap()
        + 1;
    assert!(e.contains(&format!("line {line},")), "{e}");
    // Inside an inline table of a section list, too.
    let e = error_of(&edited(
        "{ length_m = 1500.0, speed_kmh = 80.0 }",
        "{ length_m = 1500.0, speed_km = 80.0 }",
    ));
    assert_names(&e, &["speed_km", "in [[network.lines]]"]);
    // And at the top level.
    let e = error_of(&format!("{PAPER_TOML}\n[waer]\nk = 1\n"));
    assert_names(&e, &["unknown field `waer`", "(in [waer])"]);
}

#[test]
fn a_transition_between_unconnected_runs_is_rejected() {
    // State 2 (line 2 A → B) ends at B; state 4 (line 3 A → B) starts at A.
    let e = error_of(&edited(
        "[0.0,  0.0,  0.9, 0.0,  0.1]",
        "[0.0, 0.0, 0.9, 0.1, 0.0]",
    ));
    assert_names(
        &e,
        &[
            "operation.transition[1][3]",
            "state 2 (ending at B)",
            "state 4 (starting at A)",
        ],
    );
}

#[test]
fn matrices_of_the_wrong_size_are_rejected() {
    let e = error_of(&edited(
        "[0.0,  0.0,  0.9, 0.0,  0.1]",
        "[0.0, 0.0, 0.9, 0.1]",
    ));
    assert_names(&e, &["operation.transition[1]", "4 entries", "expected 5"]);
}

#[test]
fn an_initial_state_that_does_not_exist_is_rejected() {
    let e = error_of(&edited("initial_state = 1", "initial_state = 6"));
    assert_names(&e, &["operation.initial_state", "= 6", "1..=5"]);
}

#[test]
fn a_missing_profile_file_is_rejected() {
    let e = error_of(&edited("wheel = \"s1002\"", "wheel = \"worn/w17.csv\""));
    assert_names(&e, &["profiles.wheel", "worn/w17.csv", "does not exist"]);
}

#[test]
fn a_chain_that_is_not_irreducible_is_accepted_with_a_warning() {
    // Line 3 is never entered from state 3 or 5 any more: states 4 and 5 form a closed
    // class that the start (state 1) still reaches, but 1 is never reached from it.
    let text = edited("[0.05, 0.05, 0.0, 0.9,  0.0]", "[0.0, 0.0, 0.0, 1.0, 0.0]");
    let text = text.replacen(
        "[0.0,  0.0,  0.1, 0.0,  0.9]",
        "[0.0, 0.0, 0.0, 0.0, 1.0]",
        1,
    );
    let s = Scenario::from_toml_str(&text, "paper.toml").unwrap();
    assert!(
        s.warnings().iter().any(|w| w.contains("not irreducible")),
        "{:?}",
        s.warnings()
    );
    assert!(!s.operation_model().is_irreducible());
    assert_eq!(s.operation_model().expected_distance_fractions(), None);
}

#[test]
fn relative_profile_paths_are_taken_from_the_scenario_directory() {
    let (_guard, dir) = crate::scratch::scratch_dir("scenario");
    std::fs::create_dir_all(dir.join("profiles")).unwrap();
    std::fs::write(dir.join("profiles/w.csv"), "y_mm,z_mm\n").unwrap();
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        edited("wheel = \"s1002\"", "wheel = \"profiles/w.csv\""),
    )
    .unwrap();
    let s = Scenario::load(&path).unwrap();
    assert_eq!(
        s.wheel_profile(),
        ProfileSource::File(dir.join("profiles/w.csv"))
    );
    assert_eq!(s.origin(), path.display().to_string());
    let missing = Scenario::load(&dir.join("nope.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        missing.contains("nope.toml") && missing.contains("cannot read"),
        "{missing}"
    );
}

/// The paper scenario without its own `[wear]` table, for tests that append one.
fn paper_without_wear() -> String {
    let start = PAPER_TOML
        .find("\n[wear]\n")
        .expect("paper.toml has a [wear] table");
    let end = start + 1 + PAPER_TOML[start + 1..].find("\n\n").expect("[wear] ends");
    format!("{}{}", &PAPER_TOML[..start], &PAPER_TOML[end..])
}

#[test]
fn tables_of_the_other_modules_are_read_and_checked() {
    let usfd = format!(
        "{}\n[wear]\nlaw = \"usfd\"\n\n[track]\ngauge_mm = 1432.0\n",
        paper_without_wear()
    );
    let s = Scenario::from_toml_str(&usfd, "paper.toml").unwrap();
    assert!(matches!(s.wear, crate::wear::laws::WearLawConfig::Usfd(_)));
    assert_eq!(s.track.gauge_mm, 1432.0);
    // The canonical form keeps them.
    let back = Scenario::from_toml_str(&s.to_toml_string().unwrap(), "c").unwrap();
    assert_eq!(back.hash_hex().unwrap(), s.hash_hex().unwrap());
    assert_ne!(s.hash_hex().unwrap(), Scenario::paper().hash_hex().unwrap());
    // Unknown keys and bad values are errors there too.
    let e = error_of(&format!("{PAPER_TOML}\n[track]\ngauge = 1435.0\n"));
    assert_names(&e, &["unknown field `gauge`", "[track]"]);
    let e = error_of(&format!(
        "{}\n[wear]\nlaw = \"energy\"\nk_r_mg_per_m_n = -1.0\n",
        paper_without_wear()
    ));
    assert_names(&e, &["wear.k_r_mg_per_m_n", "-1"]);
    let e = error_of(&format!("{PAPER_TOML}\n[limits]\nmin_qr_mm = -6.5\n"));
    assert_names(&e, &["limits.min_qr_mm", "-6.5"]);
}

#[test]
fn scenario_tables_reach_the_wear_to_exhaustion_study() {
    let text = format!(
        "{}\n[wear]\nlaw = \"usfd\"\n\n[limits]\nmin_qr_mm = 7.0\n\n[track]\ngauge_mm = 1432.0\n\n[dynamics]\ntime_step_s = 0.001\n",
        paper_without_wear()
    );
    let s = Scenario::from_toml_str(&text, "paper.toml").unwrap();
    let study = crate::mileage::study::Study::from_scenario(&s).unwrap();
    assert!(matches!(
        study.model.wear_law,
        crate::wear::laws::WearLawConfig::Usfd(_)
    ));
    assert_eq!(study.mileage.limits.min_qr_mm, 7.0);
    assert_eq!(study.model.track_geometry.gauge_mm, 1432.0);
    assert_eq!(study.model.section.dynamics.time_step_s, 0.001);
    assert_eq!(study.mileage.step_km, 375.0);
}

#[test]
fn a_wear_depth_bound_per_update_is_read_and_a_negative_one_rejected() {
    let on = edited(
        "# max_update_depth_mm = 0.01 ",
        "max_update_depth_mm = 0.01 ",
    );
    let s = Scenario::from_toml_str(&on, "paper.toml").unwrap();
    assert_eq!(s.sweep.max_update_depth_mm, 0.01);
    let study = crate::mileage::study::Study::from_scenario(&s).unwrap();
    assert_eq!(study.mileage.max_update_depth_mm, 0.01);
    // Off is the paper's scenario unchanged, hash included.
    assert_eq!(Scenario::paper().sweep.max_update_depth_mm, 0.0);
    let off = edited(
        "# max_update_depth_mm = 0.01 ",
        "max_update_depth_mm = 0.0 ",
    );
    let s0 = Scenario::from_toml_str(&off, "paper.toml").unwrap();
    assert_eq!(
        s0.hash_hex().unwrap(),
        Scenario::paper().hash_hex().unwrap()
    );
    let e = error_of(&edited(
        "# max_update_depth_mm = 0.01 ",
        "max_update_depth_mm = -0.1 ",
    ));
    assert_names(&e, &["sweep.max_update_depth_mm", "-0.1", "negative"]);
}

#[test]
fn an_update_error_tolerance_is_read_and_a_negative_one_rejected() {
    let line = "# update_tolerance_mm = 0.01 ";
    let s = edited_scenario(line, "update_tolerance_mm = 0.01 ");
    let study = crate::mileage::study::Study::from_scenario(&s).unwrap();
    assert_eq!(study.mileage.update_tolerance_mm, 0.01);
    assert_eq!(Scenario::paper().sweep.update_tolerance_mm, 0.0);
    let off = edited_scenario(line, "update_tolerance_mm = 0.0 ");
    assert_eq!(
        off.hash_hex().unwrap(),
        Scenario::paper().hash_hex().unwrap()
    );
    let e = error_of(&edited(line, "update_tolerance_mm = -0.01 "));
    assert_names(&e, &["sweep.update_tolerance_mm", "-0.01", "negative"]);
}

#[test]
fn a_load_reuse_tolerance_is_read_and_a_negative_one_rejected() {
    let line = "# reuse_tolerance_mm = 0.0 ";
    let s = edited_scenario(line, "reuse_tolerance_mm = 0.05 ");
    let study = crate::mileage::study::Study::from_scenario(&s).unwrap();
    assert_eq!(study.mileage.reuse_tolerance_mm, 0.05);
    assert_ne!(s.hash_hex().unwrap(), Scenario::paper().hash_hex().unwrap());
    // Absent is the library's default, and writing the default is the same scenario.
    let default = crate::mileage::MileageSettings::default().reuse_tolerance_mm;
    assert_eq!(Scenario::paper().sweep.reuse_tolerance_mm, default);
    let same = Scenario::from_toml_str(
        &edited(line, &format!("reuse_tolerance_mm = {default} ")),
        "paper.toml",
    )
    .unwrap();
    assert_eq!(
        same.hash_hex().unwrap(),
        Scenario::paper().hash_hex().unwrap()
    );
    // `scenario show --full` prints it (and the update knobs) at the defaults too.
    let full = Scenario::paper().to_full_toml_string().unwrap();
    for key in [
        "\nreuse_tolerance_mm = 0.1\n",
        "\nmax_update_depth_mm = 0.0\n",
        "\nupdate_tolerance_mm = 0.0\n",
    ] {
        assert!(full.contains(key), "{key} missing from {full}");
    }
    assert_eq!(
        Scenario::from_toml_str(&full, "full.toml")
            .unwrap()
            .hash_hex()
            .unwrap(),
        Scenario::paper().hash_hex().unwrap()
    );
    let own = s.to_full_toml_string().unwrap();
    assert_eq!(own.matches("reuse_tolerance_mm").count(), 1, "{own}");
    // 0 is the naive loop, allowed.
    let naive = edited_scenario(line, "reuse_tolerance_mm = 0.0 ");
    assert_eq!(
        crate::mileage::study::Study::from_scenario(&naive)
            .unwrap()
            .mileage
            .reuse_tolerance_mm,
        0.0
    );
    let e = error_of(&edited(line, "reuse_tolerance_mm = -0.05 "));
    assert_names(&e, &["sweep.reuse_tolerance_mm", "-0.05", "negative"]);
    let e = error_of(&edited(line, "reuse_tolerance_mm = nan "));
    assert_names(&e, &["sweep.reuse_tolerance_mm", "NaN"]);
}

#[test]
fn a_jacobian_reuse_time_is_read_and_a_negative_one_rejected() {
    let s = Scenario::from_toml_str(
        &format!("{PAPER_TOML}\n[dynamics]\njacobian_refresh_s = 0.0\n"),
        "paper.toml",
    )
    .unwrap();
    let study = crate::mileage::study::Study::from_scenario(&s).unwrap();
    assert_eq!(study.model.section.dynamics.jacobian_refresh_s, 0.0);
    assert_eq!(Scenario::paper().dynamics.jacobian_refresh_s, 0.02);
    let e = error_of(&format!(
        "{PAPER_TOML}\n[dynamics]\njacobian_refresh_s = -0.01\n"
    ));
    assert_names(&e, &["dynamics.jacobian_refresh_s", "-0.01"]);
}

#[test]
fn a_smoothing_table_is_read_and_checked_and_left_out_of_the_hash_at_its_defaults() {
    let paper = Scenario::paper();
    let wide = Scenario::from_toml_str(
        &format!("{PAPER_TOML}\n[smoothing]\nspline_length_mm = 8.0\n"),
        "paper.toml",
    )
    .unwrap();
    let study = crate::mileage::study::Study::from_scenario(&wide).unwrap();
    assert_eq!(study.mileage.smoothing.spline_length_mm, 8.0);
    assert_eq!(study.mileage.smoothing.max_rounds, 8);
    assert_ne!(
        wide.physics_hash_hex().unwrap(),
        paper.physics_hash_hex().unwrap()
    );
    let back = Scenario::from_toml_str(&wide.to_toml_string().unwrap(), "c").unwrap();
    assert_eq!(back.smoothing, wide.smoothing);
    // Written out at its defaults it is the scenario of before the table existed: the
    // canonical form has no [smoothing].
    let defaults = Scenario::from_toml_str(
        &format!("{PAPER_TOML}\n[smoothing]\nspline_length_mm = 4.0\nmax_rounds = 8\n"),
        "paper.toml",
    )
    .unwrap();
    assert!(!paper.to_toml_string().unwrap().contains("smoothing"));
    assert_eq!(defaults.hash_hex().unwrap(), paper.hash_hex().unwrap());
    // `scenario show --full` still prints it, and reads back to the same scenario.
    let full = paper.to_full_toml_string().unwrap();
    assert!(
        full.contains("\n[smoothing]\nspline_length_mm = 4.0\n"),
        "{full}"
    );
    let full_back = Scenario::from_toml_str(&full, "full.toml").unwrap();
    assert_eq!(full_back.hash_hex().unwrap(), paper.hash_hex().unwrap());
    let cases = [
        (
            "spline_length_mm = -1.0",
            "smoothing.spline_length_mm",
            "-1",
        ),
        (
            "spline_length_mm = nan",
            "smoothing.spline_length_mm",
            "NaN",
        ),
        ("max_rounds = 0", "smoothing.max_rounds", "0"),
        ("max_push_sweeps = 0", "smoothing.max_push_sweeps", "0"),
        (
            "curvature_tolerance_per_mm = -0.001",
            "smoothing.curvature_tolerance_per_mm",
            "-0.001",
        ),
    ];
    assert_table_rejects("smoothing", &cases, "spline_lenght_mm");
}

/// Each `(line, key, value)` in a `[table]` added to the paper scenario is an error
/// naming the key and the value; an unknown `typo` key is one naming it and the table.
fn assert_table_rejects(table: &str, cases: &[(&str, &str, &str)], typo: &str) {
    for (line, key, value) in cases {
        let e = error_of(&format!("{PAPER_TOML}\n[{table}]\n{line}\n"));
        assert_names(&e, &[key, value]);
    }
    let e = error_of(&format!("{PAPER_TOML}\n[{table}]\n{typo} = 4.0\n"));
    let (unknown, header) = (format!("unknown field `{typo}`"), format!("[{table}]"));
    assert_names(&e, &[unknown.as_str(), header.as_str()]);
}

#[test]
fn a_contact_table_is_read_and_checked_and_left_out_of_the_hash_at_its_defaults() {
    let paper = Scenario::paper();
    let hertz = Scenario::from_toml_str(
        &format!("{PAPER_TOML}\n[contact]\nconformal_penetration_share = 0.0\n"),
        "paper.toml",
    )
    .unwrap();
    let study = crate::mileage::study::Study::from_scenario(&hertz).unwrap();
    assert_eq!(study.model.table.conformal_penetration_share, 0.0);
    assert_eq!(study.model.table.reference_load_n, 56_000.0);
    // The table step is the [contact] default; the rest stay the library's.
    assert_eq!(study.model.table.step_mm, 0.1);
    assert_eq!(study.model.table.first_shift_mm, -12.0);
    let coarse = Scenario::from_toml_str(
        &format!("{PAPER_TOML}\n[contact]\ntable_step_mm = 0.2\n"),
        "paper.toml",
    )
    .unwrap();
    let coarse_study = crate::mileage::study::Study::from_scenario(&coarse).unwrap();
    assert_eq!(coarse_study.model.table.step_mm, 0.2);
    assert_eq!(coarse_study.model.table.conformal_penetration_share, 0.55);
    assert_ne!(
        coarse.physics_hash_hex().unwrap(),
        paper.physics_hash_hex().unwrap()
    );
    let written = Scenario::from_toml_str(
        &format!("{PAPER_TOML}\n[contact]\ntable_step_mm = 0.1\n"),
        "paper.toml",
    )
    .unwrap();
    assert_eq!(written.hash_hex().unwrap(), paper.hash_hex().unwrap());
    assert_ne!(
        hertz.physics_hash_hex().unwrap(),
        paper.physics_hash_hex().unwrap()
    );
    let paper_study = crate::mileage::study::Study::from_scenario(&paper).unwrap();
    assert_eq!(paper_study.model.table.conformal_penetration_share, 0.55);
    let defaults = Scenario::from_toml_str(
        &format!("{PAPER_TOML}\n[contact]\nconformal_penetration_share = 0.55\n"),
        "paper.toml",
    )
    .unwrap();
    assert!(!paper.to_toml_string().unwrap().contains("[contact]"));
    assert_eq!(defaults.hash_hex().unwrap(), paper.hash_hex().unwrap());
    let full = paper.to_full_toml_string().unwrap();
    assert!(
        full.contains("\n[contact]\nconformal_penetration_share = 0.55\n"),
        "{full}"
    );
    let full_back = Scenario::from_toml_str(&full, "full.toml").unwrap();
    assert_eq!(full_back.hash_hex().unwrap(), paper.hash_hex().unwrap());
    let cases = [
        (
            "conformal_penetration_share = -0.1",
            "contact.conformal_penetration_share",
            "-0.1",
        ),
        (
            "conformal_penetration_share = 1.0",
            "contact.conformal_penetration_share",
            "1",
        ),
        ("reference_load_n = 0.0", "contact.reference_load_n", "0"),
        ("table_step_mm = 0.0", "contact.table_step_mm", "0"),
        ("table_step_mm = 2.5", "contact.table_step_mm", "2.5"),
    ];
    assert_table_rejects("contact", &cases, "conformal_share");
}

/// Writing a `[sweep]` key's default in place of its commented line (`line`) of the
/// paper scenario gives the same scenario, and `scenario show --full` prints it.
fn assert_default_is_implied(line: &str, key: &str, default: &str) {
    let paper = Scenario::paper();
    let same = edited_scenario(line, &format!("{key} = {default} "));
    assert_eq!(same.hash_hex().unwrap(), paper.hash_hex().unwrap());
    let full = paper.to_full_toml_string().unwrap();
    assert!(full.contains(&format!("\n{key} = {default}\n")), "{full}");
}

/// A `[sweep]` switch that is on by default: `key = false` in the paper scenario turns
/// it off (and changes the hash), the library and the paper scenario default to on,
/// `key = true` is implied, the full form lists it once, and `key = {bad}` is refused
/// by name.
fn assert_switch_is_on_by_default(key: &str, bad: &str, on: fn(&MileageSettings) -> bool) {
    use crate::mileage::study::Study;
    let line = format!("# {key} = false ");
    let off = edited_scenario(&line, &format!("{key} = false "));
    assert!(!on(&Study::from_scenario(&off).unwrap().mileage));
    assert_ne!(
        off.hash_hex().unwrap(),
        Scenario::paper().hash_hex().unwrap()
    );
    assert!(on(&MileageSettings::default()));
    assert!(on(&Study::from_scenario(&Scenario::paper())
        .unwrap()
        .mileage));
    assert_default_is_implied(&line, key, "true");
    let own = off.to_full_toml_string().unwrap();
    assert_eq!(own.matches(key).count(), 1, "{own}");
    let e = error_of(&edited(&line, &format!("{key} = {bad} ")));
    assert_names(&e, &[key]);
}

#[test]
fn the_early_stop_against_the_mean_rate_can_be_switched_off_and_is_the_default() {
    assert_switch_is_on_by_default("early_stop_at_mean_rate", "1", |m| {
        m.early_stop_at_mean_rate
    });
}

#[test]
fn mirrored_reversed_runs_can_be_switched_off_and_are_the_default() {
    assert_switch_is_on_by_default("mirror_reversed_runs", "\"no\"", |m| m.mirror_reversed_runs);
}

#[test]
fn the_continued_sample_is_read_its_default_implied_and_a_negative_one_rejected() {
    let line = "# continued_sample_m = 0.0 ";
    let paper = Scenario::paper();
    let default = crate::mileage::WearModelSettings::default().continued_sample_m;
    assert_eq!(default, 12.5);
    assert_eq!(paper.sweep.continued_sample_m, default);
    let fresh = edited_scenario(line, "continued_sample_m = 0.0 ");
    let study = crate::mileage::study::Study::from_scenario(&fresh).unwrap();
    assert_eq!(study.model.continued_sample_m, 0.0);
    assert!(!study.model.continued());
    assert_ne!(fresh.hash_hex().unwrap(), paper.hash_hex().unwrap());
    let longer = edited_scenario(line, "continued_sample_m = 80.0 ");
    let study = crate::mileage::study::Study::from_scenario(&longer).unwrap();
    assert_eq!(study.model.continued_sample_m, 80.0);
    assert_default_is_implied(line, "continued_sample_m", "12.5");
    let full = paper.to_full_toml_string().unwrap();
    assert_eq!(
        Scenario::from_toml_str(&full, "full.toml")
            .unwrap()
            .hash_hex()
            .unwrap(),
        paper.hash_hex().unwrap()
    );
    let own = fresh.to_full_toml_string().unwrap();
    assert_eq!(own.matches("continued_sample_m").count(), 1, "{own}");
    let e = error_of(&edited(line, "continued_sample_m = -5.0 "));
    assert_names(&e, &["sweep.continued_sample_m", "-5", "negative"]);
    let e = error_of(&edited(line, "continued_sample_m = 6000.0 "));
    assert_names(&e, &["sweep.continued_sample_m", "6000", "4970"]);
}

#[test]
fn the_continued_lead_in_is_read_its_default_implied_and_a_bad_one_rejected() {
    let line = "# continued_lead_in_m = 0.0 ";
    let paper = Scenario::paper();
    let default = crate::mileage::WearModelSettings::default().continued_lead_in_m;
    assert_eq!(default, 5.0);
    assert_eq!(paper.sweep.continued_lead_in_m, default);
    let none = edited_scenario(line, "continued_lead_in_m = 0.0 ");
    let study = crate::mileage::study::Study::from_scenario(&none).unwrap();
    assert_eq!(study.model.continued_lead_in_m, 0.0);
    assert_ne!(none.hash_hex().unwrap(), paper.hash_hex().unwrap());
    assert_default_is_implied(line, "continued_lead_in_m", "5.0");
    let e = error_of(&edited(line, "continued_lead_in_m = -2.0 "));
    assert_names(&e, &["sweep.continued_lead_in_m", "-2", "negative"]);
    // The lead-in and the sample together must fit on the kind's track.
    let e = error_of(&edited(line, "continued_lead_in_m = 4960.0 "));
    assert_names(&e, &["sweep.continued_sample_m", "4960", "4970"]);
}

#[test]
fn the_lead_in_time_step_is_read_its_default_implied_and_a_bad_one_rejected() {
    let line = "# continued_lead_in_time_step_s = 0.00125 ";
    let paper = Scenario::paper();
    let default = crate::mileage::WearModelSettings::default().continued_lead_in_time_step_s;
    assert_eq!(default, 5e-3);
    assert_eq!(paper.sweep.continued_lead_in_time_step_s, default);
    let fine = edited_scenario(line, "continued_lead_in_time_step_s = 0.00125 ");
    let study = crate::mileage::study::Study::from_scenario(&fine).unwrap();
    assert_eq!(study.model.continued_lead_in_time_step_s, 1.25e-3);
    assert_ne!(fine.hash_hex().unwrap(), paper.hash_hex().unwrap());
    assert_default_is_implied(line, "continued_lead_in_time_step_s", "0.005");
    for (bad, shown, why) in [
        ("0.0", "= 0", "positive"),
        ("-0.001", "-0.001", "negative"),
        ("0.02", "0.02", "0.01"),
    ] {
        let e = error_of(&edited(
            line,
            &format!("continued_lead_in_time_step_s = {bad} "),
        ));
        assert_names(&e, &["sweep.continued_lead_in_time_step_s", shown, why]);
    }
}

#[test]
fn the_table_midpoint_tolerance_is_read_and_a_bad_one_rejected() {
    // The paper's [contact] table is commented out whole: open it with the key.
    let with = |value: &str| {
        edited("# [contact]\n", "[contact]\n").replacen(
            "# table_midpoint_tolerance_mm = 0.5 ",
            &format!("table_midpoint_tolerance_mm = {value} "),
            1,
        )
    };
    let paper = Scenario::paper();
    assert_eq!(paper.contact.table_midpoint_tolerance_mm, 0.5);
    let exact = Scenario::from_toml_str(&with("0.0"), "paper.toml").unwrap();
    let study = crate::mileage::study::Study::from_scenario(&exact).unwrap();
    assert_eq!(study.model.table.midpoint_tolerance_mm, 0.0);
    let study = crate::mileage::study::Study::from_scenario(&paper).unwrap();
    assert_eq!(study.model.table.midpoint_tolerance_mm, 0.5);
    assert_ne!(exact.hash_hex().unwrap(), paper.hash_hex().unwrap());
    for bad in ["-0.1", "1.5"] {
        let e = error_of(&with(bad));
        assert_names(&e, &["table_midpoint_tolerance_mm", bad]);
    }
}
