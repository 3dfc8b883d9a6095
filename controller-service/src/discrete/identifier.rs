//! Table 9.3.1: the series-parallel three-layer NN identifier (sheet, chapter 9 [rec]), run
//! beside the plant it identifies.
//!
//! Plant `x(k+1) = f(x(k), u(k)) + d(k)`, x ∈ Rⁿ measured; x̃ = x − x̂:
//!
//! ```text
//! x̂(k+1) = Ŵ3ᵀ φ̂3(x(k), u(k)) ± k_v x̃(k)                      ⇒ x̃(k+1) = ∓k_v x̃(k) + f̃ + d
//! Ŵ_i(k+1) = Ŵ_i − α_i φ̂_i [ŷ_i + B_i k_v x̃(k)]ᵀ − Γ_i ‖I − α_iφ̂_iφ̂_iᵀ‖ Ŵ_i   (i = 1, 2)
//! Ŵ3(k+1) = Ŵ3 + α3 φ̂3 x̃ᵀ(k+1) − Γ3 ‖I − α3φ̂3φ̂3ᵀ‖ Ŵ3
//! ```
//!
//! i.e. Table 7.3.2 with r → x̃ ([`ThreeLayerNet::update`]), φ̂1 = [1, x1, x2, u] (the sheet's
//! 4-20-20-2 net).
//!
//! **How it fits the runner** **\[rec\]**: the identifier is a [`LoopController`] whose output
//! is the exogenous input u(k) = A sin(2πt_k/P + φ) (the sheet's sin(2πk/25)) and which
//! identifies inside its `control`: at sample k it sees x(k), forms x̃(k) = x(k) − x̂(k), runs
//! the update of step k − 1 (which needed x̃(k)), evaluates the net at (x(k), u(k)) and predicts
//! x̂(k+1). So it runs unchanged under `simulate`, iceoryx2 (`launch`/`serve`) and every other
//! transport, with the plant untouched. Its named values are x̂(k) and x̃(k) (trajectory.csv),
//! and ‖x̃(k)‖ is its `r_norm`. x̂(0) = x(0) (the sheet's x(0) = x̂(0) = 0).
//!
//! summary.json (through [`LoopController::run_figures`]): `identifier_relative_error_late` =
//! √(Σ‖x̃(k)‖² / Σ‖x(k)‖²) over the samples with t_k ≥ T/2 (the recorder's "late" window), the
//! same ratio over every sample, ‖Ŵ3‖_F, and the counts of samples violating α3‖φ̂3‖² < 1 and
//! α_i‖φ̂_i‖² < 2.

use crate::build_error::BuildError;
use crate::discrete::feedback::switching::not_below;
use crate::discrete::tracking::with_sizes;
use crate::loop_controller::LoopController;
use crate::nets::discrete::{
    InnerLayerGains, LayerRates, LeakageNorm, Rate, ThreeLayerEval, ThreeLayerNet,
};
use crate::saved_state::{self, SavedState, StateError};
use nalgebra::{Vector2, Vector4};
use serde::{Deserialize, Serialize};
use shared_types::config::{DiscreteIdentifierConfig, KvSign, Scenario};

/// The identifier net 4-NH-NH-2 (`NP = NH + 1`).
pub type IdentifierNet<const NH: usize, const NP: usize> = ThreeLayerNet<4, NH, NP, NH, NP, 2>;
type IdentifierEval<const NH: usize, const NP: usize> = ThreeLayerEval<4, NH, NP, NH, NP, 2>;

/// The exogenous input u(k) = amplitude · sin(2π t_k / period + phase).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExogenousInput {
    pub amplitude: f64,
    pub period: f64,
    pub phase: f64,
}

impl ExogenousInput {
    /// u at t.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        self.amplitude * (core::f64::consts::TAU * t / self.period + self.phase).sin()
    }
}

/// The design of a Table 9.3.1 identifier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifierDesign {
    /// k_v (scalar × I), |k_v| < 1.
    pub kv: f64,
    /// +1: x̂(k+1) = … + k_v x̃(k) (the sheet's); −1: … − k_v x̃(k).
    pub kv_sign: f64,
    /// α1, α2, α3.
    pub rates: [Rate; 3],
    /// B_1, B_2 = b_i · ones.
    pub b: [f64; 2],
    /// Γ1, Γ2, Γ3 and the norm, or none (Γ = 0).
    pub leakage: Option<([f64; 3], LeakageNorm)>,
    /// u(k).
    pub input: ExogenousInput,
    /// Samples with t_k ≥ `late_from` are "late" (= T/2, as the recorder's).
    pub late_from: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct IdPending<const NH: usize, const NP: usize> {
    eval: IdentifierEval<NH, NP>,
    x_tilde: [f64; 2],
    rates: [f64; 3],
}

/// Running sums of the identifier's figures.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct IdentifierFigures {
    /// Σ‖x̃‖², Σ‖x‖² over every sample.
    pub sum_err_sq: f64,
    pub sum_x_sq: f64,
    /// The same over the late samples.
    pub sum_err_sq_late: f64,
    pub sum_x_sq_late: f64,
    /// Samples with α3‖φ̂3‖² ≥ 1.
    pub violations_alpha3: u64,
    /// Samples with α1‖φ̂1‖² ≥ 2 or α2‖φ̂2‖² ≥ 2.
    pub violations_inner: u64,
}

/// The mutable state of an [`IdentifierLoop`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IdentifierState<const NH: usize, const NP: usize> {
    net: IdentifierNet<NH, NP>,
    pending: Option<IdPending<NH, NP>>,
    /// x̂(k+1) predicted at k (None before the first sample).
    x_hat_next: Option<[f64; 2]>,
    last: ([f64; 2], [f64; 2]),
    figures: IdentifierFigures,
}

/// Table 9.3.1 as a [`LoopController`] (module docs): reads `x[1..3]` = [x1, x2] of the
/// discrete Brunovsky plant's state `[y, x1, x2]`, writes u(k).
#[derive(Debug, Clone)]
pub struct IdentifierLoop<const NH: usize, const NP: usize> {
    pub design: IdentifierDesign,
    gains: InnerLayerGains<NH, NH, 2>,
    state: IdentifierState<NH, NP>,
    kind: &'static str,
}

impl<const NH: usize, const NP: usize> IdentifierLoop<NH, NP> {
    /// The identifier with initial weights `net` (Ŵ3(0) = 0 in the sheet's example).
    pub fn new(design: IdentifierDesign, net: IdentifierNet<NH, NP>, kind: &'static str) -> Self {
        Self {
            design,
            gains: InnerLayerGains::all_ones(design.b),
            state: IdentifierState {
                net,
                pending: None,
                x_hat_next: None,
                last: ([0.0; 2], [0.0; 2]),
                figures: IdentifierFigures::default(),
            },
            kind,
        }
    }

    /// The running figures.
    pub fn figures(&self) -> IdentifierFigures {
        self.state.figures
    }

    /// x̂(k) and x̃(k) of the last sample.
    pub fn last(&self) -> ([f64; 2], [f64; 2]) {
        self.state.last
    }

    /// The net.
    pub fn net(&self) -> &IdentifierNet<NH, NP> {
        &self.state.net
    }
}

fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        0.0
    }
}

impl<const NH: usize, const NP: usize> LoopController for IdentifierLoop<NH, NP> {
    #[inline]
    fn control(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        let d = self.design;
        let st = &mut self.state;
        let xk = [x[1], x[2]];
        let x_hat = st.x_hat_next.unwrap_or(xk);
        let x_tilde = [xk[0] - x_hat[0], xk[1] - x_hat[1]];
        if let Some(p) = &st.pending {
            st.net.update(
                &p.eval,
                &Vector2::from(p.x_tilde),
                &Vector2::from(x_tilde),
                d.kv,
                &self.gains,
                LayerRates(p.rates),
                d.leakage,
            );
        }
        let uk = d.input.at(t);
        // The pass at k goes straight into the pending slot (the update above was its last
        // reader).
        let p = st.pending.get_or_insert_with(IdPending::default);
        st.net
            .forward_into(&Vector4::new(1.0, xk[0], xk[1], uk), &mut p.eval);
        let sq = p.eval.sq;
        let rates = [
            d.rates[0].alpha(sq[0]),
            d.rates[1].alpha(sq[1]),
            d.rates[2].alpha(sq[2]),
        ];
        let fig = &mut st.figures;
        fig.violations_alpha3 += u64::from(not_below(rates[2] * sq[2], 1.0));
        fig.violations_inner +=
            u64::from(not_below(rates[0] * sq[0], 2.0) || not_below(rates[1] * sq[1], 2.0));
        let err_sq = x_tilde[0] * x_tilde[0] + x_tilde[1] * x_tilde[1];
        let x_sq = xk[0] * xk[0] + xk[1] * xk[1];
        fig.sum_err_sq += err_sq;
        fig.sum_x_sq += x_sq;
        if t >= d.late_from {
            fig.sum_err_sq_late += err_sq;
            fig.sum_x_sq_late += x_sq;
        }
        let c = d.kv_sign * d.kv;
        let out = p.eval.out;
        st.x_hat_next = Some([out[0] + c * x_tilde[0], out[1] + c * x_tilde[1]]);
        p.x_tilde = x_tilde;
        p.rates = rates;
        st.last = (x_hat, x_tilde);
        u[0] = uk;
    }

    /// Nothing: the update of step k needs x̃(k+1), seen at the next sample.
    #[inline]
    fn advance(&mut self, _h: f64) {}

    fn r_norm(&self) -> f64 {
        let e = self.state.last.1;
        (e[0] * e[0] + e[1] * e[1]).sqrt()
    }

    fn state_names(&self) -> &'static [&'static str] {
        &["x_hat[1]", "x_hat[2]", "x_tilde[1]", "x_tilde[2]"]
    }

    fn state_values(&self, out: &mut [f64]) {
        let (h, e) = self.state.last;
        out[..4].copy_from_slice(&[h[0], h[1], e[0], e[1]]);
    }

    fn kind(&self) -> &'static str {
        self.kind
    }

    fn save_state(&self) -> Result<SavedState, StateError> {
        saved_state::encode(self.kind, &self.state)
    }

    fn restore_state(&mut self, s: &SavedState) -> Result<(), StateError> {
        self.state = saved_state::decode(self.kind, s)?;
        Ok(())
    }

    fn begin_new_run(&mut self) {
        // x̂(0) = x(0) again (module docs), no update across the two runs, figures afresh.
        self.state.pending = None;
        self.state.x_hat_next = None;
        self.state.figures = IdentifierFigures::default();
    }

    fn run_figures(&self, out: &mut dyn FnMut(&'static str, f64)) {
        let f = self.state.figures;
        out(
            "identifier_relative_error_late",
            ratio(f.sum_err_sq_late, f.sum_x_sq_late),
        );
        out("identifier_relative_error", ratio(f.sum_err_sq, f.sum_x_sq));
        out("identifier_W3_norm", self.state.net.w3.norm());
        out("violations_alpha3_phi3", f.violations_alpha3 as f64);
        out("violations_inner_layers", f.violations_inner as f64);
    }
}

/// The Table 9.3.1 identifier of a validated `discrete_identifier` config.
pub fn build(
    c: &DiscreteIdentifierConfig,
    s: &Scenario,
) -> Result<Box<dyn LoopController>, BuildError> {
    let design = IdentifierDesign {
        kv: c.kv,
        kv_sign: match c.kv_sign {
            KvSign::Plus => 1.0,
            KvSign::Minus => -1.0,
        },
        rates: [
            (&c.rates[0]).into(),
            (&c.rates[1]).into(),
            (&c.rates[2]).into(),
        ],
        b: c.b,
        leakage: c
            .gamma
            .iter()
            .any(|g| *g != 0.0)
            .then(|| (c.gamma, c.norm.into())),
        input: ExogenousInput {
            amplitude: c.input.amplitude,
            period: c.input.period,
            phase: c.input.phase,
        },
        // The recorder's late window: t_k ≥ T/2 with T = N·h (same arithmetic).
        late_from: s.run.steps() as f64 * s.run.period / 2.0,
    };
    let kind = s.controller.kind();
    with_sizes!(c.hidden, NH, NP, [10 => 11, 20 => 21] => {
        let net = IdentifierNet::<NH, NP>::random(c.w1_half_width, c.w2_half_width, c.seed)?;
        Ok(Box::new(IdentifierLoop::new(design, net, kind)) as Box<dyn LoopController>)
    })
}
