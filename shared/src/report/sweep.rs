//! The report of a sweep directory: reads what the runner wrote (plan, scenario,
//! journal, and `optimum.json` of a search by `wheelwear optimize`) and maps it onto
//! the figure inputs. What a directory does not hold is listed as "not available" with
//! the reason, never invented.

use std::path::Path;

use super::{
    Input, Marginals, OperationTrace, PathOverlay, ProfileBand, ProfileSequence, ReportError,
    ReportFiles, ReportInputs, ReportSettings, ReportSummary, SampleCounts, grids_from_fields,
    write_report,
};
use crate::mileage::run::coarse_update_depth_mm;
use crate::network::semi_markov::OperationProcess;
use crate::protocol::SampleRecord;
use crate::scenario::Scenario;
use crate::sweep::optimize::{OPTIMUM_JSON, OptimumFile};
use crate::sweep::{SweepPlan, files, output, same_point};

/// At most this many grid points get a marginal density (the figure stays legible).
const MAX_MARGINALS: usize = 4;

fn invalid(field: &str, message: impl ToString) -> ReportError {
    ReportError::InvalidData {
        figure: "sweep",
        field: field.to_string(),
        message: message.to_string(),
    }
}

/// Renders the report of the sweep in `dir` into `dir/report/`.
pub fn write_sweep_report(dir: &Path) -> Result<ReportFiles, ReportError> {
    let inputs = inputs_from_sweep(dir)?;
    write_report(&dir.join("report"), &inputs)
}

/// The report inputs of the sweep in `dir`.
pub fn inputs_from_sweep(dir: &Path) -> Result<ReportInputs, ReportError> {
    let plan = SweepPlan::load(dir).map_err(|e| invalid(files::PLAN, e))?;
    let records: Vec<SampleRecord> = crate::journal::read(&dir.join(files::JOURNAL))
        .map_err(|e| invalid(files::JOURNAL, e))?
        .records;
    let fields = output::fields(&plan, &records);
    let search = if dir.join(OPTIMUM_JSON).exists() {
        Some(OptimumFile::load(dir).map_err(|e| invalid(OPTIMUM_JSON, e))?)
    } else {
        None
    };
    // The maps show a rectangular grid: this directory's, else that of the sweep the
    // search started from; a search's own points (crosses of difference stencils) are
    // drawn as its path, not as cells.
    let (map_source, map_fields) = map_fields(dir, &plan, &fields, search.as_ref())?;

    let best = map_fields
        .iter()
        .filter_map(|p| p.mean_mu_km.map(|m| (m, p)))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let optimum = match &search {
        Some(f) => Some(super::OptimumSummary {
            s_x_mn_per_m: f.optimum.stiffness_mn_per_m[0],
            s_y_mn_per_m: f.optimum.stiffness_mn_per_m[1],
            mean_km: f.optimum.mean_km,
            standard_error_km: f.optimum.standard_error_km.unwrap_or(f64::NAN),
            deviation_km: f.optimum.deviation_km.unwrap_or(f64::NAN),
        }),
        None => best.map(|(m, p)| super::OptimumSummary {
            s_x_mn_per_m: p.s_x_n_per_m * 1e-6,
            s_y_mn_per_m: p.s_y_n_per_m * 1e-6,
            mean_km: m,
            standard_error_km: p.standard_error_km.unwrap_or(f64::NAN),
            deviation_km: p.deviation_mu_km.unwrap_or(f64::NAN),
        }),
    };
    let trace_km = optimum.as_ref().map_or(24_000.0, |o| o.mean_km);
    let overlay = PathOverlay {
        path: search.as_ref().map_or_else(Vec::new, |f| {
            f.path
                .iter()
                .map(|q| {
                    (
                        q.estimate.stiffness_mn_per_m[0],
                        q.estimate.stiffness_mn_per_m[1],
                    )
                })
                .collect()
        }),
        optimum: optimum.as_ref().map(|o| (o.s_x_mn_per_m, o.s_y_mn_per_m)),
    };
    let (mean, deviation, governing) = if map_fields.is_empty() {
        let why = "no rectangular (s_x, s_y) grid in this directory; run `wheelwear sweep` \
                   first and pass it with `optimize --from-sweep`";
        (
            Input::Missing(why.into()),
            Input::Missing(why.into()),
            Input::Missing(why.into()),
        )
    } else {
        let (m, d, g) = grids_from_fields(&map_fields);
        (Input::Present(m), Input::Present(d), Input::Present(g))
    };
    let fields = if map_fields.is_empty() {
        fields
    } else {
        map_fields
    };

    let mut marginal_points: Vec<((f64, f64), Vec<f64>)> = Vec::new();
    let step = fields.len().div_ceil(MAX_MARGINALS).max(1);
    for p in fields.iter().step_by(step) {
        let mus: Vec<f64> = records
            .iter()
            .filter(|r| r.grid_index == p.grid_index)
            .filter_map(|r| r.outcome.as_ref().ok().map(|s| s.mu_km))
            .collect();
        if mus.len() >= 2 {
            marginal_points.push(((p.s_x_n_per_m * 1e-6, p.s_y_n_per_m * 1e-6), mus));
        }
    }
    let marginals = if marginal_points.is_empty() {
        Input::Missing("fewer than two samples at every grid point".into())
    } else {
        Input::Present(Marginals {
            points: marginal_points,
        })
    };

    let band = profile_band(&records);
    let scenario = Scenario::load(&dir.join(files::SCENARIO));
    let operation = match &scenario {
        Ok(s) => operation_trace(s, plan.first_seed, trace_km),
        Err(_) => Input::Missing("the sweep's scenario.toml is not a physics scenario".into()),
    };

    let samples = records.iter().filter(|r| r.outcome.is_ok()).count();
    let failed = fields.iter().map(|p| p.failed).sum();
    let mut scenario_table = vec![
        (
            "grid (s_x × s_y)".into(),
            if plan.rectangular_grid().is_empty() {
                format!("none; {} explicit points", plan.points.len())
            } else {
                format!("{} × {}", plan.s_x_n_per_m.len(), plan.s_y_n_per_m.len())
            },
        ),
        ("seeds per grid point".into(), plan.seeds.to_string()),
        (
            "snapshot distances, km".into(),
            format!("{:?}", plan.snapshot_distances_km),
        ),
    ];
    if let Ok(s) = &scenario {
        scenario_table.push(("wear step ΔS, km".into(), s.sweep.wear_step_km.to_string()));
        scenario_table.push(("profile updates".into(), updates_label(&s.sweep)));
        scenario_table.push(("section loads reused".into(), reuse_label(&s.sweep)));
        scenario_table.push((
            "states of the operation process".into(),
            s.operation.states.len().to_string(),
        ));
    }
    if let Some(f) = &search {
        scenario_table.push((
            "search: start s_0, MN/m".into(),
            format!("({:.4}, {:.4})", f.start_mn_per_m[0], f.start_mn_per_m[1]),
        ));
        scenario_table.push((
            "search: Δs, h, tolerance, MN/m".into(),
            format!(
                "{}, {}, {}",
                f.settings.step_mn_per_m,
                f.settings.difference_mn_per_m,
                f.settings.min_step_mn_per_m
            ),
        ));
        scenario_table.push((
            "search: common seeds".into(),
            format!("{}..{}", f.first_seed, f.first_seed + f.seeds),
        ));
    }
    let summary = ReportSummary {
        scenario_name: dir.display().to_string(),
        scenario_hash: plan.scenario_hash.clone(),
        optimum,
        counts: Some(SampleCounts {
            grid_points: fields.len(),
            seeds: plan.seeds as usize,
            samples,
            failed,
        }),
        scenario_table,
        notes: {
            let mut n = notes(search.as_ref(), &map_source);
            if let Some(w) = scenario.as_ref().ok().and_then(coarse_updates_note) {
                n.push(w);
            }
            n
        },
    };
    Ok(ReportInputs {
        summary,
        operation,
        profiles: profile_sequence(&plan, &records),
        band,
        mean_field: mean,
        deviation_field: deviation,
        overlay,
        marginals,
        governing,
        settings: ReportSettings::default(),
    })
}

/// Where the maps come from and their fields: the rectangular grid of `dir`, else that
/// of the search's `--from-sweep` directory, else none.
fn map_fields(
    dir: &Path,
    plan: &SweepPlan,
    fields: &[output::PointFields],
    search: Option<&OptimumFile>,
) -> Result<(String, Vec<output::PointFields>), ReportError> {
    let on_grid = |plan: &SweepPlan, fields: &[output::PointFields]| -> Vec<output::PointFields> {
        let grid = plan.rectangular_grid();
        fields
            .iter()
            .filter(|f| {
                grid.iter().any(|g| {
                    same_point(
                        *g,
                        crate::protocol::Stiffness {
                            s_x_n_per_m: f.s_x_n_per_m,
                            s_y_n_per_m: f.s_y_n_per_m,
                        },
                    )
                })
            })
            .cloned()
            .collect()
    };
    let own = on_grid(plan, fields);
    if !own.is_empty() {
        return Ok((dir.display().to_string(), own));
    }
    let Some(src) = search.and_then(|f| f.from_sweep.as_ref()) else {
        return Ok((String::new(), Vec::new()));
    };
    let src_plan = SweepPlan::load(src).map_err(|e| invalid("optimum.json: from_sweep", e))?;
    let src_records: Vec<SampleRecord> = crate::journal::read(&src.join(files::JOURNAL))
        .map_err(|e| invalid("optimum.json: from_sweep", e))?
        .records;
    let src_fields = output::fields(&src_plan, &src_records);
    Ok((src.display().to_string(), on_grid(&src_plan, &src_fields)))
}

/// How the sweep's realizations update the profiles within a wear step.
fn updates_label(sweep: &crate::scenario::SweepSpec) -> String {
    if sweep.update_tolerance_mm > 0.0 {
        format!(
            "error-controlled, {} mm per update",
            sweep.update_tolerance_mm
        )
    } else if sweep.max_update_depth_mm > 0.0 {
        format!(
            "at most {} mm deep each (loads recomputed)",
            sweep.max_update_depth_mm
        )
    } else {
        "one per step (the paper's plain loop)".into()
    }
}

/// When the sweep's realizations reuse a section kind's wear loads from an earlier step.
fn reuse_label(sweep: &crate::scenario::SweepSpec) -> String {
    let tol = sweep.reuse_tolerance_mm;
    if tol == 0.0 {
        "never: every load computed in every step".into()
    } else if sweep.update_tolerance_mm > 0.0 || sweep.max_update_depth_mm > 0.0 {
        "never: every update computes its loads on its own profiles".into()
    } else {
        format!(
            "while the profiles have moved less than {tol} mm since they were computed, \
             at the rate they moved before"
        )
    }
}

/// A caution for the report when the sweep's profile updates may be too coarse for μ
/// to be converged in their length (plain steps, whose depth the settings do not fix,
/// or a depth bound coarser than [`coarse_update_depth_mm`] for the scenario's
/// smoothing spline); `None` when they are not. The samples do not record how deep
/// their updates went, so this judges the settings.
fn coarse_updates_note(scenario: &Scenario) -> Option<String> {
    let sweep = &scenario.sweep;
    let spline = scenario.smoothing.spline_length_mm;
    let fine = coarse_update_depth_mm(spline);
    let bound = sweep.max_update_depth_mm;
    if sweep.update_tolerance_mm > 0.0 || (bound > 0.0 && bound <= fine) {
        return None;
    }
    let how = if bound > 0.0 {
        format!("updates up to {bound} mm deep")
    } else {
        format!("one profile update per {} km step", sweep.wear_step_km)
    };
    let measured = if fine > 0.1 {
        "the built-in paper study's 1500 km steps (1.3-1.8 mm deep) are 6.7 % short of \
         0.1 mm updates, its 375 km steps (up to 0.66 mm) within 0.3 %"
    } else {
        "with this spline the paper study was a third or more short"
    };
    Some(format!(
        "Numerics: the realizations wore their profiles in {how}, without error control. \
         With the {spline} mm smoothing spline, updates deeper than {fine} mm along the \
         profile normal can leave μ short of the value that shorter updates converge to \
         ({measured}; docs/measurements.md, \"Smoothing length\" and \"Step size \
         matters on tight curves\"). `wheelwear simulate --scenario FILE --seed K` \
         prints how deep a realization's updates went; before reading an optimum off \
         these maps, check it with a shorter sweep.wear_step_km, \
         sweep.update_tolerance_mm = 0.01 or sweep.max_update_depth_mm = 0.1."
    ))
}

/// The key remarks of `index.html`: what the marked optimum is, the stop reason and the
/// eq 23 region.
fn notes(search: Option<&OptimumFile>, map_source: &str) -> Vec<String> {
    let Some(f) = search else {
        return vec![
            "The optimum marked is the best grid point of the sweep (no gradient path: run \
             `wheelwear optimize --from-sweep` on this directory for one)."
                .into(),
        ];
    };
    let mut n = vec![format!(
        "Optimum s* of the gradient search (eq 11 on M = Eμ, eq 22): {} accepted points, \
         {} points evaluated with {} common seeds each, stop: {:?}.",
        f.path.len(),
        f.points_evaluated,
        f.seeds,
        f.stop
    )];
    if !map_source.is_empty() {
        n.push(format!("Maps: the sweep grid of {map_source}."));
    }
    if let Some(r) = &f.region {
        n.push(format!(
            "Eq 23 region (ε = {} %, over the {}): {} points with M ≥ {:.0} km (max M {:.0} km).",
            r.epsilon * 100.0,
            r.source,
            r.points.len(),
            r.threshold_km,
            r.max_mean_km
        ));
        if let Some(p) = r.lowest_deviation {
            n.push(format!(
                "Lowest D in the region: s = ({:.4}, {:.4}) MN/m, M = {:.0} km, D = {} km.",
                p.stiffness_mn_per_m[0],
                p.stiffness_mn_per_m[1],
                p.mean_km,
                p.deviation_km.map_or("-".into(), |d| format!("{d:.0}"))
            ));
        }
    }
    n
}

/// Fig. 8: the profiles of the leading wheelset's right wheel (index 1) of the first
/// seed at the first snapshot point, every profile its sample holds, by distance (the
/// physics realizer adds every wear step's profiles to that seed's sample).
fn profile_sequence(plan: &SweepPlan, records: &[SampleRecord]) -> Input<ProfileSequence> {
    let Some(at) = plan.snapshot_points.first() else {
        return Input::Missing("the sweep has no snapshot grid point".into());
    };
    let sample = records
        .iter()
        .filter(|r| r.seed == plan.first_seed && same_point(r.stiffness, *at))
        .find_map(|r| r.outcome.as_ref().ok());
    let Some(sample) = sample else {
        return Input::Missing(format!(
            "no successful realization of seed {} at the snapshot point ({}, {}) MN/m",
            plan.first_seed,
            at.s_x_n_per_m * 1e-6,
            at.s_y_n_per_m * 1e-6
        ));
    };
    let mut snaps: Vec<_> = sample
        .snapshots
        .iter()
        .filter(|q| q.radius_mm.len() > 1 && q.y_mm.len() == q.radius_mm[1].len())
        .collect();
    snaps.sort_by(|a, b| a.distance_km.total_cmp(&b.distance_km));
    snaps.dedup_by(|a, b| a.distance_km == b.distance_km);
    if snaps.len() < 2 {
        return Input::Missing(
            "the realization at the snapshot point holds fewer than two profiles".into(),
        );
    }
    let y = snaps[0].y_mm.clone();
    Input::Present(ProfileSequence {
        steps: snaps
            .iter()
            .filter(|q| q.y_mm == y)
            .map(|q| (q.distance_km, q.radius_mm[1].clone()))
            .collect(),
        y_mm: y,
        wheel: format!(
            "ws 1 right, seed {}, s = ({}, {}) MN/m",
            plan.first_seed,
            short(at.s_x_n_per_m * 1e-6),
            short(at.s_y_n_per_m * 1e-6)
        ),
    })
}

/// `v` with at most three decimals and no trailing zeros.
fn short(v: f64) -> String {
    let t = format!("{v:.3}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Fig. 9: the leading wheelset's right wheel (index 1) at the first snapshot distance,
/// one curve per realization that reached it.
fn profile_band(records: &[SampleRecord]) -> Input<ProfileBand> {
    let mut band: Option<ProfileBand> = None;
    for s in records.iter().filter_map(|r| r.outcome.as_ref().ok()) {
        let Some(snap) = s.snapshots.first() else {
            continue;
        };
        let Some(radius) = snap.radius_mm.get(1) else {
            continue;
        };
        let b = band.get_or_insert_with(|| ProfileBand {
            y_mm: snap.y_mm.clone(),
            realizations: Vec::new(),
            distance_km: snap.distance_km,
        });
        if b.distance_km == snap.distance_km && radius.len() == b.y_mm.len() {
            b.realizations.push(radius.clone());
        }
    }
    match band {
        Some(b) if b.realizations.len() >= 2 => Input::Present(b),
        _ => Input::Missing(
            "fewer than two realizations reached the snapshot distance at the snapshot grid point"
                .into(),
        ),
    }
}

/// Fig. 7: the operation process of the sweep's first seed over `distance_km`.
fn operation_trace(s: &Scenario, seed: u64, distance_km: f64) -> Input<OperationTrace> {
    let model = s.operation_model();
    let states = (1..=model.states().len() as u32).collect();
    let mut process = OperationProcess::new(model, seed).with_trace();
    process.run(distance_km * 1e3);
    let runs = process
        .trace()
        .iter()
        .map(|v| (v.state as u32, v.start_m * 1e-3, v.end_m * 1e-3))
        .collect();
    Input::Present(OperationTrace { states, runs })
}

#[cfg(test)]
mod tests {
    use super::super::testkit::{data_polylines, parse_xml, png_dimensions, scratch};
    use super::*;
    use crate::mileage::optimize::Rectangle;
    use crate::sweep::optimize::{
        DirPoints, StochasticSettings, maximize_expected, run_pending_in_process,
    };
    use crate::sweep::{RealizerConfig, SweepSpec, TrivialRealizer};

    #[test]
    fn the_report_cautions_against_coarse_profile_updates_and_only_against_them() {
        let paper = Scenario::paper();
        let plain = paper.sweep.clone();
        let n = coarse_updates_note(&paper).expect("plain steps may be coarse");
        assert!(
            n.contains("one profile update per 375 km step")
                && n.contains("4 mm smoothing spline, updates deeper than 0.7 mm"),
            "{n}"
        );
        assert_eq!(
            updates_label(&plain),
            "one per step (the paper's plain loop)"
        );
        assert!(
            reuse_label(&plain).contains("0.1 mm"),
            "{}",
            reuse_label(&plain)
        );
        let mut naive = plain.clone();
        naive.reuse_tolerance_mm = 0.0;
        assert!(reuse_label(&naive).starts_with("never"));
        let with = |sweep: &crate::scenario::SweepSpec, spline_length_mm: f64| {
            let mut s = paper.clone();
            s.sweep = sweep.clone();
            s.smoothing.spline_length_mm = spline_length_mm;
            coarse_updates_note(&s)
        };
        let mut bounded = plain.clone();
        bounded.max_update_depth_mm = 0.4;
        assert_eq!(with(&bounded, 4.0), None);
        let n = with(&bounded, 2.0).expect("0.4 mm is coarse for a 2 mm spline");
        assert!(
            n.contains("updates up to 0.4 mm deep") && n.contains("deeper than 0.05 mm"),
            "{n}"
        );
        bounded.max_update_depth_mm = 0.8;
        assert!(with(&bounded, 4.0).is_some());
        bounded.max_update_depth_mm = 0.01;
        assert_eq!(with(&bounded, 2.0), None);
        assert!(updates_label(&bounded).contains("0.01 mm"));
        assert!(reuse_label(&bounded).starts_with("never"));
        let mut controlled = plain.clone();
        controlled.update_tolerance_mm = 0.01;
        assert_eq!(with(&controlled, 2.0), None);
        assert!(updates_label(&controlled).starts_with("error-controlled"));
    }

    /// A 3 × 3 trivial sweep with 4 seeds in `dir`, then a search over the same
    /// directory (its grid is the maps' grid) with its `optimum.json`.
    fn sweep_and_search(dir: &Path) -> OptimumFile {
        let r = TrivialRealizer {
            optimum: crate::protocol::Stiffness {
                s_x_n_per_m: 1.5e6,
                s_y_n_per_m: 2.5e6,
            },
            ..TrivialRealizer::default()
        };
        let mut spec = SweepSpec::builtin("trivial").expect("built-in");
        spec.realizer = RealizerConfig::Trivial(r.clone());
        spec.s_x.n = 3;
        spec.s_y.n = 3;
        spec.seeds = 4;
        let plan = spec.plan();
        plan.store(dir).expect("plan");
        std::fs::write(dir.join(files::SCENARIO), spec.to_toml()).expect("scenario");
        let mut ran = Vec::new();
        run_pending_in_process(&r, &mut ran, dir, &plan).expect("sweep");
        let domain = Rectangle {
            sx_min_mn_per_m: 0.2,
            sx_max_mn_per_m: 5.0,
            sy_min_mn_per_m: 0.2,
            sy_max_mn_per_m: 5.0,
        };
        let settings = StochasticSettings::for_domain(&domain);
        let mut points = DirPoints {
            dir: dir.to_path_buf(),
            known: plan.rectangular_grid(),
            plan,
            reusable: Vec::new(),
            run: |d: &Path, p: &SweepPlan| run_pending_in_process(&r, &mut ran, d, p),
        };
        let res = maximize_expected(&domain, [4.0, 0.5], &settings, |b| points.evaluate(b))
            .expect("search");
        let file = OptimumFile {
            scenario_hash: points.plan.scenario_hash.clone(),
            domain_mn_per_m: domain,
            start_mn_per_m: [4.0, 0.5],
            settings,
            first_seed: 0,
            seeds: 4,
            from_sweep: None,
            optimum: res.optimum,
            stop: res.stop,
            points_evaluated: res.points_evaluated,
            path: res.path,
            region: None,
        };
        file.store(dir).expect("optimum.json");
        file
    }

    #[test]
    fn report_of_a_search_draws_its_path_profiles_and_key_numbers() {
        let (_dir, dir) = scratch("sweep-search");
        let f = sweep_and_search(&dir);
        let files = write_sweep_report(&dir).expect("report");
        let out = dir.join("report");
        // Every figure but Fig. 7 (the trivial realizer has no operation process).
        for st in files
            .figures
            .iter()
            .filter(|st| st.stem != "fig7_operation")
        {
            let super::super::FigureOutcome::Rendered(ff) = &st.outcome else {
                panic!("{} not rendered: {:?}", st.stem, st.outcome);
            };
            let png = std::fs::read(&ff.png).expect("png");
            assert_eq!(png_dimensions(&png), Ok((900, 600)), "{}", st.stem);
            parse_xml(&std::fs::read_to_string(&ff.svg).expect("svg")).expect("svg xml");
        }
        // Fig. 8: every profile of seed 0 at the snapshot point (centre, 2.6 MN/m),
        // m curves and m − 1 radius decrements.
        let plan = SweepPlan::load(&dir).expect("plan");
        let records: Vec<SampleRecord> = crate::journal::read(&dir.join(files::JOURNAL))
            .expect("journal")
            .records;
        let centre = plan.snapshot_points[0];
        let m = records
            .iter()
            .find(|r| r.seed == 0 && same_point(r.stiffness, centre))
            .and_then(|r| r.outcome.as_ref().ok())
            .expect("seed 0 at the centre")
            .snapshots
            .len();
        assert!(m >= 2, "{m}");
        let fig8 = std::fs::read_to_string(out.join("fig8_profiles.svg")).expect("fig8");
        assert_eq!(data_polylines(&parse_xml(&fig8).expect("xml")), 2 * m - 1);
        // Fig. 10: one path polyline; its cells are the 9 grid points only, none of the
        // search's stencil points.
        let map = std::fs::read_to_string(out.join("fig10_mean.svg")).expect("map");
        assert_eq!(data_polylines(&parse_xml(&map).expect("xml")), 1);
        let inputs = inputs_from_sweep(&dir).expect("inputs");
        let Input::Present(mean) = &inputs.mean_field else {
            panic!("no map")
        };
        assert_eq!(mean.values.len() * mean.values[0].len(), 9);
        assert!(mean.sx_mn_per_m.iter().all(|v| *v > 0.0));
        assert_eq!(inputs.overlay.path.len(), f.path.len());
        // index.html: the optimum's numbers as the search found them.
        let html = std::fs::read_to_string(&files.index_html).expect("html");
        let o = f.optimum.stiffness_mn_per_m;
        assert!(
            html.contains(&format!("({:.3}, {:.3}) MN/m", o[0], o[1])),
            "{html}"
        );
        assert!(html.contains("Optimum s* of the gradient search"), "{html}");
    }
}
