//! §7.4 / §8.5 passivity made measurable (equation sheet, §4.5 "Discrete time"; book eq.
//! 2.3.11: ΔL(k) = yᵀSu + uᵀRu − g(k)). On the teacher plant (`nonlinearity = "teacher_net"`:
//! f = Wᵀφ on the controller's own basis, W known, ε_N = 0) the one-layer laws of Tables
//! 7.2.1 / 7.2.2 and the f-net of Tables 8.3.1 / 8.3.2 have a known weight error
//! W̃(k) = W − Ŵ(k), and both the error system and that weight block can be balanced sample by
//! sample:
//!
//! **Error system** (§7.1.3, §8.3): r(k+1) = k_v r(k) + ζ(k), computed here from the plant
//! model as ζ(k) = f(x(k)) + g(x(k))u(k) + d(k) − v(k) (= W̃ᵀφ + d in chapter 7, f̃ + g̃u_c +
//! g u_d + d in chapter 8 [book, 8.3.81]). With L_r = r²:
//!
//! ```text
//! ΔL_r = 2 (k_v r)ζ + ζ² − (1 − k_v²) r²        y = k_v r, u = ζ, S = 2, R = 1, g = (1 − k_v²) r²
//! ```
//!
//! SSP for |k_v| < 1 (the dissipation is quadratic in the state r).
//!
//! **Weight block** (Table 7.2.2 with c(k) = Γ‖I − α φφᵀ‖, c = 0 for Table 7.2.1), Ŵ(k+1) =
//! (1 − c)Ŵ(k) + α φ(k) r(k+1), so W̃(k+1) = W̃(k) − α φ r(k+1) + c Ŵ(k). With L_W = (1/α)‖W̃‖²_F
//! (α = α(k), the step's rate), ψ = W̃ᵀφ, f̂ = Ŵᵀφ, r₊ = r(k+1), exactly (the chapter 8 f-net
//! has the same law with c = δ‖I − αφφᵀ‖):
//!
//! ```text
//! ΔL_W = −2 r₊ ψ + α‖φ‖² r₊² − g_W(k)          u = r₊, y = −ψ, S = 2, R = α‖φ‖²
//! g_W  = 2c r₊ f̂ − (2c/α)⟨W̃, Ŵ⟩ − (c²/α)‖Ŵ‖²
//!      = (c(2 − c)/α)‖W̃‖² − (2c(1 − c)/α)⟨W̃, W⟩ − (c²/α)‖W‖² + 2c r₊ f̂
//! ```
//!
//! Γ = 0: g_W ≡ 0, the map r₊ → −ψ is lossless up to the α‖φ‖²r₊² term (passive, not SSP).
//! Γ > 0: g_W grows as (c(2 − c)/α)‖W̃‖², strictly positive for large ‖W̃‖ (SSP in the book's
//! sense, "up to lower-order terms"). With a rate that varies (the projection α(k) of chapter
//! 8) the storage is L_W = (1/α₀)‖W̃‖²_F, α₀ = α(0), and each step's supply and dissipation
//! carry the factor α(k)/α₀ (1 for a fixed α), so L_W telescopes over the run.
//! [`OneLayerPassivity`] evaluates both sides of both
//! identities from the controller's actual Ŵ ([`OneLayerView`]) and reports the residuals,
//! the storages, the supplies and the dissipations.

use crate::closed_loop::run_in_process;
use crate::discrete_brunovsky::DiscreteBrunovsky;
use controller_service::one_layer_view::OneLayerView;
use controller_service::saved_state::{SavedState, StateError};
use controller_service::LoopController;
use shared_types::config::{ControllerConfig, PlantConfig, Scenario};

/// The largest basis (40 hidden units + bias) of the one-layer nets.
pub const MAX_BASIS: usize = 41;

/// What sample k leaves for the balance of step k → k + 1.
#[derive(Debug, Clone, Copy)]
struct Pending {
    w_hat: [f64; MAX_BASIS],
    phi: [f64; MAX_BASIS],
    alpha: f64,
    r: f64,
    kv: f64,
    c: f64,
    /// f(x(k)), g(x(k)), d(k) from the plant model; u(k) and v(k) of the loop.
    f: f64,
    g: f64,
    d: f64,
    u: f64,
    v: f64,
}

/// Both sides of both identities for one step k → k + 1.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepBalance {
    /// k.
    pub k: u64,
    /// ‖W̃(k)‖_F and ‖W̃(k+1)‖_F.
    pub weight_error: f64,
    pub weight_error_next: f64,
    /// L_W(k), L_W(k+1) (both with 1/α₀).
    pub storage_w: f64,
    pub storage_w_next: f64,
    /// (α(k)/α₀)(−2 r₊ψ + α‖φ‖² r₊²).
    pub supply_w: f64,
    /// (α(k)/α₀) g_W(k).
    pub dissipation_w: f64,
    /// (α(k)/α₀)(c(2 − c)/α)‖W̃(k)‖², the leading part.
    pub dissipation_w_quadratic: f64,
    /// ΔL_W − (supply_w − dissipation_w).
    pub residual_w: f64,
    /// L_r(k) = r(k)², L_r(k+1).
    pub storage_r: f64,
    pub storage_r_next: f64,
    /// 2 k_v r ζ + ζ².
    pub supply_r: f64,
    /// (1 − k_v²) r².
    pub dissipation_r: f64,
    /// ΔL_r − (supply_r − dissipation_r).
    pub residual_r: f64,
    /// ζ(k) = f(x(k)) + g(x(k))u(k) + d(k) − v(k).
    pub zeta: f64,
    /// α(k)/α₀ (1 for a fixed rate).
    pub rate_ratio: f64,
}

/// Whole-run figures (summary.json's `passivity` object; README "Passivity").
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct PassivityFigures {
    /// Steps balanced (N for a completed run).
    pub steps: u64,
    pub storage_w_initial: f64,
    pub storage_w_final: f64,
    pub storage_w_max: f64,
    pub weight_error_initial: f64,
    pub weight_error_final: f64,
    pub weight_error_max: f64,
    /// Σ (α(k)/α₀)(−2 r₊ψ + α‖φ‖² r₊²).
    pub supply_w_total: f64,
    /// Σ (α(k)/α₀) g_W (0 without leakage).
    pub dissipation_total: f64,
    pub dissipation_min: f64,
    /// Steps with g_W > 0.
    pub dissipation_positive_steps: u64,
    /// storage_w_final − storage_w_initial − (supply_w_total − dissipation_total): the
    /// telescoped identity.
    pub balance_w_residual: f64,
    pub storage_r_initial: f64,
    pub storage_r_final: f64,
    pub supply_r_total: f64,
    pub dissipation_r_total: f64,
    /// max |ΔL − (supply − g)| over the steps, both identities.
    pub identity_max_residual: f64,
    /// The same relative: L_W's to the step's larger storage, L_r's to the larger of |r(k)|,
    /// |r(k+1)|, |ζ(k)| (its round-off is first order in theirs).
    pub identity_max_relative_residual: f64,
    pub identity_w_max_relative_residual: f64,
    pub identity_r_max_relative_residual: f64,
}

/// The §7.4 balance of a one-layer controller on a teacher plant, sample by sample.
#[derive(Debug, Clone)]
pub struct OneLayerPassivity {
    model: DiscreteBrunovsky,
    /// The ideal weights W (`n` entries used).
    w: [f64; MAX_BASIS],
    n: usize,
    pending: Option<Pending>,
    /// α₀ = α(0), the weight of L_W.
    alpha0: Option<f64>,
    figures: PassivityFigures,
}

impl OneLayerPassivity {
    /// For a teacher plant; None for any other model.
    pub fn new(model: DiscreteBrunovsky) -> Option<Self> {
        let teacher = model.nonlinearity.teacher_weights()?;
        if teacher.len() > MAX_BASIS {
            return None;
        }
        let mut w = [0.0; MAX_BASIS];
        w[..teacher.len()].copy_from_slice(teacher);
        Some(Self {
            model,
            w,
            n: teacher.len(),
            pending: None,
            alpha0: None,
            figures: PassivityFigures::default(),
        })
    }

    /// The monitor of a scenario with a Table 7.2.1 / 7.2.2 or 8.3.1 / 8.3.2 controller on a
    /// teacher plant; None for every other scenario.
    pub fn for_scenario(s: &Scenario) -> Option<Self> {
        let PlantConfig::DiscreteBrunovsky(p) = &s.plant else {
            return None;
        };
        match s.controller {
            ControllerConfig::DiscreteOneLayerPe(_)
            | ControllerConfig::DiscreteOneLayer(_)
            | ControllerConfig::DiscreteFbOneLayerPe(_)
            | ControllerConfig::DiscreteFbOneLayer(_) => {
                Self::new(DiscreteBrunovsky::from_config(p))
            }
            _ => None,
        }
    }

    /// The controller's net right after its `control` at t_k for the plant state `x`
    /// (`[y, x1, x2]`), which answered `u`: balances step k − 1 → k (None at the first sample,
    /// or when the view does not fit W) and keeps what step k → k + 1 needs.
    pub fn observe(
        &mut self,
        t: f64,
        x: &[f64],
        u: f64,
        view: &OneLayerView<'_>,
    ) -> Option<StepBalance> {
        let n = self.n;
        if view.w_hat.len() != n || view.phi.len() != n || x.len() < 3 {
            return None;
        }
        let balance = self.pending.map(|p| self.balance(&p, view));
        if let Some(b) = &balance {
            self.record(b);
        }
        let xs = [x[1], x[2]];
        let phi_sq: f64 = view.phi.iter().map(|p| p * p).sum();
        let mut pending = Pending {
            w_hat: [0.0; MAX_BASIS],
            phi: [0.0; MAX_BASIS],
            alpha: view.alpha,
            r: view.r,
            kv: view.kv,
            // The shrink factor exactly as the law computes it (discrete_nn::delta_update).
            c: view
                .leakage
                .map_or(0.0, |l| l.gamma * l.norm.of(view.alpha * phi_sq, n)),
            f: self.model.f(&xs),
            g: self.model.g(&xs),
            d: self.model.disturbance(t),
            u,
            v: view.v,
        };
        self.alpha0.get_or_insert(view.alpha);
        pending.w_hat[..n].copy_from_slice(view.w_hat);
        pending.phi[..n].copy_from_slice(view.phi);
        self.pending = Some(pending);
        balance
    }

    /// Step k → k + 1 from sample k's `p` and sample k + 1's view (Ŵ(k+1), r(k+1)).
    fn balance(&self, p: &Pending, next: &OneLayerView<'_>) -> StepBalance {
        let n = self.n;
        let (a, c, r_next) = (p.alpha, p.c, next.r);
        let a0 = self.alpha0.unwrap_or(a);
        // ΔL_W with 1/α₀ is (α(k)/α₀) times the step's identity in 1/α(k).
        let scale = a / a0;
        let (mut wt_sq, mut wt_next_sq, mut psi, mut f_hat, mut phi_sq) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut cross, mut w_hat_sq) = (0.0, 0.0);
        for i in 0..n {
            let wt = self.w[i] - p.w_hat[i];
            let wt_next = self.w[i] - next.w_hat[i];
            wt_sq += wt * wt;
            wt_next_sq += wt_next * wt_next;
            psi += wt * p.phi[i];
            f_hat += p.w_hat[i] * p.phi[i];
            phi_sq += p.phi[i] * p.phi[i];
            cross += wt * p.w_hat[i];
            w_hat_sq += p.w_hat[i] * p.w_hat[i];
        }
        let (storage_w, storage_w_next) = (wt_sq / a0, wt_next_sq / a0);
        let supply_w = scale * (-2.0 * r_next * psi + a * phi_sq * r_next * r_next);
        let dissipation_w =
            scale * (2.0 * c * r_next * f_hat - 2.0 * c / a * cross - c * c / a * w_hat_sq);
        let zeta = p.f + p.g * p.u + p.d - p.v;
        let (storage_r, storage_r_next) = (p.r * p.r, r_next * r_next);
        let supply_r = 2.0 * p.kv * p.r * zeta + zeta * zeta;
        let dissipation_r = (1.0 - p.kv * p.kv) * p.r * p.r;
        StepBalance {
            k: self.figures.steps,
            weight_error: wt_sq.sqrt(),
            weight_error_next: wt_next_sq.sqrt(),
            storage_w,
            storage_w_next,
            supply_w,
            dissipation_w,
            dissipation_w_quadratic: scale * c * (2.0 - c) / a * wt_sq,
            residual_w: (storage_w_next - storage_w) - (supply_w - dissipation_w),
            storage_r,
            storage_r_next,
            supply_r,
            dissipation_r,
            residual_r: (storage_r_next - storage_r) - (supply_r - dissipation_r),
            zeta,
            rate_ratio: scale,
        }
    }

    fn record(&mut self, b: &StepBalance) {
        let f = &mut self.figures;
        if f.steps == 0 {
            f.storage_w_initial = b.storage_w;
            f.weight_error_initial = b.weight_error;
            f.storage_r_initial = b.storage_r;
            f.storage_w_max = b.storage_w;
            f.weight_error_max = b.weight_error;
            f.dissipation_min = b.dissipation_w;
        }
        f.steps += 1;
        f.storage_w_final = b.storage_w_next;
        f.weight_error_final = b.weight_error_next;
        f.storage_r_final = b.storage_r_next;
        f.storage_w_max = f.storage_w_max.max(b.storage_w_next);
        f.weight_error_max = f.weight_error_max.max(b.weight_error_next);
        f.supply_w_total += b.supply_w;
        f.dissipation_total += b.dissipation_w;
        f.dissipation_min = f.dissipation_min.min(b.dissipation_w);
        f.dissipation_positive_steps += u64::from(b.dissipation_w > 0.0);
        f.supply_r_total += b.supply_r;
        f.dissipation_r_total += b.dissipation_r;
        f.balance_w_residual =
            (f.storage_w_final - f.storage_w_initial) - (f.supply_w_total - f.dissipation_total);
        // L_W's residual against the step's larger storage; L_r's against the larger of |r(k)|,
        // |r(k+1)|, |ζ(k)|: it is first order in their round-off, and r, ζ are differences of
        // O(1) signals (x − x_d, f − f̂), so r² would overstate it when r is small.
        let rel_w = b.residual_w.abs() / b.storage_w.max(b.storage_w_next).max(f64::MIN_POSITIVE);
        let r_scale = b.storage_r.max(b.storage_r_next).sqrt().max(b.zeta.abs());
        let rel_r = b.residual_r.abs() / r_scale.max(f64::MIN_POSITIVE);
        f.identity_w_max_relative_residual = f.identity_w_max_relative_residual.max(rel_w);
        f.identity_r_max_relative_residual = f.identity_r_max_relative_residual.max(rel_r);
        f.identity_max_relative_residual = f
            .identity_w_max_relative_residual
            .max(f.identity_r_max_relative_residual);
        f.identity_max_residual = f
            .identity_max_residual
            .max(b.residual_w.abs())
            .max(b.residual_r.abs());
    }

    /// The figures so far.
    pub fn figures(&self) -> PassivityFigures {
        self.figures
    }
}

/// A controller whose every `control` is followed by the monitor's `observe` (the runner's
/// observer cannot see the controller); everything else is forwarded unchanged, so the loop's
/// numbers are the same as without it.
pub struct Monitored<'a, F: FnMut(&StepBalance)> {
    pub inner: &'a mut dyn LoopController,
    pub monitor: &'a mut OneLayerPassivity,
    /// Called with every step's balance.
    pub on_step: F,
}

impl<F: FnMut(&StepBalance) + Send> LoopController for Monitored<'_, F> {
    #[inline]
    fn control(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        self.inner.control(t, x, u);
        if let Some(view) = self.inner.one_layer_view() {
            if let Some(b) = self.monitor.observe(t, x, u[0], &view) {
                (self.on_step)(&b);
            }
        }
    }
    fn advance(&mut self, h: f64) {
        self.inner.advance(h)
    }
    fn r_norm(&self) -> f64 {
        self.inner.r_norm()
    }
    fn state_names(&self) -> &'static [&'static str] {
        self.inner.state_names()
    }
    fn state_values(&self, out: &mut [f64]) {
        self.inner.state_values(out)
    }
    fn weight_norm_names(&self) -> &'static [&'static str] {
        self.inner.weight_norm_names()
    }
    fn weight_norms(&self, out: &mut [f64]) {
        self.inner.weight_norms(out)
    }
    fn kind(&self) -> &'static str {
        self.inner.kind()
    }
    fn save_state(&self) -> Result<SavedState, StateError> {
        self.inner.save_state()
    }
    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        self.inner.restore_state(s)
    }
    fn run_figures(&self, out: &mut dyn FnMut(&'static str, f64)) {
        self.inner.run_figures(out)
    }
    fn one_layer_view(&self) -> Option<OneLayerView<'_>> {
        self.inner.one_layer_view()
    }
}

/// Runs scenario `s` on the pure core (plant, controller, [`run_in_process`]) with the monitor,
/// calling `on_step` with every step's balance; None if `s` is not a one-layer controller on
/// a teacher plant, or if its controller cannot be built.
pub fn run_monitored(
    s: &Scenario,
    on_step: impl FnMut(&StepBalance) + Send,
) -> Option<PassivityFigures> {
    let mut monitor = OneLayerPassivity::for_scenario(s)?;
    let mut plant = crate::setup::build_plant(s);
    let mut controller = crate::setup::build_controller(s).ok()?;
    let mut probed = Monitored {
        inner: controller.as_mut(),
        monitor: &mut monitor,
        on_step,
    };
    run_in_process(plant.as_mut(), &mut probed, s.run.period, s.steps(), |_| {
        std::ops::ControlFlow::Continue(())
    });
    Some(monitor.figures())
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller_service::discrete_nn::{
        Leakage, LeakageNorm, OneLayerNet, RandomSigmoidBasis, Regressor,
    };
    use nalgebra::{SVector, Vector1, Vector3};
    use shared_types::config::{
        DiscreteBrunovskyConfig, DiscreteDisturbanceConfig, DiscreteNonlinearity, TeacherNetConfig,
    };

    fn teacher_model() -> DiscreteBrunovsky {
        DiscreteBrunovsky::from_config(&DiscreteBrunovskyConfig {
            nonlinearity: DiscreteNonlinearity::TeacherNet,
            g_bias: 1.0,
            g_amplitude: 0.0,
            disturbance: DiscreteDisturbanceConfig {
                amplitude: 0.05,
                period: 13.0,
            },
            x0: [0.0; 2],
            teacher: Some(TeacherNetConfig {
                hidden: 10,
                v0_half_width: 5.0,
                basis_seed: 1,
                weight_seed: 7,
                weight_half_width: 0.5,
            }),
        })
    }

    /// Two samples of a one-layer law by hand: Ŵ(1) from the law's own `delta_update`, r(1)
    /// from the error equation r(1) = k_v r(0) + ζ(0). Returns the step's balance as the
    /// monitor sees it when the view claims `claimed` leakage (the law used `used`).
    fn one_step(w0: f64, used: Option<Leakage>, claimed: Option<Leakage>) -> StepBalance {
        let model = teacher_model();
        let mut m = OneLayerPassivity::new(model).unwrap();
        let basis = RandomSigmoidBasis::<3, 10, 11>::new(5.0, 1).unwrap();
        let (x, kv, alpha, r0, t) = ([0.4, -0.3], 0.2, 0.01, 0.3, 2.0);
        let phi = basis.eval(&Vector3::new(1.0, x[0], x[1]));
        let mut net = OneLayerNet::<11, 1> {
            w: SVector::from_fn(|i, _| w0 * (i as f64 - 5.0)),
        };
        // Chapter 7: u = v − f̂ (any v), so ζ = f + u + d − v = f − f̂ + d.
        let v = 0.7;
        let u = v - net.output(&phi)[0];
        let zeta = model.f(&x) + u + model.disturbance(t) - v;
        let r1 = kv * r0 + zeta;
        let view0 = OneLayerView {
            w_hat: net.w.as_slice(),
            phi: phi.as_slice(),
            alpha,
            r: r0,
            kv,
            leakage: claimed,
            v,
        };
        assert!(m.observe(t, &[x[1], x[0], x[1]], u, &view0).is_none());
        net.delta_update(&Regressor::new(phi), &Vector1::new(r1), alpha, used);
        let phi1 = basis.eval(&Vector3::new(1.0, x[1], 0.1));
        let view1 = OneLayerView {
            w_hat: net.w.as_slice(),
            phi: phi1.as_slice(),
            alpha,
            r: r1,
            kv,
            leakage: claimed,
            v: 0.0,
        };
        m.observe(t + 1.0, &[0.1, x[1], 0.1], 0.0, &view1).unwrap()
    }

    fn leak(gamma: f64) -> Option<Leakage> {
        Some(Leakage {
            gamma,
            norm: LeakageNorm::Induced2,
        })
    }

    /// The identities hold for the law as coded, with and without leakage; with Γ = 0 there
    /// is no dissipation; far from W the leakage's g_W is positive and near its quadratic part.
    #[test]
    fn identities_hold_for_the_coded_law() {
        for (w0, l) in [
            (0.0, None),
            (0.1, None),
            (0.1, leak(0.01)),
            (3.0, leak(0.01)),
        ] {
            let b = one_step(w0, l, l);
            let scale = b.storage_w.max(b.storage_w_next);
            assert!(b.residual_w.abs() < 1e-14 * scale, "{w0} {l:?}: {b:?}");
            assert!(b.residual_r.abs() < 1e-15, "{w0} {l:?}: {b:?}");
            if l.is_none() {
                assert_eq!(b.dissipation_w, 0.0);
            }
        }
        let far = one_step(3.0, leak(0.01), leak(0.01));
        assert!(far.dissipation_w > 0.0);
        let ratio = far.dissipation_w / far.dissipation_w_quadratic;
        assert!((ratio - 1.0).abs() < 0.2, "{far:?}");
    }

    /// The check can fail: a view that misstates the law (leakage applied but not declared, or
    /// declared but not applied) leaves a residual far above round-off.
    #[test]
    fn a_misstated_law_leaves_a_residual() {
        for (used, claimed) in [(leak(0.01), None), (None, leak(0.01))] {
            let b = one_step(0.1, used, claimed);
            let scale = b.storage_w.max(b.storage_w_next);
            assert!(
                b.residual_w.abs() > 1e-6 * scale,
                "{used:?} vs {claimed:?}: {b:?}"
            );
        }
    }

    #[test]
    fn only_teacher_plants_are_monitored() {
        let mut m = teacher_model();
        assert!(OneLayerPassivity::new(m).is_some());
        m.g_amplitude = 0.5;
        m.g_bias = 1.5;
        assert!(
            OneLayerPassivity::new(m).is_some(),
            "chapter 8: ζ has the g-terms"
        );
        m.nonlinearity = crate::discrete_brunovsky::Nonlinearity::NarendraParthasarathy;
        assert!(OneLayerPassivity::new(m).is_none(), "W unknown");
    }
}
