//! Wear-to-exhaustion runs with the default (BR) wear coefficients: the built-in
//! regional line at the default stiffness and one realization of the paper scenario
//! (seed 1), each timed once and printed with its steps, section runs, loads computed
//! and reused, and the time per step (issue 4 goal: ≤ 1 s per run). A whole run takes
//! minutes, so criterion times the first two wear steps of the line (the steps where
//! every load is computed). The realization is also run on every core (`threads`), for
//! its wall time. `WHEELWEAR_BENCH_NAIVE=1` also runs the line with the naive
//! loop (every kind in both directions afresh every step, no load reused or mirrored)
//! for the μ and cost comparison.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Instant;
use wheelwear::mileage::MileageResult;
use wheelwear::mileage::line::regional_line;
use wheelwear::mileage::study::{RunCost, Study, realize, realize_study};
use wheelwear::scenario::Scenario;

fn print(label: &str, r: &MileageResult, cost: &RunCost, wall_s: f64) {
    let computed: usize = r.steps.iter().map(|s| s.loads_computed).sum();
    let reused: usize = r.steps.iter().map(|s| s.loads_reused).sum();
    let mirrored: usize = r.steps.iter().map(|s| s.loads_mirrored).sum();
    let bound: usize = r.steps.iter().filter(|s| s.smoothing_bound_hit).count();
    println!(
        "{label}: M = {:?} km ({:?}), {} steps, loads computed {computed} / reused {reused} / \
         mirrored {mirrored}, \
         {} section runs ({:.1} km simulated), {} contact tables, smoothing bound hit in {bound} \
         steps; {:.2} s per run, {:.3} s per step",
        r.mileage_km.map(|m| m.round()),
        r.governing,
        r.steps.len(),
        cost.section_runs,
        cost.simulated_km,
        cost.tables_built,
        wall_s,
        wall_s / r.steps.len().max(1) as f64
    );
}

fn bench(c: &mut Criterion) {
    let study = Study::default();
    let line = regional_line();
    let s = study.vehicle_stiffness_mn_per_m();
    let t = Instant::now();
    let (r, cost) = study.run_line(&line, s, 0).expect("the built-in line runs");
    print(
        &format!("regional line, s = ({:.1}, {:.1}) MN/m", s[0], s[1]),
        &r,
        &cost,
        t.elapsed().as_secs_f64(),
    );
    if std::env::var_os("WHEELWEAR_BENCH_NAIVE").is_some() {
        let mut naive = study.clone();
        naive.model.continued_sample_m = 0.0;
        naive.mileage.reuse_tolerance_mm = 0.0;
        naive.mileage.mirror_reversed_runs = false;
        let t = Instant::now();
        let (rn, cn) = naive.run_line(&line, s, 0).expect("the naive loop runs");
        print(
            "regional line, naive loop",
            &rn,
            &cn,
            t.elapsed().as_secs_f64(),
        );
        if let (Some(a), Some(b)) = (r.mileage_km, rn.mileage_km) {
            println!("defaults vs naive: μ moves {:+.2} %", 100.0 * (a / b - 1.0));
        }
    }
    let sc = Scenario::paper();
    let t = Instant::now();
    let real = realize(&sc, s, 1).expect("the paper scenario realizes");
    print(
        "paper scenario, seed 1",
        &real.result,
        &real.cost,
        t.elapsed().as_secs_f64(),
    );
    // The same realization with its section runs shared out over every core (the
    // `--threads` of `simulate`; bit-identical results, so only the wall time moves).
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cores > 1 {
        let mut threaded = Study::from_scenario(&sc).expect("the paper study");
        threaded.threads = cores;
        let t = Instant::now();
        let r = realize_study(&threaded, &sc, s, 1).expect("the paper scenario realizes");
        assert_eq!(r.result, real.result, "threads must not change the result");
        print(
            &format!("paper scenario, seed 1, {cores} threads (wall time)"),
            &r.result,
            &r.cost,
            t.elapsed().as_secs_f64(),
        );
    }

    let mut first_steps = study.clone();
    first_steps.mileage.distance_cap_km = 2.0 * study.mileage.step_km;
    let mut g = c.benchmark_group("mileage");
    g.sample_size(10);
    g.bench_function(
        "regional line, first two wear steps, default stiffness",
        |b| b.iter(|| black_box(first_steps.run_line(&line, s, 0).expect("runs"))),
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
