//! Chapter 8: discrete-time feedback linearization with unknown f and g (Theorem 8.3.2,
//! eq. 8.3.81) — the controller shared by the one-layer Tables 8.3.1/8.3.2
//! ([`crate::discrete::feedback::one_layer`]) and the multilayer Tables 8.4.1/8.4.2
//! ([`crate::discrete::feedback::multilayer`]), and the PD-only baseline [`DiscreteFbPd`].
//!
//! Plant (§7.1.3 with an input gain): `x1(k+1) = x2(k)`, `x2(k+1) = f(x(k)) + g(x(k)) u(k) + d(k)`,
//! g ≥ g_low > 0 unknown. With r, v of §7.1.3 ([`crate::discrete::tracking`]):
//!
//! ```text
//! u_c(k) = (−f̂(x(k)) + v(k)) / ĝ(x(k)),   I, u from the switching ([`crate::discrete::feedback::switching`])
//! ⇒ r(k+1) = k_v r(k) + f̃ + g̃ u_c + g u_d + d,   u_d = u − u_c                    [book, 8.3.81]
//! f-net: tuned at every sample with r(k+1);  g-net: with u_c(k) r(k+1), only when I(k) = 1
//! ```
//!
//! **Timing** (as chapter 7, [`crate::nets::discrete`]): the update of step k needs r(k+1), so it
//! runs at the start of step k+1 on what step k stored (the forward passes, u_c(k), I(k), the
//! rates), before u(k+1).
//!
//! **ĝ ≥ g_low** **\[rec\]** (the hazard of the sheet: f̂ and ĝu_c are poorly separable, and the
//! leakage of Tables 8.3.2/8.4.2 pulls ĝ towards 0, so ĝ drifts below g_low, I = 0 freezes the
//! g-net there and u_r carries the loop). With `g_floor = Some(margin)` (default 0.05), before
//! each control the g-net's output weights take the smallest change that makes
//! ĝ(x(k)) ≥ (1 + margin) g_low at this very sample
//! ([`crate::discrete::feedback::switching::project_floor`]): ĝ is linear in them, so the projection is
//! exact, and I = 0 then only means |u_c| > s. `None` is the tables as printed.
//!
//! **ĝ ≤ g_high** **\[rec\]** (`g_ceiling`, off by default): the same projection from above onto
//! a known upper bound of g. Without it ĝ drifts over long runs (to 10²–10³ over 10⁶ steps,
//! docs/book/ch8.md): f̂ and ĝu_c are poorly separable along one reference, so nothing in the
//! error r(k+1) holds ĝ to g; with the bound, the set the weights are projected onto still
//! holds the ideal weights, so the projection cannot increase the W̃_g term of the Lyapunov
//! function (the floor's argument).
//!
//! **Rates**: β is normalised on the g-net's regressor φ_g u_c: β = ξ_g/(ζ + ‖φ_g‖²u_c²), so
//! condition (1) β‖φ_g u_c‖² < ξ_g < 1 holds at every sample ("α, β and η depend upon the
//! trajectory" [book]). The g-net's leakage −ρ‖I − βψψᵀ‖Ŵ_g (Tables 8.3.2 / 8.4.2) takes its
//! norm on the same regressor ψ = φ_g u_c by default, so with the induced 2-norm it is exactly ρ;
//! on φ_g alone (`g_leakage_regressor = "phi"`) β‖φ_g‖² reaches ξ_g‖φ_g‖²/ζ for small |u_c| and
//! the leakage grows with it (≈ 200 ρ on Table 8.3.2) **\[rec\]**.
//!
//! **Monitors**: every sample counts the violated state-dependent conditions of Theorem 8.3.2
//! ([`ConditionCounts`]) and the indicator after a warm-up ([`IndicatorCounts`]); they reach
//! summary.json through [`crate::LoopController::run_figures`].

use crate::discrete::feedback::switching::{
    ConditionCounts, IndicatorCounts, Switched, SwitchingDesign, UpdateConditions,
};
use crate::discrete::tracking::{DiscreteLaw, TrackingSample};
use crate::nets::discrete::{LeakageNorm, LeakageRegressor};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The PD-only baseline of chapter 8: the NN controller with its nets frozen at f̂ = 0,
/// ĝ = g_nominal, i.e. u = v(k)/g_nominal (no switching: |u_c| stays far below s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteFbPd {
    /// The g the baseline believes (> 0).
    pub g_nominal: f64,
}

impl DiscreteLaw for DiscreteFbPd {
    type Learned = ();
    const NAMES: &'static [&'static str] = &[];
    #[inline]
    fn control(&mut self, s: &TrackingSample) -> f64 {
        s.v / self.g_nominal
    }
    fn values(&self, _out: &mut [f64]) {}
    fn learned(&self) {}
    fn set_learned(&mut self, _l: ()) {}
}

/// The leakage terms δ, ρ of the no-PE tables (absent: Tables 8.3.1 / 8.4.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FbLeakage {
    /// δ_i of the f-net (per layer; a one-layer net uses the last).
    pub delta: [f64; 3],
    /// ρ_i of the g-net.
    pub rho: [f64; 3],
    /// The norm of ‖I − αφφᵀ‖.
    pub norm: LeakageNorm,
    /// The regressor of the g-net's (output-layer) leakage norm: φ u_c or φ.
    pub g_regressor: LeakageRegressor,
}

/// What one forward pass of the f- and g-nets gives the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetOutputs {
    /// f̂(x(k)).
    pub f_hat: f64,
    /// ĝ(x(k)).
    pub g_hat: f64,
}

/// The f- and g-nets of a chapter 8 controller (one layer or three layers): evaluation, the
/// floor projection of ĝ, the rates, the update and the condition quantities.
pub trait FbNets: Clone + Send {
    /// One forward pass of both nets at x(k), kept for the update at k + 1.
    type Eval: Copy + Default + Send + core::fmt::Debug + Serialize + DeserializeOwned;
    /// The tuned weights.
    type Weights: Clone + Send + core::fmt::Debug + Serialize + DeserializeOwned;
    /// Both nets at x(k), written into `e` in place (the controller keeps the pass for the
    /// next step's update: no copy of it per step).
    fn forward_into(&self, x: [f64; 2], e: &mut Self::Eval);
    /// Both nets at x(k).
    fn forward(&self, x: [f64; 2]) -> Self::Eval {
        let mut e = Self::Eval::default();
        self.forward_into(x, &mut e);
        e
    }
    /// f̂ and ĝ of a forward pass.
    fn outputs(e: &Self::Eval) -> NetOutputs;
    /// Makes ĝ ≥ `floor` at this forward pass by the smallest change of the g-net's output
    /// weights, and updates the pass to match.
    fn project_g_floor(&mut self, e: &mut Self::Eval, floor: f64);
    /// Makes ĝ ≤ `ceiling` at this forward pass by the smallest change of the g-net's output
    /// weights, and updates the pass to match; `after_floor`: [`FbNets::project_g_floor`] ran
    /// at this pass just before.
    fn project_g_ceiling(&mut self, e: &mut Self::Eval, ceiling: f64, after_floor: bool);
    /// The rates [α_1, α_2, α_3] (f-net) and [β_1, β_2, β_3] (g-net) chosen at step k (a
    /// one-layer net uses the last entry only).
    fn rates(&self, e: &Self::Eval, u_c: f64) -> ([f64; 3], [f64; 3]);
    /// The Theorem 8.3.2 quantities of this step, and the inner-layer α_i‖φ̂_i‖², β_i‖φ̂_i‖²
    /// (i = 1, 2 of both nets; zeros for a one-layer net).
    fn conditions(
        &self,
        e: &Self::Eval,
        rates: &([f64; 3], [f64; 3]),
        u_c: f64,
        indicator: bool,
        leakage: Option<&FbLeakage>,
    ) -> (UpdateConditions, [f64; 4]);
    /// The update of step k with r(k+1) = `r_next`: the f-net always, the g-net (with
    /// u_c(k) r(k+1)) only when `indicator`.
    #[allow(clippy::too_many_arguments)]
    fn update(
        &mut self,
        e: &Self::Eval,
        rates: &([f64; 3], [f64; 3]),
        r_k: f64,
        r_next: f64,
        u_c: f64,
        indicator: bool,
        leakage: Option<&FbLeakage>,
    );
    /// ‖Ŵ_f‖_F and ‖Ŵ_g‖_F (all layers).
    fn norms(&self) -> (f64, f64);
    /// A copy of the tuned weights.
    fn weights(&self) -> Self::Weights;
    /// Restores weights taken with [`FbNets::weights`].
    fn set_weights(&mut self, w: Self::Weights);
    /// Read-only, for the §8.5 passivity monitor: the one-layer f-net's Ŵ_f and the φ of the
    /// forward pass `e`; None (the default) for nets without one.
    fn f_net_view<'a>(&'a self, _e: &'a Self::Eval) -> Option<(&'a [f64], &'a [f64])> {
        None
    }
    /// Read-only, for the §8.5 passivity monitor: the one-layer g-net's Ŵ_g after the floor
    /// projection of the last control, and before it if the projection moved it there; None
    /// (the default) for nets without one.
    fn g_net_view(&self) -> Option<(&[f64], Option<&[f64]>)> {
        None
    }
}

/// The design of a chapter 8 controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FbDesign {
    /// k_v (the f- and g-nets' inner-layer law uses it).
    pub kv: f64,
    /// The u_c/u_r switching.
    pub switching: SwitchingDesign,
    /// δ, ρ (Tables 8.3.2 / 8.4.2) or none (8.3.1 / 8.4.1).
    pub leakage: Option<FbLeakage>,
    /// The ĝ floor margin (module docs), or none.
    pub g_floor: Option<f64>,
    /// The ĝ ceiling g_high (module docs), or none.
    pub g_ceiling: Option<f64>,
}

/// What the update at step k + 1 needs from step k.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FbPending<E> {
    /// Both forward passes at x(k).
    pub eval: E,
    /// r(k).
    pub r: f64,
    /// u_c(k).
    pub u_c: f64,
    /// I(k).
    pub indicator: bool,
    /// α_i(k), β_i(k).
    pub rates: ([f64; 3], [f64; 3]),
}

/// The mutable state of an [`FbController`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FbLearned<W, E> {
    pub weights: W,
    pub pending: Option<FbPending<E>>,
    /// The last sample's switching (f̂, ĝ are in the named values).
    pub last: Option<(Switched, f64, f64)>,
    pub conditions: ConditionCounts,
    pub indicator: IndicatorCounts,
}

/// Theorem 8.3.2's controller over the nets `N`.
#[derive(Debug, Clone)]
pub struct FbController<N: FbNets> {
    pub design: FbDesign,
    pub nets: N,
    pending: Option<FbPending<N::Eval>>,
    last: Option<(Switched, f64, f64)>,
    conditions: ConditionCounts,
    indicator: IndicatorCounts,
}

impl<N: FbNets> FbController<N> {
    /// The controller with nets at their initial weights (the design is validated by the
    /// builder: [`SwitchingDesign::validate`] and the config's static conditions).
    pub fn new(design: FbDesign, nets: N) -> Self {
        Self {
            design,
            nets,
            pending: None,
            last: None,
            conditions: ConditionCounts::default(),
            indicator: IndicatorCounts::default(),
        }
    }

    /// The counts of violated Theorem 8.3.2 conditions so far.
    pub fn condition_counts(&self) -> ConditionCounts {
        self.conditions
    }

    /// The indicator counts so far.
    pub fn indicator_counts(&self) -> IndicatorCounts {
        self.indicator
    }

    /// The last sample's switching result with f̂ and ĝ.
    pub fn last(&self) -> Option<(Switched, f64, f64)> {
        self.last
    }
}

impl<N: FbNets> DiscreteLaw for FbController<N> {
    type Learned = FbLearned<N::Weights, N::Eval>;
    /// ‖Ŵ_f‖, ‖Ŵ_g‖ (Frobenius, all layers), ĝ(x(k)) and I(k).
    const NAMES: &'static [&'static str] = &["W_f_norm", "W_g_norm", "g_hat", "I"];

    #[inline]
    fn control(&mut self, s: &TrackingSample) -> f64 {
        let d = self.design;
        if let Some(p) = &self.pending {
            self.nets.update(
                &p.eval,
                &p.rates,
                p.r,
                s.r,
                p.u_c,
                p.indicator,
                d.leakage.as_ref(),
            );
        }
        // The passes at k go straight into the pending slot (the update above was the last
        // reader of the passes at k − 1).
        let p = self.pending.get_or_insert_with(FbPending::default);
        self.nets.forward_into(s.x, &mut p.eval);
        if let Some(margin) = d.g_floor {
            self.nets
                .project_g_floor(&mut p.eval, (1.0 + margin) * d.switching.g_low);
        }
        if let Some(ceiling) = d.g_ceiling {
            self.nets
                .project_g_ceiling(&mut p.eval, ceiling, d.g_floor.is_some());
        }
        let NetOutputs { f_hat, g_hat } = N::outputs(&p.eval);
        let sw = d.switching.switch(-f_hat + s.v, g_hat, s.r);
        let rates = self.nets.rates(&p.eval, sw.u_c);
        let (cond, inner) =
            self.nets
                .conditions(&p.eval, &rates, sw.u_c, sw.indicator, d.leakage.as_ref());
        self.conditions.record(&cond);
        self.conditions.record_inner(&inner);
        self.indicator.record(sw.indicator);
        p.r = s.r;
        p.u_c = sw.u_c;
        p.indicator = sw.indicator;
        p.rates = rates;
        self.last = Some((sw, f_hat, g_hat));
        sw.u
    }

    fn values(&self, out: &mut [f64]) {
        let (wf, wg) = self.nets.norms();
        let (g_hat, on) = self.last.map_or((0.0, 0.0), |(sw, _, g)| {
            (g, f64::from(u8::from(sw.indicator)))
        });
        out[..4].copy_from_slice(&[wf, wg, g_hat, on]);
    }

    fn learned(&self) -> Self::Learned {
        FbLearned {
            weights: self.nets.weights(),
            pending: self.pending,
            last: self.last,
            conditions: self.conditions,
            indicator: self.indicator,
        }
    }

    fn set_learned(&mut self, l: Self::Learned) {
        self.nets.set_weights(l.weights);
        self.pending = l.pending;
        self.last = l.last;
        self.conditions = l.conditions;
        self.indicator = l.indicator;
    }

    /// The f-net after the update that used r(k), with φ(k), α(k), r(k), δ stored for the next,
    /// and the g-net after the update and the floor projection, with β(k), u_c(k), I(k), ρ (the
    /// §8.5 passivity monitor).
    fn one_layer_view(&self, v: f64) -> Option<crate::nets::one_layer_view::OneLayerView<'_>> {
        let p = self.pending.as_ref()?;
        let (w_hat, phi) = self.nets.f_net_view(&p.eval)?;
        let leakage = self.design.leakage;
        let g_net = self.nets.g_net_view().map(|(w_hat, unprojected)| {
            crate::nets::one_layer_view::GNetView {
                w_hat,
                w_hat_unprojected: unprojected,
                beta: p.rates.1[2],
                u_c: p.u_c,
                indicator: p.indicator,
                leakage: leakage.map(|l| crate::nets::discrete::Leakage {
                    gamma: l.rho[2],
                    norm: l.norm,
                }),
                leakage_regressor: leakage.map_or_else(Default::default, |l| l.g_regressor),
            }
        });
        Some(crate::nets::one_layer_view::OneLayerView {
            w_hat,
            phi,
            alpha: p.rates.0[2],
            r: p.r,
            kv: self.design.kv,
            leakage: self.design.leakage.map(|l| crate::nets::discrete::Leakage {
                gamma: l.delta[2],
                norm: l.norm,
            }),
            v,
            g_net,
        })
    }

    fn begin_new_run(&mut self) {
        self.pending = None;
        self.last = None;
        self.conditions = ConditionCounts::default();
        self.indicator = IndicatorCounts::default();
    }

    fn run_figures(&self, out: &mut dyn FnMut(&'static str, f64)) {
        let c = self.conditions;
        out("violations_beta_phi_g_uc", c.beta_phi_g_uc as f64);
        out("violations_alpha_phi_f", c.alpha_phi_f as f64);
        out("violations_eta_p", c.eta_p as f64);
        out("violations_inner_layers", c.inner_layers as f64);
        if let Some(f) = self.indicator.on_fraction_after_warmup() {
            out("indicator_on_fraction_after_warmup", f);
        }
        out(
            "indicator_warmup_samples",
            crate::discrete::feedback::switching::INDICATOR_WARMUP_SAMPLES as f64,
        );
    }
}
