//! `wheelwear simulate`: one deterministic wear-to-exhaustion run on a line (`--line`)
//! or one stochastic realization under the scenario's operation process (`--seed`).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use wheelwear::mileage::report::{profiles_csv, result_json, wheel_label, worst};
use wheelwear::mileage::study::{Study, realize_study};
use wheelwear::mileage::{MileageResult, RunCost, line};
use wheelwear::scenario::Scenario;
use wheelwear::track::section::Section;

/// Where the vehicle, profiles and line come from (shared with `optimize`).
#[derive(Args, Clone, Debug)]
pub struct LineArgs {
    /// Scenario file (or built-in name, e.g. `paper`); default: built-in defaults
    /// (Manchester vehicle 1, S1002 on UIC60) in line mode, the `paper` scenario otherwise.
    #[arg(long)]
    pub scenario: Option<String>,
    /// A line of the scenario's network by name; default the built-in `regional` line.
    #[arg(long)]
    pub line_name: Option<String>,
    /// Wear step ΔS, km (default 1500, or the scenario's).
    #[arg(long)]
    pub step_km: Option<f64>,
    /// Largest wear depth along the profile normal per profile update, mm: deeper steps
    /// are split, the loads recomputed in between (default 0 = none, or the scenario's
    /// `sweep.max_update_depth_mm`; published loops use ≈ 0.1, tight curves need ≈ 0.01).
    #[arg(long)]
    pub max_update_depth_mm: Option<f64>,
    /// Error control of the profile updates: largest local wear-depth error per update,
    /// mm along the profile normal; longer updates are rejected and retried shorter
    /// (default 0 = off, or the scenario's `sweep.update_tolerance_mm`; 0.01 reproduces
    /// short-step mileages on tight curves at ≈ 20× the cost).
    #[arg(long)]
    pub update_tolerance_mm: Option<f64>,
    /// Reuse a section kind's wear loads in later steps while the wheel profiles, at the
    /// rate they moved before the loads were computed, have moved by less than this
    /// since, mm along the profile normal (default
    /// 0.1, the published value, or the scenario's `sweep.reuse_tolerance_mm`; 0
    /// computes every load every step, at twice the section runs on a curvy line).
    #[arg(long)]
    pub reuse_tolerance_mm: Option<f64>,
    /// Stop each section kind's run at the early stop's tolerance of its own wear rate
    /// only, also where it wears far less than the step's mean (the default stops those,
    /// e.g. straight track, against the mean rate: ≈ 20 % less simulated distance for
    /// the paper realization; or the scenario's `sweep.early_stop_at_mean_rate`).
    #[arg(long)]
    pub early_stop_own_rate: bool,
    /// Run every section kind in both directions of travel, also where the reversed
    /// vehicle's run is the exact mirror image of a forward one (fore-aft symmetric
    /// profiles on a line shuttled A→B→A; the default then takes it from the forward
    /// run, half the section runs; or the scenario's `sweep.mirror_reversed_runs`).
    #[arg(long)]
    pub run_both_directions: bool,
    /// Distance each load update of a section kind samples, m, going on from the kind's
    /// previous run on the next piece of its track (default 12.5, or the scenario's
    /// `sweep.continued_sample_m`); 0: every update afresh from the steady curving state
    /// on the kind's first stretch until its wear rate settles (≈ 20× the simulated
    /// distance, as builds before 2026-12-21).
    #[arg(long)]
    pub continued_sample_m: Option<f64>,
    /// Distance each continued load update runs unsampled on the new contact tables
    /// before its sample, m (default 5, or the scenario's `sweep.continued_lead_in_m`).
    #[arg(long)]
    pub continued_lead_in_m: Option<f64>,
    /// Time step of that lead-in, s (default 0.005, four times the dynamics' step, or the
    /// scenario's `sweep.continued_lead_in_time_step_s`; at most 0.01).
    #[arg(long)]
    pub continued_lead_in_time_step_s: Option<f64>,
    /// Threads for the section runs of one wear update (default: every core this
    /// process may use). The results are bit for bit the same for any count.
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Wear on a specified line shuttled A→B→A (paper section 2) instead of the
    /// scenario's stochastic operation.
    #[arg(long)]
    pub line: bool,
    #[command(flatten)]
    pub source: LineArgs,
    /// Axle-box longitudinal guidance stiffness s_x, MN/m (default: the vehicle's).
    #[arg(long)]
    pub sx_mn_per_m: Option<f64>,
    /// Axle-box lateral guidance stiffness s_y, MN/m (default: the vehicle's).
    #[arg(long)]
    pub sy_mn_per_m: Option<f64>,
    /// Seed of the realization (operation process and irregularity); required without
    /// `--line`, default 0 with it (track irregularity only).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write every step's wheel profiles as CSV files into this directory.
    #[arg(long)]
    pub profiles_out: Option<PathBuf>,
}

/// The study and line a command runs on.
pub fn load(source: &LineArgs, line_mode: bool) -> Result<(Study, Option<Scenario>, Vec<Section>)> {
    let scenario = match (&source.scenario, line_mode) {
        // Its errors name the file already.
        (Some(s), _) => Some(Scenario::from_name_or_path(s)?),
        (None, false) => Some(Scenario::paper()),
        (None, true) => None,
    };
    let mut study = match &scenario {
        Some(s) => Study::from_scenario(s)?,
        None => Study::default(),
    };
    if let Some(step) = source.step_km {
        if !(step.is_finite() && step > 0.0) {
            bail!("--step-km must be a positive number of km, got {step}");
        }
        study.mileage.step_km = step;
    }
    let m = &mut study.mileage;
    for (value, flag, off, target) in [
        (
            source.max_update_depth_mm,
            "--max-update-depth-mm",
            "no bound",
            &mut m.max_update_depth_mm,
        ),
        (
            source.update_tolerance_mm,
            "--update-tolerance-mm",
            "no error control",
            &mut m.update_tolerance_mm,
        ),
        (
            source.reuse_tolerance_mm,
            "--reuse-tolerance-mm",
            "no reuse",
            &mut m.reuse_tolerance_mm,
        ),
    ] {
        if let Some(mm) = value {
            if !(mm.is_finite() && mm >= 0.0) {
                bail!("{flag} must be ≥ 0 mm (0: {off}), got {mm}");
            }
            *target = mm;
        }
    }
    if source.early_stop_own_rate {
        m.early_stop_at_mean_rate = false;
    }
    if source.run_both_directions {
        m.mirror_reversed_runs = false;
    }
    if let Some(sample) = source.continued_sample_m {
        if !(sample.is_finite() && sample >= 0.0) {
            bail!("--continued-sample-m must be ≥ 0 m (0: fresh runs), got {sample}");
        }
        study.model.continued_sample_m = sample;
    }
    if let Some(lead) = source.continued_lead_in_m {
        if !(lead.is_finite() && lead >= 0.0) {
            bail!("--continued-lead-in-m must be ≥ 0 m, got {lead}");
        }
        study.model.continued_lead_in_m = lead;
    }
    if let Some(dt) = source.continued_lead_in_time_step_s {
        if !(dt.is_finite() && dt > 0.0 && dt <= 0.01) {
            bail!("--continued-lead-in-time-step-s must lie in (0, 0.01] s, got {dt}");
        }
        study.model.continued_lead_in_time_step_s = dt;
    }
    study.threads = match source.threads {
        Some(0) => bail!("--threads must be ≥ 1"),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let sections = match (&source.line_name, &scenario) {
        (None, _) => line::regional_line(),
        (Some(name), Some(s)) => match s.network_graph().line(name) {
            Some(l) => l.sections_a_to_b().to_vec(),
            None => {
                let names: Vec<&str> = s
                    .network_graph()
                    .lines()
                    .iter()
                    .map(|l| l.name.as_str())
                    .collect();
                bail!(
                    "{}: no line named {name:?} in the network (lines: {})",
                    s.origin(),
                    names.join(", ")
                );
            }
        },
        (Some(name), None) if name == line::REGIONAL_LINE_NAME => line::regional_line(),
        (Some(name), None) => bail!(
            "--line-name {name:?}: without --scenario only the built-in line {:?} exists",
            line::REGIONAL_LINE_NAME
        ),
    };
    Ok((study, scenario, sections))
}

fn stiffness(study: &Study, sx: Option<f64>, sy: Option<f64>) -> [f64; 2] {
    let own = study.vehicle_stiffness_mn_per_m();
    [sx.unwrap_or(own[0]), sy.unwrap_or(own[1])]
}

pub fn run(args: SimulateArgs) -> Result<()> {
    let (mut study, scenario, sections) = load(&args.source, args.line)?;
    study.mileage.keep_profiles = args.profiles_out.is_some();
    let s = stiffness(&study, args.sx_mn_per_m, args.sy_mn_per_m);
    let (result, cost, seed) = if args.line {
        let seed = args.seed.unwrap_or(0);
        let (r, c) = study.run_line(&sections, s, seed)?;
        (r, c, seed)
    } else {
        let Some(seed) = args.seed else {
            bail!("--seed K is required for a stochastic realization (or give --line)");
        };
        let Some(scenario) = scenario else {
            bail!("no scenario to realize");
        };
        let r = realize_study(&study, &scenario, s, seed)?;
        (r.result, r.cost, seed)
    };
    if let Some(dir) = &args.profiles_out {
        write_profiles(dir, &study, &result)?;
    }
    if let Some(w) = result.coarse_update_warning(&study.mileage) {
        tracing::warn!("{w}");
    }
    let mut j = result_json(&result);
    j["seed"] = serde_json::json!(seed);
    j["sx_mn_per_m"] = serde_json::json!(s[0]);
    j["sy_mn_per_m"] = serde_json::json!(s[1]);
    j["mode"] = serde_json::json!(if args.line { "line" } else { "realization" });
    j["cost"] = serde_json::json!(cost);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        print_table(&result, &cost, s, seed);
    }
    Ok(())
}

fn write_profiles(dir: &PathBuf, study: &Study, r: &MileageResult) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let new = vec![study.wheel.z_mm().to_vec(); r.final_z_mm.len()];
    let mut files = vec![(0usize, new)];
    for s in &r.steps {
        if let Some(z) = &s.profiles_z_mm {
            files.push((s.step, z.clone()));
        }
    }
    for (step, z) in files {
        let path = dir.join(format!("step_{step:04}.csv"));
        std::fs::write(&path, profiles_csv(r.y0_mm, r.dy_mm, &z))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn print_table(r: &MileageResult, cost: &RunCost, s: [f64; 2], seed: u64) {
    println!(
        "stiffness s_x = {:.2} MN/m, s_y = {:.2} MN/m, seed {seed}",
        s[0], s[1]
    );
    match (r.mileage_km, r.governing) {
        (Some(m), Some(c)) => {
            let wheel = r.mu_wheel[c.index()].map(wheel_label).unwrap_or_default();
            println!(
                "mileage {m:.0} km, governed by {} on wheel {wheel}",
                c.name()
            );
        }
        _ => println!(
            "no permitted dimension exhausted within the cap of {:.0} km",
            r.distance_km
        ),
    }
    for c in wheelwear::mileage::Condition::ALL {
        match r.mu_km[c.index()] {
            Some(m) => println!("  mu {:<17} {m:>10.0} km", c.name()),
            None => println!("  mu {:<17} {:>10} (not reached)", c.name(), "-"),
        }
    }
    println!(
        "{:>5} {:>10} {:>8} {:>8} {:>8} {:>8} {:>9}",
        "step", "km", "Sh_max", "Sd_min", "qR_min", "hollow", "depth_mm"
    );
    for st in &r.steps {
        let w = worst(&st.wheels);
        println!(
            "{:>5} {:>10.0} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>9.3}",
            st.step,
            st.distance_km,
            w.flange_height_mm,
            w.flange_thickness_mm,
            w.qr_mm,
            w.hollow_mm,
            st.max_wear_depth_mm
        );
    }
    println!(
        "{} section runs ({:.1} km simulated), {} contact tables",
        cost.section_runs, cost.simulated_km, cost.tables_built
    );
}
