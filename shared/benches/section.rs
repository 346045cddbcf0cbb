//! Wear load of one 500 m curve section (R = 600 m, 80 km/h, 60 mm cant, ERRI B176 low
//! irregularity, Manchester benchmark vehicle 1 on new S1002/UIC60): the figure the
//! mileage loop pays per section kind. Goal ≤ 22 ms (1000× the 22.5 s of travel).
//! Also times the parts on their own to show how a run splits: the irregularity
//! generation (cached per thread in `run_section`, so paid once per seed and length),
//! the steady curving solve, the dynamics alone (contact evaluation + block assembly +
//! implicit solve, no wear sampling) and the contact evaluation alone (table lookups +
//! creep forces for the same number of steps). Wear sampling = full run − steady solve −
//! dynamics; integrator (assembly + solve) ≈ dynamics − contact evaluation.
//!
//! Figures (R = 600 m, 15 900 steps of 1.5 ms, one core of the shared 2-core machine,
//! load 3–9 from other engineers' builds):
//! - before (416cc5d): criterion 64 ms from the steady solve, 50 ms from a previous end
//!   state; perf split: block assembly + dense 12×12 solve 32 %, force/Jacobian
//!   evaluation 20 %, Hertz cube roots 8 %, creep forces + hypot 12 %, tan of the table
//!   slopes 4 %, sin/cos 3 %, table lookup 3 %, irregularity generation 5 % and
//!   interpolation 2 %, wear deposition 8 %.
//! - after (Schur-complement block solve, slopes and tread sin/cos precomputed per
//!   table, fast cube root, no hypot, cached irregularity, one-pass deposition): 26.6–27.3
//!   ms thread CPU from the steady solve (1.47 µs per step of dynamics; contact ≈ 4.4
//!   ms, integrator ≈ 19 ms, wear sampling ≈ 3.2 ms, steady solve 0.8 ms, irregularity
//!   2.4 ms once per seed). Back to back under the same load (perf stat task-clock of a
//!   table build + 20 runs): 968–1080 ms before, 628–735 ms after, ≈ 1.55×.
//! - 2026-12-16, R = 600 m, 19 080 steps of 1.25 ms, idle machine: 32.8 ms CPU from the
//!   steady solve (dynamics 27.8 ms = 1.45 µs/step, of it contact 5.2 ms; wear sampling
//!   4.3 ms every 4 steps); perf: force and Jacobian evaluation 51 %, assembly + block
//!   solve 26 %, deposition 7 %, table lookup 5 %. After (the block Jacobians assembled
//!   and factorised only every 20 ms and at flange/bump-stop changes — 1226 of 19 080
//!   steps —, flange contacts interpolated from the table only while engaged, wear
//!   sampled every 8 steps): 20.1–20.5 ms CPU (dynamics 17.3 ms = 0.91 µs/step, contact
//!   5.2 ms, wear sampling 2.5 ms, steady solve 0.6 ms), criterion 21.0 ms
//!   [20.4, 22.0]: the 22 ms goal (1000× real time) is met.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use wheelwear::contact::creep::{CreepInput, creep_forces};
use wheelwear::contact::geometry::{TableSettings, TrackGeometry, build_table};
use wheelwear::contact::hertz::Material;
use wheelwear::contact::kalker::KalkerCoefficients;
use wheelwear::profile::Profile;
use wheelwear::track::irregularity::{Irregularity, IrregularitySettings};
use wheelwear::track::section::{CurveDirection, Section};
use wheelwear::track::settings::TrackDynamics;
use wheelwear::vehicle::model::{DynamicsSettings, StepContacts, VehicleModel};
use wheelwear::vehicle::params::VehicleParams;
use wheelwear::wear::laws::EnergyLaw;
use wheelwear::wear::section::{ProfileGrid, SectionInput, SectionRunSettings, run_section};

fn bench_section(c: &mut Criterion) {
    let wheel = Profile::s1002();
    let rail = Profile::uic60();
    let material = Material::default();
    let table = build_table(
        &wheel,
        &wheel,
        &rail,
        &TrackGeometry::default(),
        &material,
        &TableSettings::default(),
    )
    .expect("built-in profiles give a table");
    let section = Section {
        length_m: 500.0,
        radius_m: Some(600.0),
        direction: CurveDirection::Right,
        cant_mm: 60.0,
        speed_kmh: 80.0,
    };
    let vehicle = VehicleParams::default();
    let track = TrackDynamics::default();
    let law = EnergyLaw::default();
    let input = SectionInput {
        section: &section,
        tables: [&table; 4],
        vehicle: &vehicle,
        track: &track,
        wear_law: &law,
        shear_modulus_pa: material.shear_modulus_pa(),
        grid: ProfileGrid::of(&wheel),
        torque_nm: -300.0,
        seed: 1,
    };
    let fixed = SectionRunSettings {
        distance_m: 500.0,
        convergence_tolerance: 0.0,
        ..Default::default()
    };
    let early = SectionRunSettings {
        distance_m: 500.0,
        ..Default::default()
    };
    let run = run_section(&input, &early, None).expect("section runs");
    let steps = ((fixed.transient_m + fixed.distance_m)
        / (section.speed_kmh / 3.6)
        / fixed.dynamics.time_step_s)
        .ceil();
    println!(
        "section R=600 m: {steps} steps of {} ms for 530 m; early stop samples {:.0} m; wear {:.4} mg/m",
        fixed.dynamics.time_step_s * 1e3,
        run.sampled_m,
        run.load.total_mg_per_m()
    );
    let start = run.end_state.clone();

    let irr_len = 560.0;
    let irr = Irregularity::generate(1, irr_len, &IrregularitySettings::default())
        .expect("default irregularity");
    let model = || {
        VehicleModel::new(
            &vehicle,
            &track,
            &section,
            [&table; 4],
            &irr,
            -300.0,
            material.shear_modulus_pa(),
            &DynamicsSettings::default(),
        )
        .expect("model")
    };
    let n_steps = steps as usize;
    let steady = model().steady_state(None).expect("settles");
    let dynamics_run = || {
        let mut m = model();
        let mut st = steady.clone();
        let mut out = StepContacts::default();
        let ds = m.speed_m_per_s() * m.time_step_s();
        let before = m.jacobian_refreshes();
        // In the processor-specific clone that a section run takes.
        wheelwear::cpu::fastest(
            #[inline(always)]
            || {
                // As a run steps: the full contact record at the wear samples only,
                // no energy ledger.
                let every = SectionRunSettings::default().wear_sample_steps;
                for k in 0..n_steps {
                    let s = 7.0 + ds * k as f64;
                    if k % every == 0 {
                        m.step_with::<true, false>(&mut st, s, &mut out);
                    } else {
                        m.step_with::<false, false>(&mut st, s, &mut out);
                    }
                }
            },
        );
        (st, m.jacobian_refreshes() - before)
    };
    let dynamics_only = || dynamics_run().0;
    let refreshes = dynamics_run().1;
    // The contact evaluation of the same number of steps: 4 table lookups and 8 creep
    // force evaluations per step.
    let contact_only = || {
        let mut acc = 0.0;
        for k in 0..n_steps {
            let shift = -5.0 + 1e-4 * (k % 1000) as f64;
            for _ in 0..4 {
                let st = table.lookup(black_box(shift));
                for w in [st.left, st.right] {
                    let n: f64 = 55e3;
                    let cb = n.cbrt();
                    let f = creep_forces(&CreepInput {
                        normal_n: n,
                        a_m: w.a_mm_per_cbrt_n * cb * 1e-3,
                        b_m: w.b_mm_per_cbrt_n * cb * 1e-3,
                        shear_modulus_pa: 80.8e9,
                        coeffs: KalkerCoefficients {
                            c11: w.c11,
                            c22: w.c22,
                            c23: w.c23,
                            c33: w.c33,
                        },
                        xi: 1e-3,
                        eta: 1e-3,
                        phi_per_m: 0.05,
                        friction: 0.3,
                    });
                    acc += f.fx_n;
                }
            }
        }
        acc
    };

    // The split in thread CPU time (best of 15): robust against the other engineers'
    // compilations on this shared machine, which inflate criterion's wall times below.
    let full = cpu_best_ms(15, || run_section(&input, &fixed, None).expect("runs"));
    let cont = cpu_best_ms(15, || {
        run_section(&input, &fixed, Some(&start)).expect("runs")
    });
    let gen_ms = cpu_best_ms(15, || {
        Irregularity::generate(black_box(1), irr_len, &IrregularitySettings::default())
    });
    let steady_ms = cpu_best_ms(15, || model().steady_state(None).expect("settles"));
    let dyn_ms = cpu_best_ms(15, dynamics_only);
    let contact_ms = cpu_best_ms(15, contact_only);
    println!("CPU time, best of 15 (goal: full run <= 22 ms):");
    println!("  full run from the steady solve     {full:7.2} ms");
    println!("  full run from a previous end state {cont:7.2} ms");
    println!("  irregularity generation (uncached) {gen_ms:7.2} ms (cached across runs)");
    println!("  steady curving solve               {steady_ms:7.2} ms");
    println!(
        "  dynamics only, {n_steps} steps        {dyn_ms:7.2} ms ({:.2} us/step)",
        dyn_ms * 1e3 / n_steps as f64
    );
    println!(
        "    of them with the Jacobians assembled and factorised: {refreshes} (every {} ms or on a flange/bump-stop change)",
        DynamicsSettings::default().jacobian_refresh_s * 1e3
    );
    println!(
        "    of it contact evaluation ~       {contact_ms:7.2} ms (lookups, cube roots, Kalker, saturation)"
    );
    println!(
        "    of it integrator ~               {:7.2} ms (forces, Jacobian assembly, block solve)",
        dyn_ms - contact_ms
    );
    println!(
        "  wear sampling ~                    {:7.2} ms (full − steady − dynamics)",
        full - steady_ms - dyn_ms
    );

    let mut g = c.benchmark_group("section_wear_load");
    g.sample_size(20);
    g.bench_function("r600_500m_fixed_from_steady_solve", |b| {
        b.iter(|| run_section(black_box(&input), &fixed, None).expect("runs"))
    });
    g.bench_function("r600_500m_fixed_from_previous_end_state", |b| {
        b.iter(|| run_section(black_box(&input), &fixed, Some(&start)).expect("runs"))
    });
    g.bench_function("r600_early_stop_from_previous_end_state", |b| {
        b.iter(|| run_section(black_box(&input), &early, Some(&start)).expect("runs"))
    });
    g.bench_function("irregularity_generate_560m_uncached", |b| {
        b.iter(|| Irregularity::generate(black_box(1), irr_len, &IrregularitySettings::default()))
    });
    g.bench_function("steady_curving_solve", |b| {
        b.iter(|| model().steady_state(None).expect("settles"))
    });
    g.bench_function("dynamics_only_same_steps", |b| b.iter(dynamics_only));
    g.bench_function("contact_evaluation_only_same_steps", |b| {
        b.iter(contact_only)
    });
    g.finish();
}

/// Best thread CPU time of `n` calls, ms (`CLOCK_THREAD_CPUTIME_ID`, exact to the
/// nanosecond; wall time where that clock cannot be read).
fn cpu_best_ms<T>(n: usize, mut f: impl FnMut() -> T) -> f64 {
    let cpu_ns = || -> Option<f64> {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable timespec for the call's duration.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        (rc == 0).then_some(ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64)
    };
    let mut best = f64::INFINITY;
    for _ in 0..n {
        let (c0, t0) = (cpu_ns(), std::time::Instant::now());
        black_box(f());
        let ms = match (c0, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) * 1e-6,
            _ => t0.elapsed().as_secs_f64() * 1e3,
        };
        best = best.min(ms);
    }
    best
}

criterion_group!(benches, bench_section);
criterion_main!(benches);
