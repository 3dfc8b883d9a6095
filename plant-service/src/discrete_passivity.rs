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
//!
//! **g-net block** (Tables 8.3.1 / 8.3.2 on a teacher g, `[plant.teacher]` `g_bias`: g = W_gᵀφ,
//! W_g known). As coded, Ŵ_g′(k+1) = (1 − c_g)Ŵ_g(k) + β φ(k) u_c(k) r₊ with
//! c_g = ρ‖I − βψψᵀ‖ (ψ = φu_c by default, φ with `g_leakage_regressor = "phi"`) if I(k) = 1,
//! Ŵ_g′(k+1) = Ŵ_g(k) if I(k) = 0; then the ĝ floor projection
//! at sample k + 1 gives Ŵ_g(k+1) (= Ŵ_g′(k+1) when it does not fire). With
//! L_g = (1/β₀)‖W̃_g‖², β₀ = β(0), ψ_g = W̃_gᵀφ = g̃(x(k)), ĝ = Ŵ_gᵀφ, the same expansion as
//! the f-net's with φ → φu_c, f̂ → ĝu_c gives exactly
//!
//! ```text
//! ΔL_g = (β/β₀)(−2 u_c r₊ ψ_g + β‖φ‖² u_c² r₊²) − (β/β₀) g_g + P(k)      u = r₊, y = −g̃u_c
//! g_g  = 2c_g u_c r₊ ĝ − (2c_g/β)⟨W̃_g, Ŵ_g⟩ − (c_g²/β)‖Ŵ_g‖²                      (I(k) = 1)
//! P(k) = L_g(Ŵ_g(k+1)) − L_g(Ŵ_g′(k+1))                         the projection's own term
//! ```
//!
//! I(k) = 0 (u_r in control): the g-net is not updated, supply = dissipation = 0 and ΔL_g = P.
//! P is read from the controller's actual weights before and after the projection
//! ([`controller_service::nets::one_layer_view::GNetView`]), so the law's part is still checked on
//! the projected steps. The projection is onto {W : Wᵀφ ≥ floor}, which holds W_g wherever
//! g(x) ≥ floor, so there P ≤ 0. The two error-system inputs combine: r₊ = k_v r + f̃ + g̃u_c +
//! g u_d + d, so the f- and g-blocks' supplies −2r₊ψ and −2r₊ψ_g u_c add to −2r₊(f̃ + g̃u_c).
//!
//! [`OneLayerPassivity`] evaluates both sides of every identity from the controller's actual
//! Ŵ ([`OneLayerView`]) and reports the residuals, the storages, the supplies and the
//! dissipations.

use crate::closed_loop::run_in_process;
use crate::discrete::brunovsky::DiscreteBrunovsky;
use controller_service::nets::one_layer_view::{GNetView, OneLayerView};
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
    /// The g-net's part (a teacher g under Tables 8.3.x).
    g_net: Option<PendingG>,
}

/// What sample k leaves for the g-net's balance of step k → k + 1.
#[derive(Debug, Clone, Copy)]
struct PendingG {
    /// Ŵ_g(k) after the floor projection at k.
    w_hat: [f64; MAX_BASIS],
    beta: f64,
    u_c: f64,
    indicator: bool,
    /// c_g = ρ‖I − βφφᵀ‖ exactly as the law forms it (0 without leakage or with I = 0).
    c: f64,
}

/// The g-net block of one step k → k + 1 (Tables 8.3.1 / 8.3.2 on a teacher g; module docs).
/// L_g = (1/β₀)‖W̃_g‖², β₀ = β(0); W̃_g = W_g − Ŵ_g; Ŵ_g′(k+1) is the weight after the law and
/// before the floor projection at k + 1, Ŵ_g(k+1) the one after it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GStepBalance {
    /// I(k): the law tuned the g-net at this step (I = 0: Ŵ_g′(k+1) = Ŵ_g(k), supply and
    /// dissipation 0).
    pub updated: bool,
    /// The floor projection at k + 1 moved Ŵ_g.
    pub projected: bool,
    /// ‖W̃_g(k)‖, ‖W̃_g(k+1)‖.
    pub weight_error: f64,
    pub weight_error_next: f64,
    /// L_g(k), L_g′(k+1) (before the projection), L_g(k+1).
    pub storage: f64,
    pub storage_unprojected_next: f64,
    pub storage_next: f64,
    /// (β/β₀)(−2 u_c r₊ ψ_g + β‖φ‖² u_c² r₊²), ψ_g = W̃_gᵀφ = g̃(x(k)) (0 if I = 0).
    pub supply: f64,
    /// (β/β₀)(2c_g u_c r₊ ĝ − (2c_g/β)⟨W̃_g, Ŵ_g⟩ − (c_g²/β)‖Ŵ_g‖²) (0 if I = 0 or ρ = 0).
    pub dissipation: f64,
    /// (β/β₀)(c_g(2 − c_g)/β)‖W̃_g(k)‖², its leading part.
    pub dissipation_quadratic: f64,
    /// The projection's change of storage L_g(k+1) − L_g′(k+1) (0 when not projected).
    pub projection: f64,
    /// ΔL_g − (supply − dissipation): round-off on the steps without projection, the
    /// projection's change on the others.
    pub residual: f64,
    /// ΔL_g − (supply − dissipation + projection): round-off on every step.
    pub residual_with_projection: f64,
    /// β(k)/β₀.
    pub rate_ratio: f64,
}

/// Whole-run figures of the g-net block (summary.json's `passivity.g_net`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct GNetFigures {
    /// Steps balanced, and those with I(k) = 1 (the others have supply = dissipation = 0).
    pub steps: u64,
    pub updated_steps: u64,
    /// β₀ = β(0), the weight of L_g = (1/β₀)‖W̃_g‖².
    pub beta_0: f64,
    /// L_g after the floor projection of sample 0, at the end, and its maximum.
    pub storage_initial: f64,
    pub storage_final: f64,
    pub storage_max: f64,
    /// ‖W̃_g‖.
    pub weight_error_initial: f64,
    pub weight_error_final: f64,
    pub weight_error_max: f64,
    /// Σ supply, Σ dissipation (= 0 for Table 8.3.1), min dissipation, steps with
    /// dissipation > 0.
    pub supply_total: f64,
    pub dissipation_total: f64,
    pub dissipation_min: f64,
    pub dissipation_positive_steps: u64,
    /// Steps whose floor projection moved Ŵ_g, and Σ of their storage change.
    pub projected_steps: u64,
    pub projection_storage_change: f64,
    /// storage_final − storage_initial − (supply_total − dissipation_total +
    /// projection_storage_change): the telescoped identity.
    pub balance_residual: f64,
    /// max |ΔL_g − (supply − dissipation + projection)| over all steps.
    pub identity_max_residual: f64,
    /// The same relative to the step's largest of L_g(k), L_g′(k+1), L_g(k+1).
    pub identity_max_relative_residual: f64,
    /// max relative |ΔL_g − (supply − dissipation)| over the steps without projection.
    pub identity_unprojected_max_relative_residual: f64,
    /// β(k)/β₀ over the updated steps.
    pub rate_ratio_min: f64,
    pub rate_ratio_max: f64,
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
    /// The g-net block (a teacher g under Tables 8.3.x), None otherwise.
    pub g_net: Option<GStepBalance>,
}

/// Whole-run figures (summary.json's `passivity` object; docs/book/ch8.md, "§8.5 passivity, measured").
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
    /// The g-net block (a teacher g under Tables 8.3.x; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub g_net: Option<GNetFigures>,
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
    /// The teacher g's W_g (`n` entries used), if the plant has one.
    w_g: Option<[f64; MAX_BASIS]>,
    /// β₀ = β(0), the weight of L_g; None until the first sample, or for the whole run if the
    /// first sample shows no g-net or no positive β(0) (the g block is then not balanced).
    beta0: Option<f64>,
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
        let w_g = model
            .nonlinearity
            .teacher_g_weights()
            .filter(|g| g.len() == teacher.len())
            .map(|g| {
                let mut w_g = [0.0; MAX_BASIS];
                w_g[..g.len()].copy_from_slice(g);
                w_g
            });
        Some(Self {
            model,
            w,
            n: teacher.len(),
            pending: None,
            alpha0: None,
            w_g,
            beta0: None,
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
        let g_net = self.pending_g(view, phi_sq);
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
            g_net,
        };
        self.alpha0.get_or_insert(view.alpha);
        pending.w_hat[..n].copy_from_slice(view.w_hat);
        pending.phi[..n].copy_from_slice(view.phi);
        self.pending = Some(pending);
        balance
    }

    /// What the g-net's balance of step k → k + 1 needs from sample k's view (None: no teacher
    /// g, no g-net in the view, or β(0) not positive, for the whole run).
    fn pending_g(&mut self, view: &OneLayerView<'_>, phi_sq: f64) -> Option<PendingG> {
        self.w_g?;
        let g = view.g_net.filter(|g| g.w_hat.len() == self.n)?;
        if self.figures.steps == 0 && self.pending.is_none() && self.beta0.is_none() {
            if g.beta.is_finite() && g.beta > 0.0 {
                self.beta0 = Some(g.beta);
            } else {
                self.w_g = None;
                return None;
            }
        }
        self.beta0?;
        let mut w_hat = [0.0; MAX_BASIS];
        w_hat[..self.n].copy_from_slice(g.w_hat);
        Some(PendingG {
            w_hat,
            beta: g.beta,
            u_c: g.u_c,
            indicator: g.indicator,
            // The shrink factor exactly as the law computes it (its norm on the regressor
            // the view names).
            c: match g.leakage {
                Some(l) if g.indicator => {
                    let beta_psi_sq = g.leakage_regressor.beta_psi_sq(g.beta, phi_sq, g.u_c);
                    l.gamma * l.norm.of(beta_psi_sq, self.n)
                }
                _ => 0.0,
            },
        })
    }

    /// The g-net's step k → k + 1 from sample k's `p` (φ(k) = `phi`) and sample k + 1's view
    /// (Ŵ_g(k+1), before and after its floor projection) with r(k+1) = `r_next`.
    fn balance_g(
        &self,
        p: &PendingG,
        phi: &[f64],
        next: &GNetView<'_>,
        r_next: f64,
    ) -> Option<GStepBalance> {
        let (w_g, b0) = (self.w_g.as_ref()?, self.beta0?);
        let n = self.n;
        if next.w_hat.len() != n || next.w_hat_unprojected.is_some_and(|w| w.len() != n) {
            return None;
        }
        let unprojected = next.w_hat_unprojected.unwrap_or(next.w_hat);
        let (mut wt_sq, mut wt_mid_sq, mut wt_next_sq) = (0.0, 0.0, 0.0);
        let (mut psi, mut g_hat, mut phi_sq, mut cross, mut w_hat_sq) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let wt = w_g[i] - p.w_hat[i];
            let wt_mid = w_g[i] - unprojected[i];
            let wt_next = w_g[i] - next.w_hat[i];
            wt_sq += wt * wt;
            wt_mid_sq += wt_mid * wt_mid;
            wt_next_sq += wt_next * wt_next;
            psi += wt * phi[i];
            g_hat += p.w_hat[i] * phi[i];
            phi_sq += phi[i] * phi[i];
            cross += wt * p.w_hat[i];
            w_hat_sq += p.w_hat[i] * p.w_hat[i];
        }
        let (storage, storage_mid, storage_next) = (wt_sq / b0, wt_mid_sq / b0, wt_next_sq / b0);
        let (supply, dissipation, quadratic, scale) = if p.indicator {
            let (b, c, e) = (p.beta, p.c, p.u_c * r_next);
            let scale = b / b0;
            (
                scale * (-2.0 * e * psi + b * phi_sq * e * e),
                scale * (2.0 * c * e * g_hat - 2.0 * c / b * cross - c * c / b * w_hat_sq),
                scale * c * (2.0 - c) / b * wt_sq,
                scale,
            )
        } else {
            (0.0, 0.0, 0.0, 0.0)
        };
        let projection = storage_next - storage_mid;
        let change = storage_next - storage;
        Some(GStepBalance {
            updated: p.indicator,
            projected: next.w_hat_unprojected.is_some(),
            weight_error: wt_sq.sqrt(),
            weight_error_next: wt_next_sq.sqrt(),
            storage,
            storage_unprojected_next: storage_mid,
            storage_next,
            supply,
            dissipation,
            dissipation_quadratic: quadratic,
            projection,
            residual: change - (supply - dissipation),
            residual_with_projection: change - (supply - dissipation + projection),
            rate_ratio: scale,
        })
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
            g_net: match (&p.g_net, &next.g_net) {
                (Some(g), Some(gv)) => self.balance_g(g, &p.phi[..n], gv, r_next),
                _ => None,
            },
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
        if let Some(g) = &b.g_net {
            let first = f.g_net.is_none();
            let gf = f.g_net.get_or_insert_with(GNetFigures::default);
            Self::record_g(gf, g, first, self.beta0.unwrap_or(0.0));
        }
    }

    fn record_g(f: &mut GNetFigures, b: &GStepBalance, first: bool, beta0: f64) {
        if first {
            f.beta_0 = beta0;
            f.storage_initial = b.storage;
            f.storage_max = b.storage;
            f.weight_error_initial = b.weight_error;
            f.weight_error_max = b.weight_error;
            f.dissipation_min = b.dissipation;
            f.rate_ratio_min = f64::INFINITY;
        }
        f.steps += 1;
        f.updated_steps += u64::from(b.updated);
        f.storage_final = b.storage_next;
        f.storage_max = f.storage_max.max(b.storage_next);
        f.weight_error_final = b.weight_error_next;
        f.weight_error_max = f.weight_error_max.max(b.weight_error_next);
        f.supply_total += b.supply;
        f.dissipation_total += b.dissipation;
        f.dissipation_min = f.dissipation_min.min(b.dissipation);
        f.dissipation_positive_steps += u64::from(b.dissipation > 0.0);
        f.projected_steps += u64::from(b.projected);
        f.projection_storage_change += b.projection;
        f.balance_residual = (f.storage_final - f.storage_initial)
            - (f.supply_total - f.dissipation_total + f.projection_storage_change);
        let scale = b
            .storage
            .max(b.storage_unprojected_next)
            .max(b.storage_next)
            .max(f64::MIN_POSITIVE);
        f.identity_max_residual = f
            .identity_max_residual
            .max(b.residual_with_projection.abs());
        f.identity_max_relative_residual = f
            .identity_max_relative_residual
            .max(b.residual_with_projection.abs() / scale);
        if !b.projected {
            f.identity_unprojected_max_relative_residual = f
                .identity_unprojected_max_relative_residual
                .max(b.residual.abs() / scale);
        }
        if b.updated {
            f.rate_ratio_min = f.rate_ratio_min.min(b.rate_ratio);
            f.rate_ratio_max = f.rate_ratio_max.max(b.rate_ratio);
        }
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
    fn prepare(&mut self, t_next: f64) {
        self.inner.prepare(t_next)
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
    let mut plant = crate::from_scenario::build_plant(s);
    let mut controller = crate::from_scenario::build_controller(s).ok()?;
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
    use controller_service::nets::discrete::{
        Leakage, LeakageNorm, LeakageRegressor, OneLayerNet, RandomSigmoidBasis, Regressor,
    };
    use nalgebra::{SVector, Vector1, Vector3};
    use shared_types::config::{
        DiscreteBrunovskyConfig, DiscreteDisturbanceConfig, DiscreteNonlinearity, TeacherNetConfig,
    };

    /// The teacher plant of the tests; `g`: the teacher g's (g_bias, g_weight_seed,
    /// g_weight_half_width), None for g = 1.
    fn teacher_plant(g: Option<(f64, u64, f64)>) -> DiscreteBrunovsky {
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
                g_bias: g.map(|g| g.0),
                g_weight_seed: g.map(|g| g.1),
                g_weight_half_width: g.map(|g| g.2),
            }),
        })
    }

    fn teacher_model() -> DiscreteBrunovsky {
        teacher_plant(None)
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
            g_net: None,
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
            g_net: None,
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

    /// The teacher plant with a teacher g: W_g = [1.5, U(±0.02)] on the same basis.
    fn teacher_model_g() -> DiscreteBrunovsky {
        teacher_plant(Some((1.5, 3, 0.02)))
    }

    /// How the hand-made chapter 8 step runs and what its views claim.
    #[derive(Clone, Copy)]
    struct GCase {
        /// Ŵ_g(0) = W_g + offset · [1, −1, 1, …].
        offset: f64,
        /// I(0) as the law uses it, and as the view claims it.
        indicator: bool,
        claimed_indicator: bool,
        /// ρ-leakage as used and as claimed.
        used: Option<Leakage>,
        claimed: Option<Leakage>,
        /// The floor of the projection at sample 1 (None: no projection), and whether the
        /// view shows the unprojected weights.
        floor: Option<f64>,
        shows_unprojected: bool,
    }

    const G_PLAIN: GCase = GCase {
        offset: 0.1,
        indicator: true,
        claimed_indicator: true,
        used: None,
        claimed: None,
        floor: None,
        shows_unprojected: true,
    };

    /// Two samples of Table 8.3.x's g-net by hand: Ŵ_g(1) from the law's own `delta_update`
    /// on φ(0) with the error u_c(0) r(1) and the rate β (if I = 1), then the floor projection
    /// at sample 1 (`project_floor`), r(1) = k_v r(0) + ζ(0) with the teacher's f and g.
    fn g_step(case: GCase) -> GStepBalance {
        use controller_service::discrete::feedback::switching::project_floor;
        let model = teacher_model_g();
        let w_g = model.nonlinearity.teacher_g_weights().unwrap().to_vec();
        let mut m = OneLayerPassivity::new(model).unwrap();
        let basis = RandomSigmoidBasis::<3, 10, 11>::new(5.0, 1).unwrap();
        let (x, kv, alpha, beta, r0, t, v) = ([0.4, -0.3], 0.2, 0.01, 0.05, 0.3, 2.0, 0.7);
        let phi = basis.eval(&Vector3::new(1.0, x[0], x[1]));
        let f_net = OneLayerNet::<11, 1> {
            w: SVector::from_fn(|i, _| 0.1 * (i as f64 - 5.0)),
        };
        let mut g_net = OneLayerNet::<11, 1> {
            w: SVector::from_fn(|i, _| w_g[i] + case.offset * if i % 2 == 0 { 1.0 } else { -1.0 }),
        };
        let g_hat = g_net.output(&phi)[0];
        let u_c = (-f_net.output(&phi)[0] + v) / g_hat;
        let u = u_c;
        let zeta = model.f(&x) + model.g(&x) * u + model.disturbance(t) - v;
        let r1 = kv * r0 + zeta;
        let w_g0 = g_net.w;
        let view0 = OneLayerView {
            w_hat: f_net.w.as_slice(),
            phi: phi.as_slice(),
            alpha,
            r: r0,
            kv,
            leakage: None,
            v,
            g_net: Some(GNetView {
                w_hat: w_g0.as_slice(),
                w_hat_unprojected: None,
                beta,
                u_c,
                indicator: case.claimed_indicator,
                leakage: case.claimed,
                // The hand-made law below leaks on φ (`delta_update`).
                leakage_regressor: LeakageRegressor::Phi,
            }),
        };
        assert!(m.observe(t, &[x[1], x[0], x[1]], u, &view0).is_none());
        let mut f_next = f_net;
        f_next.delta_update(&Regressor::new(phi), &Vector1::new(r1), alpha, None);
        if case.indicator {
            g_net.delta_update(
                &Regressor::new(phi),
                &Vector1::new(u_c * r1),
                beta,
                case.used,
            );
        }
        let x1 = [x[1], 0.1];
        let phi1 = basis.eval(&Vector3::new(1.0, x1[0], x1[1]));
        let before = g_net.w;
        let projected = case
            .floor
            .is_some_and(|floor| project_floor(g_net.w.as_mut_slice(), phi1.as_slice(), floor));
        let view1 = OneLayerView {
            w_hat: f_next.w.as_slice(),
            phi: phi1.as_slice(),
            alpha,
            r: r1,
            kv,
            leakage: None,
            v: 0.0,
            g_net: Some(GNetView {
                w_hat: g_net.w.as_slice(),
                w_hat_unprojected: (projected && case.shows_unprojected)
                    .then_some(before.as_slice()),
                beta,
                u_c: 0.0,
                indicator: true,
                leakage: case.claimed,
                leakage_regressor: LeakageRegressor::Phi,
            }),
        };
        let b = m
            .observe(t + 1.0, &[x1[1], x1[0], x1[1]], 0.0, &view1)
            .unwrap();
        assert!(b.residual_w.abs() < 1e-14 * b.storage_w.max(b.storage_w_next));
        assert!(b.residual_r.abs() < 1e-15, "ζ uses the teacher g: {b:?}");
        b.g_net.expect("a g-net block")
    }

    fn g_scale(b: &GStepBalance) -> f64 {
        b.storage
            .max(b.storage_unprojected_next)
            .max(b.storage_next)
    }

    /// The g-net identity ΔL_g = −2u_c r₊ψ_g + β‖φ‖²u_c²r₊² − g_g holds for the law as coded,
    /// with and without ρ; ρ = 0 has no dissipation; far from W_g the ρ-term dissipates, near
    /// its quadratic part (c(2 − c)/β)‖W̃_g‖².
    #[test]
    fn g_net_identity_holds_for_the_coded_law() {
        for (offset, l) in [
            (0.0, None),
            (0.1, None),
            (0.1, leak(0.01)),
            (3.0, leak(0.01)),
        ] {
            let b = g_step(GCase {
                offset,
                used: l,
                claimed: l,
                ..G_PLAIN
            });
            assert!(b.updated && !b.projected);
            assert!(b.supply != 0.0);
            assert!(
                b.residual.abs() < 1e-14 * g_scale(&b),
                "{offset} {l:?}: {b:?}"
            );
            assert_eq!(b.residual, b.residual_with_projection);
            assert_eq!(b.projection, 0.0);
            if l.is_none() {
                assert_eq!(b.dissipation, 0.0);
            }
        }
        let far = g_step(GCase {
            offset: 3.0,
            used: leak(0.01),
            claimed: leak(0.01),
            ..G_PLAIN
        });
        assert!(far.dissipation > 0.0);
        assert!(
            (far.dissipation / far.dissipation_quadratic - 1.0).abs() < 0.2,
            "{far:?}"
        );
    }

    /// I(k) = 0: the law leaves Ŵ_g unchanged, supply and dissipation are 0, ΔL_g = 0 exactly.
    #[test]
    fn an_unupdated_g_net_has_no_supply_and_no_dissipation() {
        let b = g_step(GCase {
            indicator: false,
            claimed_indicator: false,
            used: leak(0.01),
            claimed: leak(0.01),
            ..G_PLAIN
        });
        assert!(!b.updated);
        assert_eq!((b.supply, b.dissipation, b.rate_ratio), (0.0, 0.0, 0.0));
        assert_eq!(b.storage_next, b.storage);
        assert_eq!(b.residual, 0.0);
    }

    /// A floor projection at k + 1 is its own term: ΔL_g − (supply − dissipation) is the
    /// projection's storage change (far above round-off), and with it the identity holds; the
    /// projection onto {W : Wᵀφ ≥ floor} with W_g inside (g(x) > floor) does not increase L_g.
    #[test]
    fn the_floor_projection_is_a_separate_term() {
        let g1 = teacher_model_g().g(&[-0.3, 0.1]);
        // ĝ(0) = W_gᵀφ + 0.4·(φ-weighted ±1) is pushed below the floor by a large negative
        // offset; the floor g(x(1)) − 0.05 keeps W_g inside the half-space.
        let b = g_step(GCase {
            offset: -0.4,
            used: leak(0.01),
            claimed: leak(0.01),
            floor: Some(g1 - 0.05),
            ..G_PLAIN
        });
        assert!(b.projected, "{b:?}");
        assert!(b.projection < 0.0, "{b:?}");
        assert!((b.residual - b.projection).abs() < 1e-14 * g_scale(&b));
        assert!(b.residual.abs() > 1e-6 * g_scale(&b));
        assert!(
            b.residual_with_projection.abs() < 1e-14 * g_scale(&b),
            "{b:?}"
        );
    }

    /// The g-net check can fail: a view that misstates the law (ρ applied but not declared, I
    /// claimed 1 when the law did not update, a projection not shown) leaves a residual far
    /// above round-off.
    #[test]
    fn a_misstated_g_net_law_leaves_a_residual() {
        let g1 = teacher_model_g().g(&[-0.3, 0.1]);
        for case in [
            GCase {
                used: leak(0.01),
                ..G_PLAIN
            },
            GCase {
                claimed: leak(0.01),
                ..G_PLAIN
            },
            GCase {
                indicator: false,
                ..G_PLAIN
            },
            GCase {
                offset: -0.4,
                floor: Some(g1 - 0.05),
                shows_unprojected: false,
                ..G_PLAIN
            },
        ] {
            let b = g_step(case);
            assert!(
                b.residual_with_projection.abs() > 1e-6 * g_scale(&b),
                "{b:?}"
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
        m.nonlinearity = crate::discrete::brunovsky::Nonlinearity::NarendraParthasarathy;
        assert!(OneLayerPassivity::new(m).is_none(), "W unknown");
    }
}
