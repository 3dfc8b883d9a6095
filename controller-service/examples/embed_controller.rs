//! Embedding a controller of this library in your own loop: the two-layer NN of Table 4.3.2
//! (Ex 4.3.1) from its scenario file drives an arm that the example integrates itself, with its
//! own (semi-implicit Euler) integrator and a payload the controller does not know about. The
//! controller only sees samples: `control(t_k, x_k, τ)` then `advance(h)`, the sampled-data
//! contract of docs/semantics.md.
//!
//! `cargo run --release -p controller-service --example embed_controller [-- SCENARIO.toml]`

use controller_service::build_loop_controller;
use shared_types::two_link_arm::{solve2, ArmParams};
use shared_types::{Scenario, Vec2};
use std::process::ExitCode;

fn main() -> ExitCode {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/ex4_3_1_two_layer_nn.toml"
        )
        .to_owned()
    });
    let scenario = match Scenario::load(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut controller = match build_loop_controller(&scenario) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // Your plant: the book's arm with 0.5 kg more on link 2 than any model assumes.
    let arm = ArmParams {
        m2: 2.8,
        ..ArmParams::default()
    };
    let h = scenario.run.period;
    let (mut q, mut dq) = (Vec2::zeros(), Vec2::zeros());
    let mut tau = [0.0; 2];
    let steps = scenario.steps();
    let mut worst_late: f64 = 0.0;
    for k in 0..=steps {
        let t = k as f64 * h;
        // the controller's sample: x = [q1, q2, dq1, dq2] → τ_k
        controller.control(t, &[q[0], q[1], dq[0], dq[1]], &mut tau);
        if !tau.iter().all(|v| v.is_finite()) {
            eprintln!("diverged at t = {t}: tau = {tau:?}");
            return ExitCode::from(3);
        }
        if 2 * k >= steps {
            worst_late = worst_late
                .max((t.sin() - q[0]).abs())
                .max((t.cos() - q[1]).abs());
        }
        if k == steps {
            break;
        }
        controller.advance(h);
        // your integrator: M q̈ = τ − V_m q̇ − G, semi-implicit Euler with 10 sub-steps
        let sub = h / 10.0;
        for _ in 0..10 {
            let rhs =
                Vec2::new(tau[0], tau[1]) - arm.coriolis_matrix(&q, &dq) * dq - arm.gravity(&q);
            dq += solve2(&arm.mass_matrix(&q), &rhs) * sub;
            q += dq * sub;
        }
    }
    println!(
        "{}: {steps} steps of your own loop; max |e| over the second half {worst_late:.4} rad",
        controller.kind()
    );
    if worst_late < 0.1 {
        ExitCode::SUCCESS
    } else {
        eprintln!("the controller did not track (max late error {worst_late} rad)");
        ExitCode::FAILURE
    }
}
