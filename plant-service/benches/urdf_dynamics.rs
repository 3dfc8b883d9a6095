//! The URDF rigid-body dynamics per control period: the two-joint URDF plant beside the
//! closed-form two-link arm (the same arm), one RK4 period (four forward-dynamics evaluations:
//! RNEA + CRBA + Cholesky) of the 6-joint robots/arm6.urdf, and the whole URDF plant period of
//! scenarios/arm6_two_layer_nn.toml (the same RK4 with friction, armature and effort clipping).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{SVector, Vector3};
use plant_service::arm::two_link::TwoLinkArm;
use plant_service::arm::urdf::UrdfArm;
use plant_service::plant::Plant;
use plant_service::rk4::rk4;
use shared_types::rigid_body::forward_dynamics::forward_dynamics;
use shared_types::rigid_body::urdf::load_urdf;
use shared_types::rigid_body::JointVec;
use shared_types::two_link_arm::ArmParams;
use shared_types::Vec2;
use std::path::Path;

fn robot(name: &str) -> shared_types::rigid_body::Chain {
    load_urdf(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../robots")
            .join(name),
    )
    .unwrap()
}

fn benches(c: &mut Criterion) {
    let torque = |t: f64| [10.0 * t.sin(), 5.0 * t.cos()];
    let mut closed = TwoLinkArm::new(ArmParams::default(), Vec2::zeros(), Vec2::zeros(), 1);
    let mut k = 0u64;
    c.bench_function("two_link_closed_form_period_1ms", |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            closed.step(t, 1e-3, black_box(&torque(t)));
            black_box(closed.state()[0])
        })
    });
    let g = Vector3::new(0.0, -9.8, 0.0);
    let zero = JointVec::zeros();
    let mut urdf = UrdfArm::new(robot("two_link.urdf"), g, &zero, &zero, 1);
    let mut k = 0u64;
    c.bench_function("two_link_urdf_period_1ms", |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            urdf.step(t, 1e-3, black_box(&torque(t)));
            black_box(urdf.state()[0])
        })
    });
    let arm6 = robot("arm6.urdf");
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut x = SVector::<f64, 12>::zeros();
    let mut k = 0u64;
    c.bench_function("arm6_urdf_rk4_period_1ms", |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            let mut tau = JointVec::zeros();
            for i in 0..6 {
                tau[i] = 2.0 * (t + i as f64).sin();
            }
            let f = |_t: f64, x: &SVector<f64, 12>| {
                let (mut q, mut dq) = (JointVec::zeros(), JointVec::zeros());
                for i in 0..6 {
                    q[i] = x[i];
                    dq[i] = x[6 + i];
                }
                let ddq = forward_dynamics(&arm6, &g, &q, &dq, &tau).unwrap();
                let mut dx = SVector::<f64, 12>::zeros();
                for i in 0..6 {
                    dx[i] = dq[i];
                    dx[6 + i] = ddq[i];
                }
                dx
            };
            x = rk4(f, t, black_box(&x), 1e-3, 1);
            // Keep the arm near its working range (it falls under gravity otherwise).
            if x.amax() > 10.0 {
                x = SVector::zeros();
            }
            black_box(x[0])
        })
    });
    let scenario = shared_types::Scenario::load(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/arm6_two_layer_nn.toml"),
    )
    .unwrap();
    let shared_types::config::PlantConfig::Urdf(cfg) = &scenario.plant else {
        panic!("arm6_two_layer_nn has a URDF plant")
    };
    let mut plant = UrdfArm::from_config(cfg, 1);
    let start = plant.save_state();
    let mut k = 0u64;
    c.bench_function("arm6_urdf_plant_period_1ms", |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            let mut tau = [0.0; 6];
            for (i, v) in tau.iter_mut().enumerate() {
                *v = 20.0 * (t + i as f64).sin();
            }
            plant.step(t, 1e-3, black_box(&tau));
            if plant.state().iter().any(|v| v.abs() > 10.0) {
                plant.restore_state(&start).unwrap();
            }
            black_box(plant.state()[0])
        })
    });
}

criterion_group!(urdf, benches);
criterion_main!(urdf);
