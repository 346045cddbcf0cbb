//! `wheelwear optimize`: the gradient method of eq 11 over the stiffness domain E.
//! Without `--line`, M(s) = Eμ(s) of the scenario's stochastic operation (eq 22), every
//! evaluation point a set of jobs of the sweep runner in DIR (see
//! `wheelwear::sweep::optimize`); with `--line`, each evaluation the mean of
//! wear-to-exhaustion runs on the line over `--seeds` irregularity seeds (default one).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use wheelwear::mileage::optimize::{OptimizeSettings, Rectangle, coarse_grid, maximize};
use wheelwear::protocol::{SampleRecord, Stiffness};
use wheelwear::scenario::Scenario;
use wheelwear::sweep::lock::LockFile;
use wheelwear::sweep::optimize::{
    DirPoints, OptimumFile, RegionPoint, StochasticSettings, maximize_expected, region_eq23,
    runner_stiffness,
};
use wheelwear::sweep::output;
use wheelwear::sweep::{self as runner, SweepError, SweepPlan, SweepSpec, files, write_atomic};

use crate::simulate::{LineArgs, load};
use crate::sweep::{RunArgs, is_runner_spec, run_plan};

#[derive(Args)]
pub struct OptimizeArgs {
    /// Scenario (as for `sweep`): a scenario TOML file, the built-in `paper`, or a
    /// runner spec (`trivial`, a TOML file with a `[realizer]` table).
    #[arg(value_name = "SCENARIO", default_value = "paper")]
    pub target: String,
    /// Directory of the search (journal, plan, fields, optimum.json, report); an
    /// existing one resumes without re-running any journaled job.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunArgs,
    /// Common seeds per evaluation point (overrides the scenario); with --line, the
    /// irregularity seeds `--seed` .. `--seed` + K − 1 whose runs' mean mileage is M
    /// (default 1: one run per point).
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Start point s_x,s_y in MN/m (default: the reference stiffness, or the best grid
    /// point of `--from-sweep`; with --line the best point of `--grid`).
    #[arg(long, value_parser = parse_pair)]
    pub start: Option<[f64; 2]>,
    /// Start from the best grid point of this finished sweep of the same scenario and
    /// reuse its samples where points and seeds coincide.
    #[arg(long)]
    pub from_sweep: Option<PathBuf>,
    /// ε of the eq 23 region M ≥ (1 − ε)·max M.
    #[arg(long, default_value_t = StochasticSettings::default().epsilon)]
    pub epsilon: f64,
    /// Optimise on a specified line (deterministic, one run per evaluation and seed).
    #[arg(long)]
    pub line: bool,
    #[command(flatten)]
    pub source: LineArgs,
    /// Start s_x, MN/m (with --line; the other one then the vehicle's, and no grid).
    #[arg(long)]
    pub sx_mn_per_m: Option<f64>,
    /// Start s_y, MN/m (with --line; the other one then the vehicle's, and no grid).
    #[arg(long)]
    pub sy_mn_per_m: Option<f64>,
    /// Initial step Δs, MN/m (default 5 with --line; else a tenth of E's longer side,
    /// with the difference half-width Δs/5 and the tolerance Δs/10).
    #[arg(long)]
    pub step_mn_per_m: Option<f64>,
    /// Stop once Δs is halved below this, MN/m (default 0.5 with --line, else Δs/10).
    #[arg(long)]
    pub tolerance_mn_per_m: Option<f64>,
    /// Most evaluations: evaluation points with --line (each `--seeds` runs, default
    /// 60), else distinct evaluation points (default 60).
    #[arg(long)]
    pub max_evaluations: Option<usize>,
    /// With --line: a coarse grid NX,NY over E (edges included, the same seeds) whose
    /// best point starts eq 11 (default 3,3 when no start is given; 0: none, start at
    /// the vehicle's stiffness). Eq 11 alone stalls where M is flat within its noise.
    #[arg(long, value_parser = parse_grid)]
    pub grid: Option<[usize; 2]>,
    /// Seed of the track irregularity (common to every evaluation; with `--seeds K` the
    /// first of K).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long)]
    pub json: bool,
}

fn parse_pair(s: &str) -> Result<[f64; 2], String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("`{s}`: expected SX,SY in MN/m"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x > 0.0)
            .ok_or_else(|| format!("`{s}`: `{v}` is not a positive stiffness in MN/m"))
    };
    Ok([p(a)?, p(b)?])
}

/// `NX,NY` (each ≥ 1) or `0` (no grid).
fn parse_grid(s: &str) -> Result<[usize; 2], String> {
    if s.trim() == "0" {
        return Ok([0, 0]);
    }
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("`{s}`: expected NX,NY (points along s_x and s_y) or 0"))?;
    let n = |v: &str| {
        v.trim()
            .parse::<usize>()
            .ok()
            .filter(|&n| (1..=50).contains(&n))
            .ok_or_else(|| format!("`{s}`: `{v}` is not a point count from 1 to 50"))
    };
    Ok([n(a)?, n(b)?])
}

pub fn run(args: OptimizeArgs) -> Result<()> {
    if !args.line {
        return run_stochastic(args);
    }
    let (study, scenario, sections) = load(&args.source, true)?;
    let seeds = args.seeds.unwrap_or(1);
    if seeds == 0 {
        bail!("--seeds 0: at least one irregularity seed is needed");
    }
    let domain = match &scenario {
        Some(s) => Rectangle {
            sx_min_mn_per_m: s.sweep.sx_mn_per_m.min,
            sx_max_mn_per_m: s.sweep.sx_mn_per_m.max,
            sy_min_mn_per_m: s.sweep.sy_mn_per_m.min,
            sy_max_mn_per_m: s.sweep.sy_mn_per_m.max,
        },
        None => Rectangle::default(),
    };
    let own = study.vehicle_stiffness_mn_per_m();
    let given = match (args.start, args.sx_mn_per_m, args.sy_mn_per_m) {
        (Some(p), None, None) => Some(p),
        (Some(_), _, _) => bail!("--start and --sx-mn-per-m/--sy-mn-per-m both give the start"),
        (None, None, None) => None,
        (None, x, y) => Some([x.unwrap_or(own[0]), y.unwrap_or(own[1])]),
    };
    let grid = args
        .grid
        .unwrap_or(if given.is_some() { [0, 0] } else { [3, 3] });
    let d = OptimizeSettings::default();
    let settings = OptimizeSettings {
        step_mn_per_m: args.step_mn_per_m.unwrap_or(d.step_mn_per_m),
        min_step_mn_per_m: args.tolerance_mn_per_m.unwrap_or(d.min_step_mn_per_m),
        max_evaluations: args.max_evaluations.unwrap_or(d.max_evaluations),
        ..d
    };
    // The first evaluation whose updates were too coarse to trust its mileage.
    let mut coarse: Option<(String, [f64; 2])> = None;
    // A point the grid evaluated is not run again when eq 11 starts from it.
    let mut known: Vec<([f64; 2], f64)> = Vec::new();
    let mut evaluate = |s: [f64; 2]| {
        if let Some(&(_, m)) = known.iter().find(|(p, _)| *p == s) {
            return Ok(m);
        }
        let (mean, runs) = study.line_mileage_over_seeds(&sections, s, args.seed, seeds)?;
        if coarse.is_none() {
            coarse = runs
                .iter()
                .find_map(|r| r.coarse_update_warning(&study.mileage))
                .map(|w| (w, s));
        }
        tracing::info!(sx = s[0], sy = s[1], mileage_km = mean, seeds, "evaluated");
        known.push((s, mean));
        Ok::<f64, wheelwear::mileage::MileageError>(mean)
    };
    let mut grid_points = Vec::new();
    for p in coarse_grid(&domain, grid) {
        grid_points.push(GridPoint {
            stiffness_mn_per_m: p,
            mileage_km: evaluate(p)?,
        });
    }
    // The first best grid point (M ties are kept in grid order).
    let start = grid_points
        .iter()
        .fold(None::<&GridPoint>, |best, p| match best {
            Some(b) if b.mileage_km >= p.mileage_km => Some(b),
            _ => Some(p),
        })
        .map(|b| b.stiffness_mn_per_m)
        .or(given)
        .unwrap_or(own);
    let r = maximize(&domain, start, &settings, &mut evaluate)?;
    if let Some((w, s)) = coarse {
        tracing::warn!(
            "at s = ({:.3}, {:.3}) MN/m (the first evaluation that did): {w}",
            s[0],
            s[1]
        );
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "domain": domain,
                "grid": grid_points,
                "start_mn_per_m": start,
                "path": r.path,
                "optimum_mn_per_m": r.best_mn_per_m,
                "mileage_km": r.best_mileage_km,
                "evaluations": r.evaluations,
                "seeds": (args.seed..args.seed + seeds).collect::<Vec<_>>(),
                "stop": r.stop,
            }))?
        );
    } else {
        if !grid_points.is_empty() {
            println!(
                "coarse grid {}×{} over E (eq 11 starts at its best point):",
                grid[0], grid[1]
            );
            println!("{:>9} {:>9} {:>12}", "sx_MN/m", "sy_MN/m", "mileage_km");
            for p in &grid_points {
                println!(
                    "{:>9.3} {:>9.3} {:>12.0}",
                    p.stiffness_mn_per_m[0], p.stiffness_mn_per_m[1], p.mileage_km
                );
            }
        }
        println!(
            "{:>4} {:>9} {:>9} {:>12} {:>9}",
            "it", "sx_MN/m", "sy_MN/m", "mileage_km", "step"
        );
        for (i, p) in r.path.iter().enumerate() {
            println!(
                "{i:>4} {:>9.3} {:>9.3} {:>12.0} {:>9.3}",
                p.stiffness_mn_per_m[0], p.stiffness_mn_per_m[1], p.mileage_km, p.step_mn_per_m
            );
        }
        println!(
            "optimum s_x = {:.3} MN/m, s_y = {:.3} MN/m: {:.0} km ({}{} search points × \
             {seeds} seed{}, stop: {:?})",
            r.best_mn_per_m[0],
            r.best_mn_per_m[1],
            r.best_mileage_km,
            if grid_points.is_empty() {
                String::new()
            } else {
                format!("{} grid + ", grid_points.len())
            },
            r.evaluations,
            if seeds == 1 { "" } else { "s" },
            r.stop
        );
    }
    Ok(())
}

/// One point of `--grid`, as `--json` lists it.
#[derive(serde::Serialize)]
struct GridPoint {
    stiffness_mn_per_m: [f64; 2],
    mileage_km: f64,
}

/// What a SCENARIO argument gives the search: the plan (its grid, seeds, realizer,
/// hash), the `scenario.toml` text, E and the reference stiffness (MN/m).
struct Problem {
    plan: SweepPlan,
    scenario_toml: String,
    domain: Rectangle,
    reference_mn_per_m: [f64; 2],
}

fn problem(arg: &str, seeds: Option<u64>) -> Result<Problem> {
    if seeds == Some(0) {
        bail!("--seeds 0: at least one seed is needed");
    }
    if is_runner_spec(arg) {
        let mut spec = SweepSpec::from_arg(arg)?;
        if let Some(k) = seeds {
            spec.seeds = k;
        }
        let domain = Rectangle {
            sx_min_mn_per_m: spec.s_x.min_n_per_m * 1e-6,
            sx_max_mn_per_m: spec.s_x.max_n_per_m * 1e-6,
            sy_min_mn_per_m: spec.s_y.min_n_per_m * 1e-6,
            sy_max_mn_per_m: spec.s_y.max_n_per_m * 1e-6,
        };
        let centre = [
            0.5 * (domain.sx_min_mn_per_m + domain.sx_max_mn_per_m),
            0.5 * (domain.sy_min_mn_per_m + domain.sy_max_mn_per_m),
        ];
        return Ok(Problem {
            plan: spec.plan(),
            scenario_toml: spec.to_toml(),
            domain,
            reference_mn_per_m: centre,
        });
    }
    let mut scenario = Scenario::from_name_or_path(arg)?;
    if let Some(k) = seeds {
        scenario.sweep.seeds = k as usize;
    }
    scenario.check()?;
    let sw = &scenario.sweep;
    let domain = Rectangle {
        sx_min_mn_per_m: sw.sx_mn_per_m.min,
        sx_max_mn_per_m: sw.sx_mn_per_m.max,
        sy_min_mn_per_m: sw.sy_mn_per_m.min,
        sy_max_mn_per_m: sw.sy_mn_per_m.max,
    };
    let r = scenario.reference_stiffness();
    Ok(Problem {
        plan: runner::plan_from_scenario(&scenario)?,
        scenario_toml: scenario.to_toml_string()?,
        domain,
        reference_mn_per_m: [r.sx_mn_per_m, r.sy_mn_per_m],
    })
}

/// The source sweep of `--from-sweep`: its plan, settled records and best grid point.
struct SourceSweep {
    dir: PathBuf,
    plan: SweepPlan,
    records: Vec<SampleRecord>,
    fields: Vec<output::PointFields>,
}

fn source_sweep(dir: &std::path::Path, hash: &str) -> Result<SourceSweep> {
    if !dir.join(files::PLAN).exists() {
        bail!(
            "--from-sweep {}: no sweep there (no {})",
            dir.display(),
            files::PLAN
        );
    }
    let plan = SweepPlan::load(dir)?;
    if plan.scenario_hash != hash {
        bail!(
            "--from-sweep {}: that sweep ran another scenario (hash {}, this one {}); \
             optimise the scenario it ran, or sweep this one first",
            dir.display(),
            plan.scenario_hash,
            hash
        );
    }
    let records = wheelwear::journal::read::<SampleRecord>(&dir.join(files::JOURNAL))?.records;
    let fields = output::fields(&plan, &records);
    Ok(SourceSweep {
        dir: dir.to_path_buf(),
        plan,
        records,
        fields,
    })
}

fn best_grid_point(plan: &SweepPlan, fields: &[output::PointFields]) -> Option<Stiffness> {
    let grid = plan.rectangular_grid();
    fields
        .iter()
        .filter(|f| grid.iter().any(|g| runner::same_point(*g, stiffness_of(f))))
        .filter_map(|f| f.mean_mu_km.map(|m| (m, stiffness_of(f))))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, s)| s)
}

fn stiffness_of(f: &output::PointFields) -> Stiffness {
    Stiffness {
        s_x_n_per_m: f.s_x_n_per_m,
        s_y_n_per_m: f.s_y_n_per_m,
    }
}

/// Eq 23 candidates: the rectangular grid points of `plan` that have an Eμ.
fn grid_candidates(plan: &SweepPlan, fields: &[output::PointFields]) -> Vec<RegionPoint> {
    let grid = plan.rectangular_grid();
    fields
        .iter()
        .filter(|f| grid.iter().any(|g| runner::same_point(*g, stiffness_of(f))))
        .filter_map(|f| {
            Some(RegionPoint {
                stiffness_mn_per_m: [f.s_x_n_per_m * 1e-6, f.s_y_n_per_m * 1e-6],
                mean_km: f.mean_mu_km?,
                deviation_km: f.deviation_mu_km,
            })
        })
        .collect()
}

fn km(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.0}"))
}

fn run_stochastic(args: OptimizeArgs) -> Result<()> {
    let Some(dir) = args.out.clone() else {
        bail!("optimize needs --out DIR (or --line for a deterministic line)");
    };
    if args.grid.is_some() {
        bail!(
            "--grid is for --line; the stochastic search starts from a sweep's grid with --from-sweep DIR"
        );
    }
    let p = problem(&args.target, args.seeds)?;
    std::fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
    let _lock = LockFile::acquire(&dir.join(files::LOCK))?;
    let source = match &args.from_sweep {
        Some(d) => Some(source_sweep(d, &p.plan.scenario_hash)?),
        None => None,
    };
    let start = match (args.start, &source) {
        (Some(s), _) => s,
        (None, Some(src)) => {
            let b = best_grid_point(&src.plan, &src.fields).with_context(|| {
                format!(
                    "--from-sweep {}: no grid point has samples",
                    src.dir.display()
                )
            })?;
            [b.s_x_n_per_m * 1e-6, b.s_y_n_per_m * 1e-6]
        }
        (None, None) => p.reference_mn_per_m,
    };
    let start = p.domain.project(start);
    // A fresh directory runs only the search's points; an existing one (a sweep or an
    // earlier search of the same scenario) keeps its grid, points and samples.
    let mut plan = if dir.join(files::PLAN).exists() {
        let stored = SweepPlan::load(&dir)?;
        if stored.scenario_hash != p.plan.scenario_hash {
            return Err(SweepError::ScenarioMismatch {
                dir: dir.clone(),
                stored: stored.scenario_hash,
                given: p.plan.scenario_hash,
            }
            .into());
        }
        if stored.shard.is_some() {
            bail!(
                "{} holds one shard of a sweep; optimise in another directory",
                dir.display()
            );
        }
        let mut stored = stored;
        if args.seeds.is_some() {
            stored.seeds = p.plan.seeds;
        }
        stored
    } else {
        let mut plan = p.plan.clone();
        plan.s_x_n_per_m.clear();
        plan.s_y_n_per_m.clear();
        plan.snapshot_points = vec![runner_stiffness(start, &[])];
        plan
    };
    let mut known = plan.rectangular_grid();
    if let Some(src) = &source {
        known.extend(src.plan.rectangular_grid());
        if args.start.is_none() {
            plan.snapshot_points = vec![runner_stiffness(start, &known)];
        }
    }
    plan.store(&dir)?;
    write_atomic(&dir.join(files::SCENARIO), p.scenario_toml.as_bytes())?;

    let mut settings = StochasticSettings::for_domain(&p.domain);
    if let Some(step) = args.step_mn_per_m {
        settings = settings.with_step(step);
    }
    if let Some(t) = args.tolerance_mn_per_m {
        settings.min_step_mn_per_m = t;
    }
    if let Some(n) = args.max_evaluations {
        settings.max_points = n;
    }
    settings.epsilon = args.epsilon;
    settings
        .check()
        .map_err(|e| anyhow::anyhow!("optimize settings: {e}"))?;

    let run_args = args.run.clone();
    let mut points = DirPoints {
        dir: dir.clone(),
        plan,
        known,
        reusable: source
            .as_ref()
            .map(|s| s.records.clone())
            .unwrap_or_default(),
        run: |d: &std::path::Path, plan: &SweepPlan| -> Result<()> {
            let report = run_plan(d, plan, &run_args)?;
            if !report.complete {
                bail!(
                    "optimize stopped with {} of {} jobs of this round done; rerun the same \
                     command to resume (journaled jobs are not run again)",
                    report.settled,
                    report.total
                );
            }
            Ok(())
        },
    };
    let result = maximize_expected(&p.domain, start, &settings, |batch| {
        tracing::info!(points = batch.len(), "optimize round");
        points.evaluate(batch)
    })?;
    let plan = points.plan;

    let records = wheelwear::journal::read::<SampleRecord>(&dir.join(files::JOURNAL))?.records;
    let own_fields = output::fields(&plan, &records);
    let (candidates, source_name) = if !plan.rectangular_grid().is_empty() {
        (
            grid_candidates(&plan, &own_fields),
            format!("grid of {}", dir.display()),
        )
    } else if let Some(src) = &source {
        (
            grid_candidates(&src.plan, &src.fields),
            format!("grid of {}", src.dir.display()),
        )
    } else {
        (
            result
                .path
                .iter()
                .map(|q| RegionPoint {
                    stiffness_mn_per_m: q.estimate.stiffness_mn_per_m,
                    mean_km: q.estimate.mean_km,
                    deviation_km: q.estimate.deviation_km,
                })
                .collect(),
            "points of the search path (no sweep grid: pass --from-sweep)".to_string(),
        )
    };
    // s* joins the candidates unless it is one of them (a grid point, or the path's end).
    let mut candidates = candidates;
    let o = result.optimum.stiffness_mn_per_m;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    if !candidates
        .iter()
        .any(|c| close(c.stiffness_mn_per_m[0], o[0]) && close(c.stiffness_mn_per_m[1], o[1]))
    {
        candidates.push(RegionPoint {
            stiffness_mn_per_m: o,
            mean_km: result.optimum.mean_km,
            deviation_km: result.optimum.deviation_km,
        });
    }
    let region = region_eq23(&candidates, settings.epsilon, source_name);
    let file = OptimumFile {
        scenario_hash: plan.scenario_hash.clone(),
        domain_mn_per_m: p.domain,
        start_mn_per_m: start,
        settings,
        first_seed: plan.first_seed,
        seeds: plan.seeds,
        from_sweep: args.from_sweep.clone(),
        optimum: result.optimum,
        stop: result.stop,
        points_evaluated: result.points_evaluated,
        path: result.path.clone(),
        region,
    };
    file.store(&dir)?;
    if !args.run.quiet {
        print_result(&file, &dir);
    }
    match wheelwear::report::sweep::write_sweep_report(&dir) {
        Ok(f) if !args.run.quiet => println!("report: {}", f.index_html.display()),
        Ok(_) => {}
        Err(e) => tracing::warn!("report not written: {e}"),
    }
    Ok(())
}

fn print_result(f: &OptimumFile, dir: &std::path::Path) {
    println!(
        "{:>3} {:>9} {:>9} {:>10} {:>8} {:>9} {:>11} {:>4} {:>8}",
        "it", "sx_MN/m", "sy_MN/m", "M_km", "SE_km", "D_km", "|g|_km/MNm", "sig", "step"
    );
    for (i, q) in f.path.iter().enumerate() {
        let e = &q.estimate;
        let g = q.gradient.mean_km_per_mn_per_m;
        println!(
            "{i:>3} {:>9.4} {:>9.4} {:>10.0} {:>8} {:>9} {:>11.1} {:>4} {:>8.4}",
            e.stiffness_mn_per_m[0],
            e.stiffness_mn_per_m[1],
            e.mean_km,
            km(e.standard_error_km),
            km(e.deviation_km),
            g[0].hypot(g[1]),
            if q.gradient.significant { "yes" } else { "no" },
            q.step_mn_per_m
        );
    }
    let o = &f.optimum;
    println!(
        "optimum s* = ({:.4}, {:.4}) MN/m: M = {:.0} ± {} km, D = {} km ({} seeds, {} points, stop: {:?})",
        o.stiffness_mn_per_m[0],
        o.stiffness_mn_per_m[1],
        o.mean_km,
        km(o.standard_error_km),
        km(o.deviation_km),
        o.n,
        f.points_evaluated,
        f.stop
    );
    if let Some(r) = &f.region {
        let low = r.lowest_deviation.map_or("-".to_string(), |p| {
            format!(
                "({:.4}, {:.4}) MN/m with M = {:.0} km, D = {} km",
                p.stiffness_mn_per_m[0],
                p.stiffness_mn_per_m[1],
                p.mean_km,
                km(p.deviation_km)
            )
        });
        println!(
            "eq 23 region (ε = {}, {}): {} points with M ≥ {:.0} km; lowest D at {}",
            r.epsilon,
            r.source,
            r.points.len(),
            r.threshold_km,
            low
        );
    }
    println!(
        "optimum: {}",
        dir.join(wheelwear::sweep::optimize::OPTIMUM_JSON).display()
    );
}
