//! Per-law unit tests of the robot-arm controllers of chapters 3 and 4.
//!
//! Each test builds a controller through its public constructor, draws random samples (and, for
//! the NN laws, random weights) from a seeded SplitMix64, calls `torque` then `advance(h)`, and
//! compares
//!
//! * the returned τ with the table's control law, and
//! * the measured state rate (state_after − state_before)/h with the table's tuning law,
//!
//! both evaluated independently here from the sample with nalgebra, written out as in the
//! equation sheet (`/work/shared/book/equations.md`). Tolerances are relative 1e-12, so a sign,
//! factor or ordering error (e.g. a V law that used W_{k+1}) fails. Where the code makes a
//! documented reconstruction choice (docs/book/ch3.md and ch4.md, "choices", module docs, [rec]) the test checks that
//! choice and names it.

use controller_service::arm::classical::adaptive::{Adaptive, AdaptiveGains};
use controller_service::arm::classical::computed_torque::{PdComputedTorque, PidComputedTorque};
use controller_service::arm::classical::independent_joint_pd::IndependentJointPd;
use controller_service::arm::classical::pd_gravity::PdGravity;
use controller_service::arm::classical::robust_saturation::RobustSaturation;
use controller_service::arm::nn::functional_link::{
    FlnnGains, FunctionalLinkNn, PHYSICS_BASIS_LEN,
};
use controller_service::arm::nn::no_nn::NoNn;
use controller_service::arm::nn::two_layer::{InitialWeights, TwoLayerGains, TwoLayerNn, N_IN};
use controller_service::{ArmControlLaw, ArmSample, Vec2};
use nalgebra::{DMatrix, DVector, Matrix2};
use shared_types::config::{
    FlnnBasis, FlnnTuning, IdealWLaw, RegressionKind, TwoLayerTuning, MAX_HIDDEN,
};
use shared_types::rng::SplitMix64;
use shared_types::two_link_arm::ArmParams;

/// Relative tolerance of every comparison.
const TOL: f64 = 1e-12;
/// Random samples per configuration.
const SAMPLES: usize = 200;

// ------------------------------------------------------------------------------ helpers

struct Rng(SplitMix64);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }
    fn u(&mut self, lo: f64, hi: f64) -> f64 {
        self.0.uniform(lo, hi)
    }
    fn seed(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// A control period: 2⁻¹⁰ ≈ 1 ms, 2⁻⁶ or 2⁻³ s. Powers of two keep h·θ̇ exact, so
    /// (θ_{k+1} − θ_k)/h carries only the rounding of one addition.
    fn h(&mut self) -> f64 {
        [1.0 / 1024.0, 1.0 / 64.0, 1.0 / 8.0][(self.0.next_u64() % 3) as usize]
    }
}

/// A random sample: reference anywhere, measured state near it (‖e‖ ≤ √2, ‖ė‖ ≤ 2√2).
fn random_sample(rng: &mut Rng) -> ArmSample {
    let pi = std::f64::consts::PI;
    let qd = Vec2::new(rng.u(-pi, pi), rng.u(-pi, pi));
    let dqd = Vec2::new(rng.u(-2.0, 2.0), rng.u(-2.0, 2.0));
    let ddqd = Vec2::new(rng.u(-5.0, 5.0), rng.u(-5.0, 5.0));
    ArmSample {
        q: qd + Vec2::new(rng.u(-1.0, 1.0), rng.u(-1.0, 1.0)),
        dq: dqd + Vec2::new(rng.u(-2.0, 2.0), rng.u(-2.0, 2.0)),
        qd,
        dqd,
        ddqd,
    }
}

fn random_arm(rng: &mut Rng) -> ArmParams {
    ArmParams {
        m1: rng.u(0.2, 5.0),
        m2: rng.u(0.2, 5.0),
        a1: rng.u(0.3, 2.0),
        a2: rng.u(0.3, 2.0),
        g: rng.u(1.0, 10.0),
    }
}

/// `max |got − want| ≤ TOL · scale`, `scale` the size of the terms that make up `want`.
fn assert_close(what: &str, k: usize, got: &[f64], want: &[f64], scale: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let err = got
        .iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        err <= TOL * scale,
        "{what}, sample {k}: max |got − want| = {err:e} > {TOL:e} · {scale:e}\n got  {got:?}\n want {want:?}"
    );
}

fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

fn dvec(v: &Vec2) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

/// e = q_d − q, ė = q̇_d − q̇, r = ė + Λ e (Notation, Λ = λ I).
fn errors(s: &ArmSample, lambda: f64) -> (Vec2, Vec2, Vec2) {
    let e = s.qd - s.q;
    let de = s.dqd - s.dq;
    (e, de, de + e * lambda)
}

/// ζ1 = q̈_d + Λ ė, ζ2 = q̇_d + Λ e (Ex 3.4.1).
fn zetas(s: &ArmSample, lambda: f64) -> (Vec2, Vec2) {
    let (e, de, _) = errors(s, lambda);
    (s.ddqd + de * lambda, s.dqd + e * lambda)
}

/// M(q), Vm(q, q̇) q̇ and G(q) of the two-link arm, written out from the equation sheet.
fn arm_terms(p: &ArmParams, q: &Vec2, dq: &Vec2) -> (Matrix2<f64>, Vec2, Vec2) {
    let ArmParams { m1, m2, a1, a2, g } = *p;
    let (c1, c2, s2, c12) = (q[0].cos(), q[1].cos(), q[1].sin(), (q[0] + q[1]).cos());
    let m11 = (m1 + m2) * a1 * a1 + m2 * a2 * a2 + 2.0 * m2 * a1 * a2 * c2;
    let m12 = m2 * a2 * a2 + m2 * a1 * a2 * c2;
    let m22 = m2 * a2 * a2;
    let (dq1, dq2) = (dq[0], dq[1]);
    // Vm q̇ = [ −m2 a1 a2 (2 q̇1 q̇2 + q̇2²) s2 , m2 a1 a2 q̇1² s2 ]
    let vmdq = Vec2::new(
        -m2 * a1 * a2 * (2.0 * dq1 * dq2 + dq2 * dq2) * s2,
        m2 * a1 * a2 * dq1 * dq1 * s2,
    );
    // G = [ (m1+m2) g a1 c1 + m2 g a2 c12 , m2 g a2 c12 ]
    let grav = Vec2::new(
        (m1 + m2) * g * a1 * c1 + m2 * g * a2 * c12,
        m2 * g * a2 * c12,
    );
    (Matrix2::new(m11, m12, m12, m22), vmdq, grav)
}

// ------------------------------------------------------------------ Ex 3.4.1 adaptive

/// The Ex 3.4.1 regression matrix as printed in the equation sheet ([lit, derived]).
fn regression_ex_3_4_1(p: &ArmParams, s: &ArmSample, z1: &Vec2, z2: &Vec2) -> Matrix2<f64> {
    let ArmParams { a1, a2, g, .. } = *p;
    let (q, dq) = (s.q, s.dq);
    let (c1, c2, s2, c12) = (q[0].cos(), q[1].cos(), q[1].sin(), (q[0] + q[1]).cos());
    let w11 = a1 * a1 * z1[0] + a1 * g * c1;
    let w12 = (a1 * a1 + a2 * a2 + 2.0 * a1 * a2 * c2) * z1[0] + (a2 * a2 + a1 * a2 * c2) * z1[1]
        - a1 * a2 * s2 * (dq[1] * z2[0] + (dq[0] + dq[1]) * z2[1])
        + a2 * g * c12
        + a1 * g * c1;
    let w21 = 0.0;
    let w22 = (a2 * a2 + a1 * a2 * c2) * z1[0]
        + a2 * a2 * z1[1]
        + a1 * a2 * s2 * dq[0] * z2[0]
        + a2 * g * c12;
    Matrix2::new(w11, w12, w21, w22)
}

fn check_adaptive(regression: RegressionKind, seed: u64) {
    let mut rng = Rng::new(seed);
    for k in 0..SAMPLES {
        let gains = AdaptiveGains {
            kv: rng.u(1.0, 50.0),
            lambda: rng.u(0.5, 10.0),
            gamma: rng.u(0.5, 20.0),
        };
        // The masses of the model are ignored (φ̂ replaces them); random anyway.
        let model = random_arm(&mut rng);
        let phi0 = Vec2::new(rng.u(-3.0, 3.0), rng.u(-3.0, 3.0));
        let mut c = Adaptive::new(gains, regression, phi0, model);
        let s = random_sample(&mut rng);
        let h = rng.h();
        let tau = c.torque(&s);
        c.advance(h);

        let (_, _, r) = errors(&s, gains.lambda);
        let (z1, z2) = zetas(&s, gains.lambda);
        let mut w = regression_ex_3_4_1(&model, &s, &z1, &z2);
        if regression == RegressionKind::Unmodelled {
            // docs/book/ch3.md and ch4.md, "choices", unmodelled regression (Fig. 3.4.4): W11 = a1² ζ1₁ (the link-1
            // gravity term a1 g c1 is dropped), every other entry unchanged.
            w[(0, 0)] = model.a1 * model.a1 * z1[0];
        }
        // Ex 3.4.1, eq. 3.4.13: τ = Kv r + W(x) φ̂.
        let tau_want = r * gains.kv + w * phi0;
        let scale = gains.kv * r.norm() + w.norm() * phi0.norm() + 1.0;
        assert_close("Ex 3.4.1 τ", k, tau.as_slice(), tau_want.as_slice(), scale);
        // Eq. 3.4.14: φ̂' = Γ Wᵀ r, Γ = γ I.
        let dphi_want = Matrix2::identity() * gains.gamma * w.transpose() * r;
        let dphi = (c.phi - phi0) / h;
        let scale = dphi_want.norm() + phi0.norm() + 1.0;
        assert_close(
            "Ex 3.4.1 φ̂'",
            k,
            dphi.as_slice(),
            dphi_want.as_slice(),
            scale,
        );
    }
}

#[test]
fn adaptive_torque_and_mass_estimate_rate_match_ex_3_4_1() {
    check_adaptive(RegressionKind::Full, 101);
}

#[test]
fn adaptive_unmodelled_regression_drops_link_1_gravity_from_w11_as_documented() {
    check_adaptive(RegressionKind::Unmodelled, 102);
}

// ------------------------------------------------------------- §3.3 computed torque etc.

#[test]
fn pd_computed_torque_matches_ex_3_3_1() {
    let mut rng = Rng::new(201);
    for k in 0..SAMPLES {
        let model = random_arm(&mut rng);
        let (kp, kv) = (rng.u(1.0, 200.0), rng.u(1.0, 40.0));
        let mut c = PdComputedTorque::new(kp, kv, model);
        let s = random_sample(&mut rng);
        let tau = c.torque(&s);
        // Ex 3.3.1: τ = M(q)(q̈_d + Kv ė + Kp e) + Vm q̇ + G.
        let (e, de, _) = errors(&s, 0.0);
        let (m, vmdq, g) = arm_terms(&model, &s.q, &s.dq);
        let u = s.ddqd + de * kv + e * kp;
        let want = m * u + vmdq + g;
        let scale = m.norm() * u.norm() + vmdq.norm() + g.norm() + 1.0;
        assert_close("PD-CT τ", k, tau.as_slice(), want.as_slice(), scale);
    }
}

#[test]
fn pid_computed_torque_integral_rate_is_e_and_torque_matches_pid_ct() {
    let mut rng = Rng::new(202);
    for run in 0..20 {
        let model = random_arm(&mut rng);
        let (kp, kv, ki) = (rng.u(1.0, 200.0), rng.u(1.0, 40.0), rng.u(0.1, 50.0));
        let mut c = PidComputedTorque::new(kp, kv, ki, model);
        // A run of samples, so that the integral ε is non-zero and its use in τ is checked.
        for step in 0..20 {
            let k = run * 20 + step;
            let s = random_sample(&mut rng);
            let h = rng.h();
            let eps0 = c.integral;
            let tau = c.torque(&s);
            c.advance(h);
            // PID-CT (§3.3): τ = M(q)(q̈_d + Kv ė + Kp e + Ki ε) + Vm q̇ + G, ε̇ = e.
            let (e, de, _) = errors(&s, 0.0);
            let (m, vmdq, g) = arm_terms(&model, &s.q, &s.dq);
            let u = s.ddqd + de * kv + e * kp + eps0 * ki;
            let want = m * u + vmdq + g;
            let scale = m.norm() * (u.norm() + ki * eps0.norm()) + vmdq.norm() + g.norm() + 1.0;
            assert_close("PID-CT τ", k, tau.as_slice(), want.as_slice(), scale);
            let deps = (c.integral - eps0) / h;
            let scale = e.norm() + eps0.norm() + 1.0;
            assert_close("PID-CT ε̇", k, deps.as_slice(), e.as_slice(), scale);
        }
    }
}

#[test]
fn pd_gravity_independent_joint_pd_and_no_nn_torques_match_their_laws() {
    let mut rng = Rng::new(203);
    for k in 0..SAMPLES {
        let model = random_arm(&mut rng);
        let (kp, kv, lambda) = (rng.u(1.0, 200.0), rng.u(1.0, 40.0), rng.u(0.5, 10.0));
        let s = random_sample(&mut rng);
        let (e, de, r) = errors(&s, lambda);
        let (_, _, g) = arm_terms(&model, &s.q, &s.dq);
        let scale = kv * de.norm() + kp * e.norm() + g.norm() + 1.0;
        // PD-gravity (§3.3): τ = Kv ė + Kp e + G(q).
        let tau = PdGravity::new(kp, kv, model).torque(&s);
        let want = de * kv + e * kp + g;
        assert_close("PD-gravity τ", k, tau.as_slice(), want.as_slice(), scale);
        // Classical independent-joint PD: τ = Kv ė + Kp e.
        let tau = IndependentJointPd::new(kp, kv).torque(&s);
        let want = de * kv + e * kp;
        assert_close(
            "independent PD τ",
            k,
            tau.as_slice(),
            want.as_slice(),
            scale,
        );
        // The PD loop of ch. 4 without a net: τ = Kv r.
        let tau = NoNn::new(kv, lambda).torque(&s);
        let want = r * kv;
        assert_close(
            "no-NN τ",
            k,
            tau.as_slice(),
            want.as_slice(),
            kv * r.norm() + 1.0,
        );
    }
}

#[test]
fn robust_saturation_torque_matches_eq_3_4_16_in_both_regions() {
    let mut rng = Rng::new(204);
    let (mut inside, mut outside) = (0, 0);
    for k in 0..SAMPLES {
        let model = random_arm(&mut rng);
        let (kv, lambda, bound) = (rng.u(1.0, 40.0), rng.u(0.5, 10.0), rng.u(0.1, 20.0));
        let s = random_sample(&mut rng);
        let (_, _, r) = errors(&s, lambda);
        let rn = r.norm();
        // ε on either side of ‖r‖, so both cases of (3.4.16) are taken.
        let epsilon = rn * rng.u(0.3, 3.0);
        let tau = RobustSaturation::new(kv, lambda, bound, epsilon, model).torque(&s);
        // Eq. 3.4.16 with f̂ = G(q) and F(x) = bound (docs/book/ch3.md and ch4.md, "choices"):
        // τ = f̂ + Kv r − v, v = −r F/‖r‖ if ‖r‖ ≥ ε, v = −r F/ε if ‖r‖ < ε.
        let v = if rn >= epsilon {
            outside += 1;
            -r * bound / rn
        } else {
            inside += 1;
            -r * bound / epsilon
        };
        let (_, _, g) = arm_terms(&model, &s.q, &s.dq);
        let want = g + r * kv - v;
        let scale = g.norm() + kv * rn + v.norm() + 1.0;
        assert_close("robust τ", k, tau.as_slice(), want.as_slice(), scale);
    }
    assert!(inside > 20 && outside > 20, "{inside} / {outside}");
}

// ------------------------------------------------------- Tables 4.2.1 / 4.2.2 (FLNN)

/// The physics basis as documented (docs/book/ch3.md and ch4.md, "choices", FLNN basis `physics`): 14 functions
/// [ζ1₁, ζ1₂, c2ζ1₁, c2ζ1₂, s2q̇1ζ2₁, s2q̇2ζ2₁, s2(q̇1+q̇2)ζ2₂, c1, c12, q̇1, q̇2, sgn q̇1,
/// sgn q̇2, 1].
fn physics_basis(s: &ArmSample, lambda: f64) -> DVector<f64> {
    let (z1, z2) = zetas(s, lambda);
    let (c1, c2, s2, c12) = (
        s.q[0].cos(),
        s.q[1].cos(),
        s.q[1].sin(),
        (s.q[0] + s.q[1]).cos(),
    );
    let (dq1, dq2) = (s.dq[0], s.dq[1]);
    DVector::from_vec(vec![
        z1[0],
        z1[1],
        c2 * z1[0],
        c2 * z1[1],
        s2 * dq1 * z2[0],
        s2 * dq2 * z2[0],
        s2 * (dq1 + dq2) * z2[1],
        c1,
        c12,
        dq1,
        dq2,
        dq1.signum(),
        dq2.signum(),
        1.0,
    ])
}

/// The §4.4.3 exact basis in the sheet's order (13 functions, no bias).
fn exact_basis(s: &ArmSample, lambda: f64) -> DVector<f64> {
    let (z1, z2) = zetas(s, lambda);
    let (c1, c2, s2, c12) = (
        s.q[0].cos(),
        s.q[1].cos(),
        s.q[1].sin(),
        (s.q[0] + s.q[1]).cos(),
    );
    let (dq1, dq2) = (s.dq[0], s.dq[1]);
    DVector::from_vec(vec![
        z1[0],
        z1[1],
        c2 * z1[0],
        c2 * z1[1],
        s2 * dq2 * z2[0],
        s2 * (dq1 + dq2) * z2[1],
        s2 * dq1 * z2[0],
        c1,
        c12,
        dq1,
        dq2,
        dq1.signum(),
        dq2.signum(),
    ])
}

/// NN input x = [1, eᵀ, ėᵀ, q_dᵀ, q̇_dᵀ, q̈_dᵀ]ᵀ (ch. 4, [lit]).
fn nn_input(s: &ArmSample) -> DVector<f64> {
    let e = s.qd - s.q;
    let de = s.dqd - s.dq;
    DVector::from_vec(vec![
        1.0, e[0], e[1], de[0], de[1], s.qd[0], s.qd[1], s.dqd[0], s.dqd[1], s.ddqd[0], s.ddqd[1],
    ])
}

fn check_flnn(tuning: FlnnTuning, basis: FlnnBasis, seed: u64) {
    let mut rng = Rng::new(seed);
    for k in 0..SAMPLES {
        let (kv, lambda, f, kappa) = (
            rng.u(1.0, 50.0),
            rng.u(0.5, 10.0),
            rng.u(0.5, 50.0),
            rng.u(0.01, 1.0),
        );
        // One F for every row, as Tables 4.2.1 / 4.2.2 print it; the exact basis is checked
        // with a separate F_G on its 6 rows that are not products with ζ.
        let f_g = if basis == FlnnBasis::Exact {
            2.5 * f
        } else {
            f
        };
        let gains = FlnnGains {
            kv,
            lambda,
            f,
            f_g,
            kappa,
        };
        let hidden = [1, 5, 10, 33, MAX_HIDDEN][k % 5];
        let mut c = FunctionalLinkNn::new(gains, tuning, basis, hidden, rng.seed());
        let s = random_sample(&mut rng);
        let phi = match basis {
            FlnnBasis::Physics => physics_basis(&s, gains.lambda),
            FlnnBasis::Exact => exact_basis(&s, gains.lambda),
            FlnnBasis::RandomSigmoid => {
                // φ = [1; σ(V₀ᵀ x)] with the fixed first layer V₀ (module docs).
                let v0 = c.basis_first_layer();
                let v0 = DMatrix::from_fn(N_IN, hidden, |i, j| v0[(i, j)]);
                assert!(v0.iter().all(|v| v.abs() <= 1.0) && v0.norm() > 0.0);
                let sig = (v0.transpose() * nn_input(&s)).map(sigmoid);
                DVector::from_fn(hidden + 1, |i, _| if i == 0 { 1.0 } else { sig[i - 1] })
            }
        };
        let n = phi.len();
        assert_eq!(c.basis_len, n);
        let full_w0 = {
            for i in 0..n {
                for col in 0..2 {
                    c.w[(i, col)] = rng.u(-1.0, 1.0);
                }
            }
            c.w
        };
        let w0 = DMatrix::from_fn(n, 2, |i, col| c.w[(i, col)]);
        let h = rng.h();
        let tau = c.torque(&s);
        c.advance(h);

        let (_, _, r) = errors(&s, gains.lambda);
        let r = dvec(&r);
        let rn = r.norm();
        // Tables 4.2.1 / 4.2.2: τ = Wᵀ φ(x) + Kv r.
        let nn = w0.transpose() * &phi;
        let tau_want = &nn + &r * gains.kv;
        let scale = nn.norm() + gains.kv * rn + 1.0;
        assert_close("FLNN τ", k, tau.as_slice(), tau_want.as_slice(), scale);

        // F on the first 7 rows (products with ζ), F_G on the rest (physics, exact bases).
        let f = DMatrix::<f64>::from_fn(n, n, |i, j| match (i == j, i < 7) {
            (false, _) => 0.0,
            (true, true) => gains.f,
            (true, false) if basis == FlnnBasis::RandomSigmoid => gains.f,
            (true, false) => gains.f_g,
        });
        // Table 4.2.1: Ẇ = F φ rᵀ.
        let backprop = &f * &phi * r.transpose();
        // Table 4.2.2 adds the e-modification −κ F ‖r‖ W.
        let emod = &f * &w0 * (gains.kappa * rn);
        let wdot_want = match tuning {
            FlnnTuning::Backprop => backprop.clone(),
            FlnnTuning::Emod => &backprop - &emod,
        };
        let wdot = DMatrix::from_fn(n, 2, |i, col| (c.w[(i, col)] - w0[(i, col)]) / h);
        let scale = backprop.norm() + emod.norm() + w0.norm() + 1.0;
        assert_close("FLNN Ẇ", k, wdot.as_slice(), wdot_want.as_slice(), scale);
        // Rows beyond the basis are not part of W and stay as they were.
        for i in n..c.w.nrows() {
            for col in 0..2 {
                assert_eq!(c.w[(i, col)], full_w0[(i, col)]);
            }
        }
    }
}

#[test]
fn flnn_backprop_torque_and_weight_rates_match_table_4_2_1_physics_basis() {
    check_flnn(FlnnTuning::Backprop, FlnnBasis::Physics, 301);
}

#[test]
fn flnn_backprop_torque_and_weight_rates_match_table_4_2_1_random_sigmoid_basis() {
    check_flnn(FlnnTuning::Backprop, FlnnBasis::RandomSigmoid, 302);
}

#[test]
fn flnn_emod_torque_and_weight_rates_match_table_4_2_2_physics_basis() {
    check_flnn(FlnnTuning::Emod, FlnnBasis::Physics, 303);
}

#[test]
fn flnn_emod_torque_and_weight_rates_match_table_4_2_2_random_sigmoid_basis() {
    check_flnn(FlnnTuning::Emod, FlnnBasis::RandomSigmoid, 304);
}

#[test]
fn flnn_torque_and_weight_rates_match_tables_4_2_1_and_4_2_2_exact_basis_with_f_g() {
    check_flnn(FlnnTuning::Backprop, FlnnBasis::Exact, 306);
    check_flnn(FlnnTuning::Emod, FlnnBasis::Exact, 307);
}

/// The module's claim: f(x) = M ζ1 + Vm ζ2 + G + F_v q̇ + F_c sgn q̇ is exactly Wᵀφ for a constant
/// W (§4.4.3 of the sheet, with the closed-form f1, f2 written there), so the physics-basis FLNN
/// has zero reconstruction error. The W below is read off f1, f2 for the documented basis order.
#[test]
fn flnn_physics_basis_represents_the_arm_function_exactly_with_the_closed_form_weights() {
    let mut rng = Rng::new(305);
    for k in 0..SAMPLES {
        let p = random_arm(&mut rng);
        let fv = [rng.u(0.0, 3.0), rng.u(0.0, 3.0)];
        let fc = [rng.u(0.0, 3.0), rng.u(0.0, 3.0)];
        let ArmParams { m1, m2, a1, a2, g } = p;
        let k12 = m2 * a1 * a2;
        #[rustfmt::skip]
        let w_ideal: [[f64; 2]; PHYSICS_BASIS_LEN] = [
            [(m1 + m2) * a1 * a1 + m2 * a2 * a2, m2 * a2 * a2], // ζ1₁
            [m2 * a2 * a2, m2 * a2 * a2],                       // ζ1₂
            [2.0 * k12, k12],                                   // c2 ζ1₁
            [k12, 0.0],                                         // c2 ζ1₂
            [0.0, k12],                                         // s2 q̇1 ζ2₁
            [-k12, 0.0],                                        // s2 q̇2 ζ2₁
            [-k12, 0.0],                                        // s2 (q̇1+q̇2) ζ2₂
            [(m1 + m2) * g * a1, 0.0],                          // c1
            [m2 * g * a2, m2 * g * a2],                         // c12
            [fv[0], 0.0],                                       // q̇1
            [0.0, fv[1]],                                       // q̇2
            [fc[0], 0.0],                                       // sgn q̇1
            [0.0, fc[1]],                                       // sgn q̇2
            [0.0, 0.0],                                         // 1
        ];
        let lambda = rng.u(0.5, 10.0);
        let gains = FlnnGains {
            kv: 0.0,
            lambda,
            f: 1.0,
            f_g: 1.0,
            kappa: 0.0,
        };
        let mut c = FunctionalLinkNn::new(gains, FlnnTuning::Backprop, FlnnBasis::Physics, 0, 0);
        for (i, row) in w_ideal.iter().enumerate() {
            c.w[(i, 0)] = row[0];
            c.w[(i, 1)] = row[1];
        }
        let s = random_sample(&mut rng);
        // With Kv = 0, τ = Wᵀφ.
        let tau = c.torque(&s);
        let (z1, z2) = zetas(&s, lambda);
        let f = p.mass_matrix(&s.q) * z1
            + p.coriolis_matrix(&s.q, &s.dq) * z2
            + p.gravity(&s.q)
            + Vec2::new(
                fv[0] * s.dq[0] + fc[0] * s.dq[0].signum(),
                fv[1] * s.dq[1] + fc[1] * s.dq[1].signum(),
            );
        let phi = physics_basis(&s, lambda);
        let scale = w_ideal
            .iter()
            .zip(phi.iter())
            .map(|(row, p)| (row[0].abs() + row[1].abs()) * p.abs())
            .sum::<f64>()
            + 1.0;
        assert_close("f = Wᵀφ", k, tau.as_slice(), f.as_slice(), scale);
    }
}

// ------------------------------------------------- Tables 4.3.1 / 4.3.2 / 4.3.3 (two-layer)

struct TwoLayerWant {
    tau: DVector<f64>,
    tau_scale: f64,
    wdot: DMatrix<f64>,
    w_scale: f64,
    vdot: DMatrix<f64>,
    v_scale: f64,
}

/// The two-layer laws from the sheet, with σ̄ = [1; σ(Vᵀx)] and σ̂' = [0; diag(σ(1 − σ))]
/// ((L+1) × L), F = f I, G = g I, evaluated at W_k, V_k.
fn two_layer_want(
    g: &TwoLayerGains,
    tuning: TwoLayerTuning,
    law: IdealWLaw,
    w: &DMatrix<f64>,
    v: &DMatrix<f64>,
    s: &ArmSample,
) -> TwoLayerWant {
    let l = v.ncols();
    let (_, _, r) = errors(s, g.lambda);
    let r = dvec(&r);
    let rt = r.transpose();
    let rn = r.norm();
    let x = nn_input(s);
    let sig = (v.transpose() * &x).map(sigmoid);
    let sig_bar = DVector::from_fn(l + 1, |i, _| if i == 0 { 1.0 } else { sig[i - 1] });
    let mut sig_p = DMatrix::<f64>::zeros(l + 1, l);
    for j in 0..l {
        sig_p[(j + 1, j)] = sig[j] * (1.0 - sig[j]);
    }
    let f = DMatrix::<f64>::identity(l + 1, l + 1) * g.f;
    let gg = DMatrix::<f64>::identity(N_IN, N_IN) * g.g;

    let w_backprop = &f * &sig_bar * &rt; // F σ̄ rᵀ
    let w_taylor = &f * &sig_p * v.transpose() * &x * &rt; // F σ̂' Vᵀx rᵀ
    let w_emod = &f * w * (g.kappa * rn); // κ F ‖r‖ W
    let v_backprop = &gg * &x * (sig_p.transpose() * w * &r).transpose(); // G x (σ̂'ᵀ W r)ᵀ
    let v_hebbian = &gg * &x * sig.transpose() * rn; // G ‖r‖ x σᵀ
    let v_emod = &gg * v * (g.kappa * rn); // κ G ‖r‖ V
    let (wdot, vdot) = match (tuning, law) {
        // Table 4.3.1 [rec], `ideal_w_law = "sheet"`: Ẇ = F σ̄ rᵀ, V̇ = G x (σ̂'ᵀ W r)ᵀ.
        (TwoLayerTuning::Ideal, IdealWLaw::Sheet) => (w_backprop.clone(), v_backprop.clone()),
        // Table 4.3.1 [rec], `ideal_w_law = "taylor_corrected"`: Ẇ = F (σ̄ − σ̂'Vᵀx) rᵀ.
        (TwoLayerTuning::Ideal, IdealWLaw::TaylorCorrected) => {
            (&w_backprop - &w_taylor, v_backprop.clone())
        }
        // Table 4.3.2: Ẇ = F σ̄ rᵀ − F σ̂' Vᵀx rᵀ − κ F ‖r‖ W, V̇ = G x (σ̂'ᵀ W r)ᵀ − κ G ‖r‖ V.
        (TwoLayerTuning::AugmentedBackprop, _) => {
            (&w_backprop - &w_taylor - &w_emod, &v_backprop - &v_emod)
        }
        // Table 4.3.3 [rec]: Ẇ = F σ̄ rᵀ − κ F ‖r‖ W, V̇ = G ‖r‖ x σᵀ − κ G ‖r‖ V.
        (TwoLayerTuning::Hebbian, _) => (&w_backprop - &w_emod, &v_hebbian - &v_emod),
    };
    // τ = Wᵀσ̄ + Kv r − v, v = −Kz (‖Z‖_F + Z_B) r, ‖Z‖_F² = ‖W‖_F² + ‖V‖_F² (Tables 4.3.2,
    // 4.3.3); v = 0 in the ideal case, Table 4.3.1 (Kz ignored, module docs).
    let nn = w.transpose() * &sig_bar;
    let z_norm = (w.norm_squared() + v.norm_squared()).sqrt();
    let robust = match tuning {
        TwoLayerTuning::Ideal => DVector::zeros(2),
        _ => -&r * (g.kz * (z_norm + g.zb)),
    };
    let tau = &nn + &r * g.kv - &robust;
    TwoLayerWant {
        tau,
        tau_scale: nn.norm() + g.kv * rn + robust.norm() + 1.0,
        wdot,
        w_scale: w_backprop.norm() + w_taylor.norm() + w_emod.norm() + w.norm() + 1.0,
        vdot,
        v_scale: v_backprop.norm() + v_hebbian.norm() + v_emod.norm() + v.norm() + 1.0,
    }
}

fn check_two_layer(tuning: TwoLayerTuning, law: IdealWLaw, seed: u64) {
    let mut rng = Rng::new(seed);
    for k in 0..SAMPLES {
        let gains = TwoLayerGains {
            kv: rng.u(1.0, 50.0),
            lambda: rng.u(0.5, 10.0),
            f: rng.u(0.5, 50.0),
            g: rng.u(0.5, 50.0),
            kappa: rng.u(0.01, 1.0),
            kz: rng.u(0.01, 1.0),
            zb: rng.u(0.1, 10.0),
        };
        let hidden = [1, 3, 10, 20, MAX_HIDDEN][k % 5];
        let init = InitialWeights::Random {
            seed: rng.seed(),
            scale: rng.u(0.05, 1.0),
        };
        let mut c = TwoLayerNn::new(gains, hidden, tuning, law, init);
        let mut w = *c.w();
        for i in 0..=hidden {
            for col in 0..2 {
                w[(i, col)] = rng.u(-1.0, 1.0);
            }
        }
        c.set_weights(*c.v(), w);
        let (full_w0, full_v0) = (*c.w(), *c.v());
        let w0 = DMatrix::from_fn(hidden + 1, 2, |i, col| c.w()[(i, col)]);
        let v0 = DMatrix::from_fn(N_IN, hidden, |i, j| c.v()[(i, j)]);
        let s = random_sample(&mut rng);
        let h = rng.h();
        let tau = c.torque(&s);
        c.advance(h);

        let want = two_layer_want(&gains, tuning, law, &w0, &v0, &s);
        assert_close(
            "two-layer τ",
            k,
            tau.as_slice(),
            want.tau.as_slice(),
            want.tau_scale,
        );
        let wdot = DMatrix::from_fn(hidden + 1, 2, |i, col| (c.w()[(i, col)] - w0[(i, col)]) / h);
        let vdot = DMatrix::from_fn(N_IN, hidden, |i, j| (c.v()[(i, j)] - v0[(i, j)]) / h);
        assert_close(
            "two-layer Ẇ",
            k,
            wdot.as_slice(),
            want.wdot.as_slice(),
            want.w_scale,
        );
        assert_close(
            "two-layer V̇",
            k,
            vdot.as_slice(),
            want.vdot.as_slice(),
            want.v_scale,
        );
        // Neurons beyond `hidden` are not part of the net and stay as they were.
        for i in hidden + 1..c.w().nrows() {
            for col in 0..2 {
                assert_eq!(c.w()[(i, col)], full_w0[(i, col)]);
            }
        }
        for j in hidden..c.v().ncols() {
            for i in 0..N_IN {
                assert_eq!(c.v()[(i, j)], full_v0[(i, j)]);
            }
        }
    }
}

#[test]
fn two_layer_ideal_sheet_law_torque_and_weight_rates_match_table_4_3_1() {
    check_two_layer(TwoLayerTuning::Ideal, IdealWLaw::Sheet, 401);
}

#[test]
fn two_layer_ideal_taylor_corrected_law_torque_and_weight_rates_match_documented_option() {
    check_two_layer(TwoLayerTuning::Ideal, IdealWLaw::TaylorCorrected, 402);
}

#[test]
fn two_layer_augmented_backprop_torque_and_weight_rates_match_table_4_3_2() {
    // The ideal-W-law option must not affect Table 4.3.2.
    check_two_layer(TwoLayerTuning::AugmentedBackprop, IdealWLaw::Sheet, 403);
    check_two_layer(
        TwoLayerTuning::AugmentedBackprop,
        IdealWLaw::TaylorCorrected,
        404,
    );
}

#[test]
fn two_layer_augmented_hebbian_torque_and_weight_rates_match_table_4_3_3() {
    check_two_layer(TwoLayerTuning::Hebbian, IdealWLaw::Sheet, 405);
    check_two_layer(TwoLayerTuning::Hebbian, IdealWLaw::TaylorCorrected, 406);
}
