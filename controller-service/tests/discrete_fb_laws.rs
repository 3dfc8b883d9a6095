//! The chapter 8 controllers (Tables 8.3.x / 8.4.x through [`FbController`]) and the Table
//! 9.3.1 identifier, step by step: the update waits for r(k+1) and precedes u(k+1), the g-net
//! moves only when I = 1, the floor keeps ĝ ≥ (1 + margin) g_low, the identifier's x̂ is its
//! one-step prediction, and saved states round-trip.

use controller_service::discrete::feedback::controller::{
    FbController, FbDesign, FbLeakage, FbNets,
};
use controller_service::discrete::feedback::multilayer::MultilayerFbNets;
use controller_service::discrete::feedback::one_layer::OneLayerFbNets;
use controller_service::discrete::feedback::switching::{RobustControl, SwitchingDesign};
use controller_service::discrete::identifier::{
    ExogenousInput, IdentifierDesign, IdentifierLoop, IdentifierNet,
};
use controller_service::discrete::tracking::{DiscreteLaw, TrackingGains};
use controller_service::nets::discrete::{LeakageNorm, LeakageRegressor, Rate};
use controller_service::LoopController;
use nalgebra::Vector3;

const GAINS: TrackingGains = TrackingGains {
    lambda1: 0.2,
    kv: 0.2,
};

fn design(g_floor: Option<f64>, s: f64) -> FbDesign {
    FbDesign {
        kv: 0.2,
        switching: SwitchingDesign {
            g_low: 0.5,
            s,
            gamma: 0.05_f64.min(0.69 / s),
            robust: RobustControl::CertaintyEquivalenceGLow,
        },
        leakage: None,
        g_floor,
        g_ceiling: None,
    }
}

fn one_layer() -> OneLayerFbNets<10, 11> {
    OneLayerFbNets::new(
        5.0,
        1,
        1.5,
        Rate::Projection {
            xi: 0.2,
            zeta: 1e-3,
        },
        Rate::Projection {
            xi: 0.01,
            zeta: 1e-3,
        },
    )
    .unwrap()
}

/// k = 0: f̂ = 0, ĝ = 1.5 (the bias weight), u_c = v/1.5, u = u_c + c(u_r − u_c). k = 1: the
/// update with r(1) runs first — Ŵ_f = α φ(0) r(1), Ŵ_g = [1.5, 0…] + β φ(0) u_c(0) r(1) — and
/// u(1) uses the updated weights.
#[test]
fn one_layer_update_waits_for_r_next_then_precedes_the_control() {
    let mut law = FbController::new(design(None, 10.0), one_layer());
    let s0 = GAINS.sample([0.5, -0.5], 0.0, 0.1, 0.2);
    let u0 = law.control(&s0);
    let u_c0 = s0.v / 1.5;
    let c0 = 0.5 * (0.05 * (u_c0.abs() - 10.0)).exp();
    assert!((u0 - (u_c0 + c0 * (s0.v / 0.5 - u_c0))).abs() < 1e-14);
    let (sw, f_hat, g_hat) = law.last().unwrap();
    assert!(sw.indicator);
    assert_eq!((f_hat, g_hat), (0.0, 1.5));

    let phi0 = law.nets.basis.eval(&Vector3::new(1.0, 0.5, -0.5));
    let sq = phi0.norm_squared();
    let alpha = 0.2 / (1e-3 + sq);
    let beta = 0.01 / (1e-3 + sq * u_c0 * u_c0);
    let s1 = GAINS.sample([-0.5, 0.3], 0.1, 0.2, 0.3);
    let u1 = law.control(&s1);
    let wf = phi0 * (alpha * s1.r);
    let mut wg = phi0 * (beta * u_c0 * s1.r);
    wg[0] += 1.5;
    assert!((law.nets.weights.f.w - wf).norm() < 1e-14);
    assert!((law.nets.weights.g.w - wg).norm() < 1e-14);
    let phi1 = law.nets.basis.eval(&Vector3::new(1.0, -0.5, 0.3));
    let u_c1 = (s1.v - wf.dot(&phi1)) / wg.dot(&phi1);
    let c1 = 0.5 * (0.05 * (u_c1.abs() - 10.0)).exp();
    let u_r1 = (s1.v - wf.dot(&phi1)) / 0.5;
    assert!((u1 - (u_c1 + c1 * (u_r1 - u_c1))).abs() < 1e-12);
}

/// With |u_c| > s the indicator is 0: the f-net still learns, the g-net stays frozen.
#[test]
fn g_net_is_frozen_while_the_indicator_is_off() {
    let mut law = FbController::new(design(None, 0.01), one_layer());
    let s0 = GAINS.sample([0.5, -0.5], 0.0, 0.1, 0.9);
    law.control(&s0);
    assert!(!law.last().unwrap().0.indicator);
    let g_before = law.nets.weights.g;
    law.control(&GAINS.sample([-0.5, 0.3], 0.1, 0.9, 0.3));
    assert_eq!(law.nets.weights.g, g_before);
    assert!(law.nets.weights.f.w.norm() > 0.0);
}

/// A g-net pushed below g_low is lifted to (1 + margin) g_low at the sample it controls.
#[test]
fn floor_projection_keeps_g_hat_above_g_low_at_every_sample() {
    let mut nets = one_layer();
    nets.weights.g.w *= 0.1; // ĝ ≈ 0.15 < g_low everywhere
    let mut law = FbController::new(design(Some(0.05), 10.0), nets);
    for k in 0..50 {
        let t = k as f64;
        let x = [(0.3 * t).sin(), (0.3 * t + 0.3).sin()];
        law.control(&GAINS.sample(x, 0.0, 0.1, 0.2));
        let (sw, _, g_hat) = law.last().unwrap();
        assert!(g_hat >= 0.525 - 1e-12, "k = {k}: {g_hat}");
        assert!(sw.indicator);
    }
    // Without the floor the same net starts with I = 0 (ĝ < g_low).
    let mut nets = one_layer();
    nets.weights.g.w *= 0.1;
    let mut law = FbController::new(design(None, 10.0), nets);
    law.control(&GAINS.sample([0.5, -0.5], 0.0, 0.1, 0.2));
    assert!(!law.last().unwrap().0.indicator);
}

/// A g-net pushed above g_high is lowered to g_high at the sample it controls, with or without
/// the floor, and the §8.5 monitor sees the weights from before both projections.
#[test]
fn ceiling_projection_keeps_g_hat_below_g_high_at_every_sample() {
    for g_floor in [Some(0.05), None] {
        let mut nets = one_layer();
        nets.weights.g.w *= 10.0; // ĝ ≈ 15 > g_high everywhere
        let before = nets.weights.g.w;
        let mut d = design(g_floor, 10.0);
        d.g_ceiling = Some(4.0);
        let mut law = FbController::new(d, nets);
        for k in 0..50 {
            let t = k as f64;
            let x = [(0.3 * t).sin(), (0.3 * t + 0.3).sin()];
            law.control(&GAINS.sample(x, 0.0, 0.1, 0.2));
            let (_, _, g_hat) = law.last().unwrap();
            assert!(g_hat <= 4.0 * (1.0 + 1e-12), "k = {k}: {g_hat}");
            if k == 0 {
                let (_, unprojected) = law.nets.g_net_view().unwrap();
                assert_eq!(unprojected, Some(before.as_slice()), "{g_floor:?}");
            }
        }
    }
}

/// The multilayer nets: ĝ(0) = g_init exactly (Ŵ_3g(0) = bias weight only), f̂(0) = 0, and the
/// Table 8.4.2 leakage shrinks every layer of the f-net even without error.
#[test]
fn multilayer_nets_start_at_g_init_and_leak_every_layer() {
    let rate = |xi| Rate::Projection { xi, zeta: 1e-3 };
    let nets = MultilayerFbNets::<10, 11>::new(
        [5.0, 1.0],
        1,
        1.5,
        [Rate::Fixed(1e-4), Rate::Fixed(1e-4), rate(0.2)],
        [Rate::Fixed(1e-4), Rate::Fixed(1e-4), rate(0.01)],
        [0.1, 0.1],
        0.2,
    )
    .unwrap();
    let e = nets.forward([0.3, -0.2]);
    let out = MultilayerFbNets::<10, 11>::outputs(&e);
    assert_eq!((out.f_hat, out.g_hat), (0.0, 1.5));
    let mut d = design(None, 10.0);
    d.leakage = Some(FbLeakage {
        delta: [0.1, 0.1, 0.1],
        rho: [0.1, 0.1, 0.1],
        norm: LeakageNorm::Induced2,
        g_regressor: LeakageRegressor::PhiUc,
    });
    let mut law = FbController::new(d, nets);
    let (n1_before, _) = law.nets.norms();
    // r = 0 at both samples: only the leakage (and the inner-layer contraction) acts.
    let s = GAINS.sample([0.0, 0.0], 0.0, 0.0, 0.0);
    law.control(&s);
    law.control(&s);
    let (n1_after, _) = law.nets.norms();
    assert!(n1_after < 0.95 * n1_before, "{n1_before} -> {n1_after}");
}

#[test]
fn fb_state_round_trips_through_learned() {
    let mut law = FbController::new(design(Some(0.05), 10.0), one_layer());
    for k in 0..20 {
        let t = k as f64;
        law.control(&GAINS.sample([t.sin(), t.cos()], 0.0, 0.1, 0.2));
    }
    let saved = law.learned();
    let mut other = FbController::new(design(Some(0.05), 10.0), one_layer());
    other.set_learned(saved);
    let s = GAINS.sample([0.2, 0.1], 0.0, 0.1, 0.2);
    assert_eq!(law.control(&s).to_bits(), other.control(&s).to_bits());
    assert_eq!(law.condition_counts(), other.condition_counts());
}

fn identifier() -> IdentifierLoop<10, 11> {
    let design = IdentifierDesign {
        kv: 0.2,
        kv_sign: 1.0,
        rates: [
            Rate::Fixed(1e-4),
            Rate::Fixed(1e-4),
            Rate::Projection {
                xi: 0.5,
                zeta: 1e-3,
            },
        ],
        b: [0.1, 0.1],
        leakage: None,
        input: ExogenousInput {
            amplitude: 1.0,
            period: 25.0,
            phase: 0.0,
        },
        late_from: 10.0,
    };
    let net = IdentifierNet::<10, 11>::random(5.0, 1.0, 1).unwrap();
    IdentifierLoop::new(design, net, "discrete_identifier")
}

/// The identifier outputs u(k) = sin(2πk/25); x̂(0) = x(0); x̂(1) = Ŵ3ᵀφ̂3(x(0), u(0)) + k_v x̃(0)
/// with Ŵ3(0) = 0 and x̃(0) = 0, i.e. 0, so x̃(1) = x(1).
#[test]
fn identifier_drives_the_plant_and_predicts_one_step_ahead() {
    let mut id = identifier();
    let mut u = [0.0];
    id.control(0.0, &[-0.5, 0.5, -0.5], &mut u);
    assert_eq!(u[0], 0.0);
    assert_eq!(id.last(), ([0.5, -0.5], [0.0, 0.0]));
    id.control(1.0, &[0.7, -0.5, 0.7], &mut u);
    assert!((u[0] - (std::f64::consts::TAU / 25.0).sin()).abs() < 1e-15);
    assert_eq!(id.last(), ([0.0, 0.0], [-0.5, 0.7]));
    // The update with x̃(1) moved Ŵ3 by α3 φ̂3(0) x̃(1)ᵀ: nonzero in both columns.
    assert!(id.net().w3.column(0).norm() > 0.0 && id.net().w3.column(1).norm() > 0.0);
    let mut names = Vec::new();
    id.run_figures(&mut |n, _| names.push(n));
    assert!(names.contains(&"identifier_relative_error_late"));
}

#[test]
fn identifier_state_round_trips() {
    let mut a = identifier();
    let mut u = [0.0];
    for k in 0..30 {
        let t = k as f64;
        a.control(t, &[t.cos(), t.sin(), t.cos()], &mut u);
    }
    let saved = a.save_state().unwrap();
    let mut b = identifier();
    b.restore_state(&saved).unwrap();
    let (mut ua, mut ub) = ([0.0], [0.0]);
    a.control(30.0, &[0.1, 0.2, 0.1], &mut ua);
    b.control(30.0, &[0.1, 0.2, 0.1], &mut ub);
    assert_eq!(a.last(), b.last());
    assert_eq!(a.figures(), b.figures());
}

/// Table 8.3.2's ρ-leakage as its update applies it: the factor c_g with which one step shrinks
/// Ŵ_g when the error is 0 (r(k+1) = 0, only the leakage acts), at the scenario's rates
/// (β = 0.01/(0.001 + ‖φ‖²u_c²)) for |u_c| from 1e-4 to s = 10. On ψ = φu_c (default)
/// β‖ψ‖² < ξ_g, so c_g = ρ‖I − βψψᵀ‖₂ = ρ exactly; on φ (the option) c_g = ρ|1 − β‖φ‖²|, which
/// for small |u_c| is ≈ ρ ξ_g‖φ‖²/ζ (> 100 ρ here) — the old reading, reproduced. The monitor's
/// ρ term (`conditions`) is the same number.
#[test]
fn g_net_leakage_is_rho_on_phi_uc_and_the_old_factor_on_phi() {
    const RHO: f64 = 1e-5;
    let x = [0.4, -0.3];
    for u_c in [1e-4, 1e-3, 1e-2, 0.1, 1.0, -3.0, 10.0] {
        for regressor in [LeakageRegressor::PhiUc, LeakageRegressor::Phi] {
            let leakage = FbLeakage {
                delta: [0.0, 0.0, 1e-4],
                rho: [0.0, 0.0, RHO],
                norm: LeakageNorm::Induced2,
                g_regressor: regressor,
            };
            let mut nets = OneLayerFbNets::<40, 41>::new(
                5.0,
                1,
                1.5,
                Rate::Projection {
                    xi: 0.2,
                    zeta: 1e-3,
                },
                Rate::Projection {
                    xi: 0.01,
                    zeta: 1e-3,
                },
            )
            .unwrap();
            let e = nets.forward(x);
            let rates = nets.rates(&e, u_c);
            let (cond, _) = nets.conditions(&e, &rates, u_c, true, Some(&leakage));
            let before = nets.weights.g.w[0];
            nets.update(&e, &rates, 0.0, 0.0, u_c, true, Some(&leakage));
            let c_g = 1.0 - nets.weights.g.w[0] / before;
            let beta_phi_sq = rates.1[2] * e.regressor.norm_sq;
            match regressor {
                LeakageRegressor::PhiUc => {
                    assert!(c_g <= RHO * (1.0 + 1e-9), "u_c {u_c}: c_g {c_g:e}");
                    assert!((c_g - RHO).abs() < 1e-9 * RHO, "u_c {u_c}: c_g {c_g:e}");
                }
                LeakageRegressor::Phi => {
                    let old = RHO * (1.0 - beta_phi_sq).abs().max(1.0);
                    assert!(
                        (c_g - old).abs() < 1e-9 * old,
                        "u_c {u_c}: {c_g:e} vs {old:e}"
                    );
                    if u_c.abs() <= 1e-3 {
                        assert!(c_g > 100.0 * RHO, "u_c {u_c}: c_g {c_g:e}");
                    }
                }
            }
            assert!(
                (cond.rho_term - c_g).abs() < 1e-9 * c_g,
                "{cond:?} vs {c_g:e}"
            );
        }
    }
}

/// The same for the output layer of Table 8.4.2's g-net: Ŵ_3g shrinks by ρ_3g with the norm on
/// φ̂_3g u_c, by ρ_3g|1 − β_3g‖φ̂_3g‖²| on φ̂_3g (r = 0: the output layer's target u_c r(k+1) is 0).
#[test]
fn multilayer_g_net_output_leakage_is_rho_on_phi_uc() {
    let rate = |xi| Rate::Projection { xi, zeta: 1e-3 };
    for u_c in [1e-3, 0.5] {
        for regressor in [LeakageRegressor::PhiUc, LeakageRegressor::Phi] {
            let leakage = FbLeakage {
                delta: [1e-4; 3],
                rho: [1e-4; 3],
                norm: LeakageNorm::Induced2,
                g_regressor: regressor,
            };
            let mut nets = MultilayerFbNets::<10, 11>::new(
                [5.0, 1.0],
                1,
                1.5,
                [Rate::Fixed(1e-4), Rate::Fixed(1e-4), rate(0.2)],
                [Rate::Fixed(1e-4), Rate::Fixed(1e-4), rate(0.01)],
                [0.1, 0.1],
                0.2,
            )
            .unwrap();
            let e = nets.forward([0.3, -0.2]);
            let rates = nets.rates(&e, u_c);
            let before = nets.weights.g.w3[0];
            nets.update(&e, &rates, 0.0, 0.0, u_c, true, Some(&leakage));
            let c_g = 1.0 - nets.weights.g.w3[0] / before;
            let expected = match regressor {
                LeakageRegressor::PhiUc => 1e-4,
                LeakageRegressor::Phi => 1e-4 * (1.0 - rates.1[2] * e.g.sq[2]).abs().max(1.0),
            };
            assert!(
                (c_g - expected).abs() < 1e-9 * expected,
                "{regressor:?} u_c {u_c}: {c_g:e}"
            );
            if regressor == LeakageRegressor::Phi && u_c < 0.01 {
                assert!(c_g > 10.0 * 1e-4, "{c_g:e}");
            }
        }
    }
}
