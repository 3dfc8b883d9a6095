//! One controller step (torque + weight/estimate update) for the default scenario's two-layer
//! NN (Table 4.3.2, L = 10) and the other ch. 3–4 controllers; the chapter 7–9 discrete nets.

use controller_service::{ArmControlLaw, ArmController, ArmSample, Vec2};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use shared_types::Scenario;
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"));
    Scenario::load(p).expect("scenario loads")
}

fn bench_controller(c: &mut Criterion, label: &str, name: &str) {
    let s = scenario(name);
    let shared_types::config::PlantConfig::TwoLinkArm(arm) = &s.plant else {
        panic!("{name}: not an arm scenario");
    };
    let mut ctrl = ArmController::from_config(&s.controller, &arm.params()).unwrap();
    let mut k = 0u64;
    c.bench_function(label, |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            let sample = ArmSample {
                q: Vec2::new(0.9 * t.sin(), 0.9 * t.cos()),
                dq: Vec2::new(0.9 * t.cos(), -0.9 * t.sin()),
                qd: Vec2::new(t.sin(), t.cos()),
                dqd: Vec2::new(t.cos(), -t.sin()),
                ddqd: Vec2::new(-t.sin(), -t.cos()),
            };
            let tau = ctrl.torque(black_box(&sample));
            ctrl.advance(1e-3);
            black_box(tau)
        })
    });
}

/// Table 5.4.1 (two nets of 10 sigmoids, both tuned) or its PD-only baseline: u_e from
/// x = [q, q̇, i] and the reference at t, then the weight update.
fn bench_rled(c: &mut Criterion, label: &str, name: &str) {
    use controller_service::arm::extensions::rled_backstepping::RledLoop;
    use controller_service::LoopController;
    let mut ctrl = RledLoop::from_scenario(&scenario(name)).unwrap();
    let mut k = 0u64;
    let mut u = [0.0; 2];
    c.bench_function(label, |b| {
        b.iter(|| {
            let t = k as f64 * 2e-4;
            k += 1;
            let x = [
                0.9 * t.sin(),
                0.9 * t.cos(),
                0.9 * t.cos(),
                -0.9 * t.sin(),
                5.0 * t.cos(),
                3.0 * t.sin(),
            ];
            ctrl.control(t, black_box(&x), &mut u);
            ctrl.advance(2e-4);
            black_box(u)
        })
    });
}

/// Table 5.3.1 (the slow NN of 10 sigmoids with the Table 4.3.2 update, plus the boundary-layer
/// correction) or the slow controller alone: τ from the flexible link's exposed state
/// x = [y_tip, q_r, q_f1, q_f2, q̇_r, q̇_f1, q̇_f2] and the quintic reference at t.
fn bench_flexible(c: &mut Criterion, label: &str, name: &str) {
    use controller_service::arm::extensions::singular_perturbation::SingularPerturbationLoop;
    use controller_service::LoopController;
    let mut ctrl = SingularPerturbationLoop::from_scenario(&scenario(name)).unwrap();
    let mut k = 0u64;
    let mut u = [0.0; 1];
    c.bench_function(label, |b| {
        b.iter(|| {
            // t sweeps the 2 s move and the rest after it.
            let t = (k % 4000) as f64 * 1e-3;
            k += 1;
            let (q_r, q_f1, q_f2) = (
                0.5 * t.sin(),
                0.03 * (7.0 * t).sin(),
                1e-4 * (50.0 * t).cos(),
            );
            let x = [
                q_r + q_f1 + q_f2,
                q_r,
                q_f1,
                q_f2,
                0.5 * t.cos(),
                0.21 * (7.0 * t).cos(),
                -5e-3 * (50.0 * t).sin(),
            ];
            ctrl.control(t, black_box(&x), &mut u);
            ctrl.advance(1e-3);
            black_box(u)
        })
    });
}

/// Chapters 7–9: one discrete sample — the pending update with r(k), then the net at x(k) and
/// u(k) (ch. 8: with the u_c/u_r switching and the ĝ floor; ch. 9: the identifier's update and
/// prediction) — through the scenario's `LoopController` (the discrete plant's state
/// `[y, x1, x2]`).
fn bench_discrete(c: &mut Criterion, label: &str, name: &str) {
    let mut ctrl = controller_service::build_loop_controller(&scenario(name)).unwrap();
    let mut k = 0u64;
    let mut u = [0.0];
    c.bench_function(label, |b| {
        b.iter(|| {
            let t = k as f64;
            k += 1;
            let x2 = (0.0628 * t).sin();
            let x = [x2, (0.0628 * (t - 1.0)).sin(), x2];
            ctrl.control(t, black_box(&x), &mut u);
            ctrl.advance(1.0);
            black_box(u)
        })
    });
}

/// The floor of the one-layer step: the 40 logistic sigmoids of its basis φ = [1; σ(V0ᵀ x̄)]
/// alone (ex7_2_2's V0, the same state sweep as [`bench_discrete`]), i.e. 40 `exp` and 40
/// divisions plus the 3 × 40 product and ‖φ‖².
fn bench_sigmoid_basis(c: &mut Criterion) {
    use controller_service::nets::discrete::{RandomSigmoidBasis, Regressor};
    use nalgebra::Vector3;
    let basis = RandomSigmoidBasis::<3, 40, 41>::new(5.0, 1).unwrap();
    let mut phi = Regressor::<41>::default();
    let mut k = 0u64;
    c.bench_function(
        "discrete_sigmoid_basis_floor (the 40 sigmoids of ex7_2_2's basis alone)",
        |b| {
            b.iter(|| {
                let t = k as f64;
                k += 1;
                let x2 = (0.0628 * t).sin();
                let xbar = Vector3::new(1.0, (0.0628 * (t - 1.0)).sin(), x2);
                basis.regressor_into(black_box(&xbar), &mut phi);
                black_box(phi.norm_sq)
            })
        },
    );
}

/// What the controller process does between receiving x_k and sending τ_k (the lockstep
/// loop's critical path): the scenario's `LoopController::control` and `state_values`, here
/// with the reference evaluated inside `control` (the process prepares it after the send, so
/// its critical path is this less the `prepare` figure); and, apart, what the process does
/// after the send: `advance` (the weight update) and `prepare` (the reference at t_{k+1}).
fn bench_critical_path(c: &mut Criterion, label: &str, name: &str) {
    let mut ctrl = controller_service::build_loop_controller(&scenario(name)).unwrap();
    let mut u = [0.0; 2];
    let mut values = [0.0; shared_types::sample::MAX_STATE_VALUES];
    let mut k = 0u64;
    let state = |k: u64| {
        let t = k as f64 * 1e-3;
        (
            t,
            [0.9 * t.sin(), 0.9 * t.cos(), 0.9 * t.cos(), -0.9 * t.sin()],
        )
    };
    c.bench_function(
        &format!("{label}: control + state_values (x_k to tau_k)"),
        |b| {
            b.iter(|| {
                let (t, x) = state(k);
                k += 1;
                ctrl.control(t, black_box(&x), &mut u);
                ctrl.state_values(&mut values);
                black_box((u, values))
            })
        },
    );
    c.bench_function(&format!("{label}: advance (after the send)"), |b| {
        b.iter(|| {
            ctrl.advance(black_box(1e-3));
        })
    });
    c.bench_function(&format!("{label}: prepare (after the send)"), |b| {
        b.iter(|| {
            let (t, _) = state(k);
            k += 1;
            ctrl.prepare(black_box(t));
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_flexible(
        c,
        "singular_perturbation_nn_step (ex5_3_1, slow NN x 10 + fast correction)",
        "ex5_3_1_flexible_link_eps026",
    );
    bench_flexible(
        c,
        "singular_perturbation_nn_no_correction_step (ex5_3_1)",
        "ex5_3_1_flexible_link_no_correction",
    );
    bench_discrete(
        c,
        "discrete_pd_step (ex7_pd_only: the loop, reference and state sweep without a net)",
        "ex7_pd_only",
    );
    bench_sigmoid_basis(c);
    bench_discrete(
        c,
        "discrete_one_layer_step (ex7_2_2, 40 sigmoids)",
        "ex7_2_2_one_layer",
    );
    bench_discrete(
        c,
        "discrete_three_layer_step (ex7_3_2, 2-20-20-1)",
        "ex7_3_2_three_layer",
    );
    bench_discrete(
        c,
        "discrete_fb_one_layer_step (ex8_3_2, f and g nets on 40 sigmoids)",
        "ex8_3_2_one_layer",
    );
    bench_discrete(
        c,
        "discrete_fb_multilayer_step (ex8_4_2, f and g nets 2-20-20-1)",
        "ex8_4_2_multilayer",
    );
    bench_discrete(
        c,
        "discrete_identifier_step (ex9_3_1, 4-20-20-2)",
        "ex9_3_1_identifier",
    );
    bench_rled(
        c,
        "rled_backstepping_nn_step (ex5_4_1, 2 nets x 10)",
        "ex5_4_1_rled_backstepping_nn",
    );
    bench_rled(c, "rled_pd_step (ex5_4_1)", "ex5_4_1_rled_pd");
    bench_controller(c, "two_layer_nn_step_L10 (ex4_3_1)", "ex4_3_1_two_layer_nn");
    bench_critical_path(c, "two_layer_nn_L10 (ex4_3_1)", "ex4_3_1_two_layer_nn");
    bench_controller(c, "flnn_step (ex4_2_1)", "ex4_2_1_flnn");
    bench_controller(
        c,
        "partitioned_nn_step (ex4_4, L = 6 per subnet)",
        "ex4_4_partitioned_nn",
    );
    bench_controller(c, "flnn_exact_basis_step (ex4_4)", "ex4_4_flnn_exact_basis");
    bench_controller(c, "adaptive_step (ex3_4_1)", "ex3_4_1_adaptive");
    bench_controller(
        c,
        "pd_computed_torque_step (ex3_3_1)",
        "ex3_3_1_pd_computed_torque",
    );
}

criterion_group!(controller, benches);
criterion_main!(controller);
