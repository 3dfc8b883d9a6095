//! The `[controller]` tables of chapters 8 and 9 on the discrete Brunovsky plant: the
//! feedback-linearizing NN controllers with unknown g(x) (Tables 8.3.1/8.3.2 one-layer,
//! 8.4.1/8.4.2 multilayer), their PD-only baseline, and the Table 9.3.1 identifier. Kept in one
//! module (beside chapter 7's [`super::discrete`]) so that `controller_kinds!` gains one line
//! per kind.
//!
//! Static conditions checked here (errors name the file, key and value): |λ1| < 1, |k_v| < 1,
//! k_v² < 1/(2 + η_max) with η_max = ξ_f + ξ_g the projection bound of η (Theorem 8.3.2's
//! a2 = (2 + η)k_vmax² < 1 [rec]), 0 < ξ_f < 1 and 0 < ξ_g < 1 (conditions (1)–(2) hold at
//! every sample with the projection rates), ξ_f + ξ_g < 1 (η < 1), 0 < δ < 1, 0 < ρ < 1,
//! g_low > 0, s > 0, 0 < γ < ln2/s, μ ≥ 2 (sign-type u_r), ĝ(0) ≥ g_low.

use super::discrete::{
    discrete_kv, hidden_in, open_unit, rate, schur_lambda, LeakageNormKind, RateConfig,
};
use super::validate::{num, Validator};
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

/// u_r of the switching (eq. 8.2.31 is not in the extract; **[rec]**, see docs/book/ch8.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobustControlKind {
    /// u_r = (−f̂ + v)/g_low (default).
    #[default]
    CeGLow,
    /// u_r = (−f̂ + v)/max(ĝ, g_low).
    CeFloored,
    /// Chapter 6's u_r = −μ(|ĝ||u_c|/g_low) sgn r — diverges in discrete time.
    Sign,
}

/// How ĝ is kept ≥ g_low (**[rec]**).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiscreteGProjectionKind {
    /// Before each control, the smallest change of the g-net's output weights that makes
    /// ĝ(x(k)) ≥ (1 + margin) g_low (default).
    #[default]
    Floor,
    /// The tables as printed: only the I = 0 freeze guards ĝ.
    None,
}

/// The regressor on which the g-net's leakage norm ‖I − β ψψᵀ‖ of Tables 8.3.2 / 8.4.2 is
/// taken (the output layer's; **[rec]**). The g-net's regressor is ψ = φ_g u_c, and β is
/// normalised on it (β‖φ_g u_c‖² < ξ_g < 1), so on ψ the induced 2-norm is 1 and the leakage
/// is ρ per step. On φ_g alone β‖φ_g‖² = ξ_g‖φ_g‖²/(ζ + ‖φ_g‖²u_c²) grows as |u_c| → 0 (up to
/// ξ_g/ζ), and so does the leakage (≈ 200 ρ on Table 8.3.2's runs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GLeakageRegressor {
    /// ψ = φ_g u_c, the regressor β is normalised on (default).
    #[default]
    PhiUc,
    /// φ_g alone (the f-net's form carried over; leakage up to ρ ξ_g/ζ for small |u_c|).
    Phi,
}

impl GLeakageRegressor {
    /// The scenario file's spelling.
    pub fn name(self) -> &'static str {
        match self {
            GLeakageRegressor::PhiUc => "phi_uc",
            GLeakageRegressor::Phi => "phi",
        }
    }
}

/// The switching of Theorem 8.3.2's controller (shared by Tables 8.3.x and 8.4.x).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchingConfig {
    /// Known lower bound of g(x) (> 0).
    pub g_low: f64,
    /// Switching level on |u_c| (> 0).
    pub s: f64,
    /// Smoothing exponent, 0 < γ < ln2/s.
    pub gamma: f64,
    /// u_r (default `"ce_g_low"`).
    #[serde(default)]
    pub robust: RobustControlKind,
    /// μ ≥ 2 of the sign-type u_r (default 2; only with `robust = "sign"`).
    #[serde(default = "d_mu")]
    pub mu: f64,
    /// ĝ ≥ g_low guard (default `"floor"`).
    #[serde(default)]
    pub g_projection: DiscreteGProjectionKind,
    /// Relative margin of the floor, 0 ..= 1 (default 0.05).
    #[serde(default = "d_margin")]
    pub g_projection_margin: f64,
    /// ĝ(0): the g-net's initial bias (output) weight, ≥ g_low (the sheet's 1.5).
    pub g_init: f64,
    /// A known upper bound of g(x): before each control the g-net's output weights take the
    /// smallest change that makes ĝ(x(k)) ≤ g_high (absent: no ceiling, the tables as printed;
    /// see docs/book/ch8.md for why it bounds ĝ over long runs). Must exceed the floor and
    /// g_init.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_high: Option<f64>,
}

fn d_mu() -> f64 {
    2.0
}
fn d_margin() -> f64 {
    0.05
}
fn d_five() -> f64 {
    5.0
}
fn d_one() -> f64 {
    1.0
}
fn d_seed() -> u64 {
    1
}

/// The PD-only baseline of chapter 8: u = v/g_nominal, v = k_v r + x_nd(k+1) − λ1 e_n — the
/// NN controller with its nets frozen at f̂ = 0, ĝ = g_nominal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteFbPdConfig {
    pub lambda: Vec<f64>,
    pub kv: f64,
    /// The g the baseline believes (> 0; the NN controllers' ĝ(0) = 1.5).
    pub g_nominal: f64,
}

/// Tables 8.3.1 (`discrete_fb_one_layer_pe`, δ = ρ = 0) and 8.3.2 (`discrete_fb_one_layer`):
/// one-layer f- and g-nets on one fixed random sigmoid basis φ = [1; σ(V0ᵀ[1, x])].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteFbOneLayerConfig {
    pub lambda: Vec<f64>,
    pub kv: f64,
    /// Hidden units of φ (one of [`super::DISCRETE_ONE_LAYER_HIDDEN`]).
    pub hidden: usize,
    /// V0 ~ U(±v0_half_width) (default 5).
    #[serde(default = "d_five")]
    pub v0_half_width: f64,
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// α: f-net rate; the projection form α = ξ_f/(ζ + ‖φ_f‖²) is required (η bound).
    pub rate_f: RateConfig,
    /// β: g-net rate, β = ξ_g/(ζ + ‖φ_g u_c‖²) (normalised on the g-net's regressor φ_g u_c).
    pub rate_g: RateConfig,
    /// `[controller.switching]`.
    pub switching: SwitchingConfig,
    /// δ, ρ in (0, 1) (Table 8.3.2; must be absent for Table 8.3.1).
    #[serde(default)]
    pub delta: Option<f64>,
    #[serde(default)]
    pub rho: Option<f64>,
    /// The norm of ‖I − αφφᵀ‖ (default `"induced2"`).
    #[serde(default)]
    pub norm: LeakageNormKind,
    /// The regressor of the g-net's leakage norm (default `"phi_uc"`; only with ρ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_leakage_regressor: Option<GLeakageRegressor>,
}

/// Tables 8.4.1 (`discrete_fb_multilayer_pe`) and 8.4.2 (`discrete_fb_multilayer`): three-layer
/// f- and g-nets 2-N-N-1 (plus biases) with the chapter 7 law; the g-net updated only when I = 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteFbMultilayerConfig {
    pub lambda: Vec<f64>,
    pub kv: f64,
    /// Units of each hidden layer (one of [`super::DISCRETE_THREE_LAYER_HIDDEN`]).
    pub hidden: usize,
    #[serde(default = "d_five")]
    pub w1_half_width: f64,
    #[serde(default = "d_one")]
    pub w2_half_width: f64,
    /// Seed of the f-net's Ŵ1(0), Ŵ2(0); the g-net uses `seed + 1`.
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// α_1f, α_2f, α_3f (inner < 2, output projection ξ < 1).
    pub rates_f: [RateConfig; 3],
    /// β_1g, β_2g, β_3g (β_3g normalised on ‖φ̂_3g u_c‖²).
    pub rates_g: [RateConfig; 3],
    /// B_i = b_i · ones (both nets).
    pub b: [f64; 2],
    /// `[controller.switching]`.
    pub switching: SwitchingConfig,
    /// δ_if (Table 8.4.2), each in (0, 1).
    #[serde(default)]
    pub delta: Option<[f64; 3]>,
    /// ρ_ig (Table 8.4.2), each in (0, 1).
    #[serde(default)]
    pub rho: Option<[f64; 3]>,
    #[serde(default)]
    pub norm: LeakageNormKind,
    /// The regressor of the output layer's g-net leakage norm (default `"phi_uc"`; only with
    /// ρ_ig; the inner layers' regressors φ̂_1g, φ̂_2g carry no u_c).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_leakage_regressor: Option<GLeakageRegressor>,
}

/// The sign of the k_v x̃(k) term of the Table 9.3.1 identifier (**[rec]**: immaterial to the
/// conditions, ‖k_v‖ < 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KvSign {
    /// x̂(k+1) = Ŵ3ᵀφ̂3 + k_v x̃(k) (the sheet's, default).
    #[default]
    Plus,
    /// x̂(k+1) = Ŵ3ᵀφ̂3 − k_v x̃(k).
    Minus,
}

/// The exogenous input u(k) = amplitude · sin(2π t_k / period + phase) of the identifier run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExogenousInputConfig {
    pub amplitude: f64,
    /// In units of t (samples with h = 1; the sheet's 25).
    pub period: f64,
    #[serde(default)]
    pub phase: f64,
}

/// Table 9.3.1: the series-parallel three-layer identifier (input [1, x1, x2, u], output x̂),
/// run beside the plant it identifies; the controller drives the plant with the exogenous
/// input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteIdentifierConfig {
    /// k_v (scalar × I), |k_v| < 1.
    pub kv: f64,
    #[serde(default)]
    pub kv_sign: KvSign,
    /// Units of each hidden layer (one of [`super::DISCRETE_THREE_LAYER_HIDDEN`]).
    pub hidden: usize,
    #[serde(default = "d_five")]
    pub w1_half_width: f64,
    #[serde(default = "d_one")]
    pub w2_half_width: f64,
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// α1, α2, α3.
    pub rates: [RateConfig; 3],
    /// B_i = b_i · ones (N_i × n).
    pub b: [f64; 2],
    /// Γ1, Γ2, Γ3 in [0, 1) (default 0: the sheet's example).
    #[serde(default)]
    pub gamma: [f64; 3],
    #[serde(default)]
    pub norm: LeakageNormKind,
    /// The exogenous input.
    pub input: ExogenousInputConfig,
}

/// The projection bound ξ of an output-layer rate (conditions (1), (2) of Theorem 8.3.2 need
/// the projection: "α, β and η depend upon the trajectory" [book]).
fn projection_xi(v: &Validator<'_>, key: &str, r: &RateConfig) -> Result<f64, ConfigError> {
    match *r {
        RateConfig::Projection { xi, .. } => Ok(xi),
        RateConfig::Fixed { alpha } => Err(v.err(
            &format!("{key}.alpha"),
            num(alpha),
            "the output-layer rate must be the projection form { kind = \"projection\", xi, zeta } \
             (Theorem 8.3.2's conditions alpha |phi_f|^2 < 1, beta |phi_g u_c|^2 < 1 then hold at \
             every sample)",
        )),
    }
}

impl SwitchingConfig {
    fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        v.positive("controller.switching.g_low", self.g_low)?;
        v.positive("controller.switching.s", self.s)?;
        v.positive("controller.switching.gamma", self.gamma)?;
        let limit = std::f64::consts::LN_2 / self.s;
        if self.gamma >= limit {
            return Err(v.err(
                "controller.switching.gamma",
                num(self.gamma),
                &format!("must be < ln2/s = {limit:.6} (s = {})", num(self.s)),
            ));
        }
        v.finite("controller.switching.mu", self.mu)?;
        if self.robust == RobustControlKind::Sign && self.mu < 2.0 {
            return Err(v.err("controller.switching.mu", num(self.mu), "must be >= 2"));
        }
        if self.g_projection == DiscreteGProjectionKind::Floor {
            v.nonneg(
                "controller.switching.g_projection_margin",
                self.g_projection_margin,
            )?;
            if self.g_projection_margin > 1.0 {
                return Err(v.err(
                    "controller.switching.g_projection_margin",
                    num(self.g_projection_margin),
                    "must be <= 1",
                ));
            }
        }
        v.finite("controller.switching.g_init", self.g_init)?;
        if let Some(high) = self.g_high {
            v.finite("controller.switching.g_high", high)?;
            let floor = match self.g_projection {
                DiscreteGProjectionKind::Floor => (1.0 + self.g_projection_margin) * self.g_low,
                DiscreteGProjectionKind::None => self.g_low,
            };
            if high <= floor.max(self.g_init) {
                return Err(v.err(
                    "controller.switching.g_high",
                    num(high),
                    &format!(
                        "must be > the floor {} and g_init {} (an upper bound of g above its lower bound)",
                        num(floor),
                        num(self.g_init)
                    ),
                ));
            }
        }
        if self.g_init < self.g_low {
            return Err(v.err(
                "controller.switching.g_init",
                num(self.g_init),
                &format!(
                    "must be >= g_low = {} (g_hat(0) below g_low starts with I = 0 and a frozen g-net)",
                    num(self.g_low)
                ),
            ));
        }
        Ok(())
    }
}

/// |k_v|, ξ_f, ξ_g against Theorem 8.3.2: ξ_f + ξ_g < 1 (η < 1) and k_v² (2 + ξ_f + ξ_g) < 1.
fn theorem_8_3_2_rates(
    v: &Validator<'_>,
    kv: f64,
    (key_f, rate_f): (&str, &RateConfig),
    (key_g, rate_g): (&str, &RateConfig),
) -> Result<(), ConfigError> {
    rate(v, key_f, rate_f, 1.0)?;
    rate(v, key_g, rate_g, 1.0)?;
    let xi_f = projection_xi(v, key_f, rate_f)?;
    let xi_g = projection_xi(v, key_g, rate_g)?;
    if xi_f + xi_g >= 1.0 {
        return Err(v.err(
            &format!("{key_g}.xi"),
            num(xi_g),
            &format!(
                "must satisfy xi_f + xi_g < 1 (eta = alpha |phi_f|^2 + beta |phi_g u_c|^2 < 1), xi_f = {}",
                num(xi_f)
            ),
        ));
    }
    let limit = 1.0 / (2.0 + xi_f + xi_g);
    if kv * kv >= limit {
        return Err(v.err(
            "controller.kv",
            num(kv),
            &format!(
                "must satisfy kv^2 < 1/(2 + xi_f + xi_g) = {} (Theorem 8.3.2: (2 + eta) kv_max^2 < 1)",
                num(limit)
            ),
        ));
    }
    Ok(())
}

fn leakage(
    v: &Validator<'_>,
    key: &str,
    values: Option<&[f64]>,
    table_has_it: bool,
) -> Result<(), ConfigError> {
    match (table_has_it, values) {
        (true, Some(xs)) => {
            for (i, x) in xs.iter().enumerate() {
                let k = if xs.len() == 1 {
                    key.to_owned()
                } else {
                    format!("{key}[{i}]")
                };
                open_unit(v, &k, *x)?;
            }
            Ok(())
        }
        (true, None) => Err(v.err(key, "(absent)", "the no-PE table needs it, in (0, 1)")),
        (false, Some(xs)) => Err(v.err(
            key,
            format!("{xs:?}"),
            "the PE table (8.3.1 / 8.4.1) has delta = rho = 0: use the no-PE kind for leakage",
        )),
        (false, None) => Ok(()),
    }
}

/// `g_leakage_regressor` belongs to a table with the g-net leakage ρ.
fn g_leakage_regressor(
    v: &Validator<'_>,
    choice: Option<GLeakageRegressor>,
    has_rho: bool,
) -> Result<(), ConfigError> {
    match choice {
        Some(c) if !has_rho => Err(v.err(
            "controller.g_leakage_regressor",
            format!("\"{}\"", c.name()),
            "is used only with the g-net leakage rho (the no-PE tables 8.3.2 / 8.4.2)",
        )),
        _ => Ok(()),
    }
}

impl DiscreteFbPdConfig {
    pub(crate) fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        schur_lambda(v, &self.lambda)?;
        discrete_kv(v, self.kv)?;
        v.positive("controller.g_nominal", self.g_nominal)
    }
}

impl DiscreteFbOneLayerConfig {
    /// `no_pe`: Table 8.3.2 (δ, ρ required) or 8.3.1 (absent).
    pub(crate) fn validate(&self, v: &Validator<'_>, no_pe: bool) -> Result<(), ConfigError> {
        schur_lambda(v, &self.lambda)?;
        discrete_kv(v, self.kv)?;
        hidden_in(v, self.hidden, super::DISCRETE_ONE_LAYER_HIDDEN)?;
        v.positive("controller.v0_half_width", self.v0_half_width)?;
        theorem_8_3_2_rates(
            v,
            self.kv,
            ("controller.rate_f", &self.rate_f),
            ("controller.rate_g", &self.rate_g),
        )?;
        self.switching.validate(v)?;
        leakage(
            v,
            "controller.delta",
            self.delta.as_ref().map(std::slice::from_ref),
            no_pe,
        )?;
        leakage(
            v,
            "controller.rho",
            self.rho.as_ref().map(std::slice::from_ref),
            no_pe,
        )?;
        g_leakage_regressor(v, self.g_leakage_regressor, self.rho.is_some())
    }
}

impl DiscreteFbMultilayerConfig {
    /// `no_pe`: Table 8.4.2 (δ_if, ρ_ig required) or 8.4.1 (absent).
    pub(crate) fn validate(&self, v: &Validator<'_>, no_pe: bool) -> Result<(), ConfigError> {
        schur_lambda(v, &self.lambda)?;
        discrete_kv(v, self.kv)?;
        hidden_in(v, self.hidden, super::DISCRETE_THREE_LAYER_HIDDEN)?;
        v.positive("controller.w1_half_width", self.w1_half_width)?;
        v.positive("controller.w2_half_width", self.w2_half_width)?;
        for i in 0..2 {
            // α_if‖φ̂_if‖² < 2, β_ig‖φ̂_ig‖² < 2 (conditions 8.4.58–65).
            rate(
                v,
                &format!("controller.rates_f[{i}]"),
                &self.rates_f[i],
                2.0,
            )?;
            rate(
                v,
                &format!("controller.rates_g[{i}]"),
                &self.rates_g[i],
                2.0,
            )?;
        }
        theorem_8_3_2_rates(
            v,
            self.kv,
            ("controller.rates_f[2]", &self.rates_f[2]),
            ("controller.rates_g[2]", &self.rates_g[2]),
        )?;
        v.finite_arr("controller.b", &self.b)?;
        self.switching.validate(v)?;
        leakage(
            v,
            "controller.delta",
            self.delta.as_ref().map(|d| &d[..]),
            no_pe,
        )?;
        leakage(
            v,
            "controller.rho",
            self.rho.as_ref().map(|d| &d[..]),
            no_pe,
        )?;
        g_leakage_regressor(v, self.g_leakage_regressor, self.rho.is_some())
    }
}

impl DiscreteIdentifierConfig {
    pub(crate) fn validate(&self, v: &Validator<'_>) -> Result<(), ConfigError> {
        discrete_kv(v, self.kv)?;
        hidden_in(v, self.hidden, super::DISCRETE_THREE_LAYER_HIDDEN)?;
        v.positive("controller.w1_half_width", self.w1_half_width)?;
        v.positive("controller.w2_half_width", self.w2_half_width)?;
        rate(v, "controller.rates[0]", &self.rates[0], 2.0)?;
        rate(v, "controller.rates[1]", &self.rates[1], 2.0)?;
        rate(v, "controller.rates[2]", &self.rates[2], 1.0)?;
        v.finite_arr("controller.b", &self.b)?;
        for (i, g) in self.gamma.iter().enumerate() {
            let key = format!("controller.gamma[{i}]");
            v.finite(&key, *g)?;
            if !(*g >= 0.0 && *g < 1.0) {
                return Err(v.err(&key, num(*g), "must be in [0, 1)"));
            }
        }
        v.finite("controller.input.amplitude", self.input.amplitude)?;
        v.positive("controller.input.period", self.input.period)?;
        v.finite("controller.input.phase", self.input.phase)
    }
}
