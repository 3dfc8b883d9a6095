//! One trajectory.csv row of the two-link arm (14 numbers: t, q, dq, q_d, e, tau, ‖r‖, ‖W‖,
//! ‖V‖), formatted as Rust's `{}` writes them by `csv_float::write_f64` and by `write!`: the
//! recorder writes one per sample on both sides of a two-process run, so a row is part of every
//! lockstep step.
//!
//! `cargo bench -p shared-io --bench csv_row`

use criterion::{criterion_group, criterion_main, Criterion};
use shared_io::csv_float::write_f64;
use std::hint::black_box;
use std::io::Write;

/// A row like a run's at step k (values of every magnitude a trajectory has).
fn row(k: u64) -> [f64; 14] {
    let t = k as f64 * 1e-3;
    let (s, c) = t.sin_cos();
    [
        t,
        0.9 * s,
        0.9 * c + 1e-3 * t,
        0.9 * c,
        -0.9 * s,
        s,
        c,
        0.1 * s - 1e-4,
        0.1 * c,
        21.07 * c + 3.1,
        105.3 * s - 0.2,
        5.09 * c.abs(),
        0.011 * t,
        0.74 + 1e-5 * s,
    ]
}

fn bench(c: &mut Criterion) {
    let mut out = Vec::with_capacity(1 << 16);
    let mut k = 0u64;
    c.bench_function(
        "trajectory.csv row of 14 numbers, csv_float::write_f64",
        |b| {
            b.iter(|| {
                out.clear();
                k += 1;
                let r = row(k);
                write_f64(&mut out, r[0]).unwrap();
                for &v in &r[1..] {
                    out.write_all(b",").unwrap();
                    write_f64(&mut out, v).unwrap();
                }
                out.write_all(b"\n").unwrap();
                black_box(out.len())
            })
        },
    );
    c.bench_function("trajectory.csv row of 14 numbers, write!(\"{}\")", |b| {
        b.iter(|| {
            out.clear();
            k += 1;
            let r = row(k);
            write!(out, "{}", r[0]).unwrap();
            for &v in &r[1..] {
                write!(out, ",{v}").unwrap();
            }
            out.write_all(b"\n").unwrap();
            black_box(out.len())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
