//! Contact table build (S1002 on UIC60, both wheels, −12..12 mm at 0.1 mm) with every
//! sample solved, the same for a worn wheelset whose thinned flanges widen the table,
//! the lazy build alone (its centred sample and ends; the rest are solved when read),
//! and one table lookup. Goals (issue 2): build ≤ 5 ms, lookup ≤ 50 ns on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use wheelwear::contact::geometry::{TableSettings, TrackGeometry, build_table};
use wheelwear::contact::hertz::Material;
use wheelwear::profile::Profile;

fn bench(c: &mut Criterion) {
    let wheel = Profile::s1002();
    let rail = Profile::uic60();
    let track = TrackGeometry::default();
    let material = Material::default();
    let settings = TableSettings::default();
    let solved = |w: &Profile| {
        let t = build_table(
            black_box(w),
            black_box(w),
            black_box(&rail),
            &track,
            &material,
            &settings,
        )
        .expect("the table builds");
        black_box(t.states());
        t
    };
    c.bench_function("build_table s1002/uic60 -12..12 mm step 0.1", |b| {
        b.iter(|| solved(&wheel))
    });
    c.bench_function("build_table lazily (centre and ends solved)", |b| {
        b.iter(|| {
            build_table(
                black_box(&wheel),
                black_box(&wheel),
                black_box(&rail),
                &track,
                &material,
                &settings,
            )
        })
    });
    // Both flanks cut back by a smooth band 12 mm deep at y = −40 mm (a flank near the
    // end of its life, README Fig. 8): the flange contact moves out past ±12 mm and the
    // build widens the table, as most builds of a wear run do.
    let worn_heights: Vec<f64> = wheel
        .y_mm()
        .iter()
        .zip(wheel.z_mm())
        .map(|(y, z)| z - 12.0 * (-((y + 40.0) / 5.0).powi(2)).exp())
        .collect();
    let worn = wheel
        .with_heights(worn_heights)
        .expect("the worn profile is valid");
    c.bench_function("build_table worn flanges (widens to engage them)", |b| {
        b.iter(|| solved(&worn))
    });
    let table = solved(&wheel);
    let mut s = -11.93;
    c.bench_function("lookup", |b| {
        b.iter(|| {
            s += 0.37;
            if s > 11.9 {
                s -= 23.8;
            }
            black_box(table.lookup(black_box(s)))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
