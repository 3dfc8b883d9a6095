//! One step (torque + weight update) of the n-joint Table 4.3.2 two-layer NN for
//! n ∈ {2, 3, 6, 7} joints and L ∈ {10, 20, 50} neurons, beside today's two-link law of
//! Ex 4.3.1 (L = 10) in the same run: the cost should grow as O(n·L) and n = 2, L = 10 should
//! cost what the two-link law costs.

use controller_service::arm::joints::law::{JointLaw, JointSample};
use controller_service::arm::joints::two_layer::JointTwoLayerNn;
use controller_service::arm::nn::two_layer::{InitialWeights, TwoLayerGains, TwoLayerNn};
use controller_service::{ArmControlLaw, ArmSample, Vec2};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use shared_types::config::{IdealWLaw, TwoLayerTuning};
use shared_types::rigid_body::JointVec;

/// Ex 4.3.1's gains.
const GAINS: TwoLayerGains = TwoLayerGains::EX_4_3_1;

fn benches(c: &mut Criterion) {
    let tuning = TwoLayerTuning::AugmentedBackprop;
    let init = InitialWeights::Deterministic;
    let mut two_link = TwoLayerNn::new(GAINS, 10, tuning, IdealWLaw::Sheet, init);
    let mut k = 0u64;
    c.bench_function("two_link_table_4_3_2_L10", |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            let s = ArmSample {
                q: Vec2::new(0.9 * t.sin(), 0.9 * t.cos()),
                dq: Vec2::new(0.9 * t.cos(), -0.9 * t.sin()),
                qd: Vec2::new(t.sin(), t.cos()),
                dqd: Vec2::new(t.cos(), -t.sin()),
                ddqd: Vec2::new(-t.sin(), -t.cos()),
            };
            let tau = two_link.torque(black_box(&s));
            two_link.advance(1e-3);
            black_box(tau)
        })
    });
    for n in [2usize, 3, 6, 7] {
        for l in [10usize, 20, 50] {
            let mut nn = JointTwoLayerNn::new(GAINS, n, l, tuning, IdealWLaw::Sheet, init);
            let mut s = JointSample::zeros(n);
            let mut tau = JointVec::zeros();
            let mut k = 0u64;
            c.bench_function(&format!("n_joint_table_4_3_2_n{n}_L{l}"), |b| {
                b.iter(|| {
                    let t = k as f64 * 1e-3;
                    k += 1;
                    for i in 0..n {
                        let (sn, cs) = (t + i as f64).sin_cos();
                        s.q[i] = 0.9 * sn;
                        s.dq[i] = 0.9 * cs;
                        s.qd[i] = sn;
                        s.dqd[i] = cs;
                        s.ddqd[i] = -sn;
                    }
                    nn.torque(black_box(&s), &mut tau);
                    nn.advance(1e-3);
                    black_box(tau[0])
                })
            });
        }
    }
}

criterion_group!(joint_step, benches);
criterion_main!(joint_step);
