//! One plant RK4 step of the two-link arm, and a whole 10 s, 1 kHz in-process simulation of
//! the default scenario without file output (trajectory digest and statistics included).

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use plant_service::arm::two_link::TwoLinkArm;
use plant_service::process::simulate::simulate;
use plant_service::Plant;
use shared_types::two_link_arm::ArmParams;
use shared_types::{Scenario, Vec2};
use std::path::Path;

fn benches(c: &mut Criterion) {
    let mut arm = TwoLinkArm::new(ArmParams::default(), Vec2::new(0.1, 0.2), Vec2::zeros(), 1);
    let mut k = 0u64;
    c.bench_function("arm_rk4_step", |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            // A bounded torque keeps the state in a realistic range.
            arm.step(t, 1e-3, black_box(&[20.0 * t.sin(), 10.0 * t.cos()]));
            black_box(arm.state()[0])
        })
    });
    // What the plant process does between receiving u_k and publishing x_{k+1}: the step with
    // its first stage prepared while it waited (`Plant::prepare`), and the step without; the
    // setup (a copy of the arm, and the prepare) is not timed.
    let at = TwoLinkArm::new(
        ArmParams::default(),
        Vec2::new(0.1, 0.2),
        Vec2::new(0.3, -0.1),
        1,
    );
    for (label, prepare) in [
        (
            "arm_rk4_step_after_prepare (the plant process's critical path)",
            true,
        ),
        ("arm_rk4_step_unprepared (the same setup)", false),
    ] {
        c.bench_function(label, |b| {
            b.iter_batched_ref(
                || {
                    let mut a = at.clone();
                    if prepare {
                        a.prepare(0.5);
                    }
                    a
                },
                |a| a.step(0.5, 1e-3, black_box(&[20.0, 10.0])),
                BatchSize::SmallInput,
            )
        });
    }
    // The RLED arm (§5.2.3): one whole 0.2 ms period of the scenario (2 RK4 sub-steps).
    let rled = Scenario::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios/ex5_4_1_rled_backstepping_nn.toml"),
    )
    .expect("scenario loads");
    let mut rled_arm = plant_service::from_scenario::build_plant(&rled);
    let mut k = 0u64;
    c.bench_function("rled_arm_period_0.2ms_2_substeps", |b| {
        b.iter(|| {
            let t = k as f64 * 2e-4;
            k += 1;
            rled_arm.step(t, 2e-4, black_box(&[20.0 * t.sin(), 10.0 * t.cos()]));
            black_box(rled_arm.state()[0])
        })
    });
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/ex4_3_1_two_layer_nn.toml");
    let s = Scenario::load(p).expect("scenario loads");
    let mut group = c.benchmark_group("simulation");
    group.sample_size(20);
    group.bench_function("ex4_3_1_10s_1kHz_no_files", |b| {
        b.iter(|| black_box(simulate(&s, None, |_| {}).unwrap().trajectory_digest))
    });
    group.finish();
}

criterion_group!(plant, benches);
criterion_main!(plant);
