//! The boundedness soak: every learning law (every scenario whose controller tunes NN weights or
//! adaptive estimates) run in process for a multiple of its scenario's duration, no outputs,
//! with the norm of its learned quantities sampled at every step. A law with a robustifying term
//! (κ e-modification, leakage, projection) must stay bounded; a law without one (the book's ideal
//! case, plain backprop, the PE tables) is measured and reported, drift or not.
//!
//! **Learned norm** ‖Θ‖: √(Σ of the squares of the controller's learned-weight norms) — the
//! state values named `*_norm` (‖W‖, ‖V‖, ‖Ŵ_f‖, …), the `weight_norm_names` (chapter 6), and
//! the adaptive estimates (`phi[i]`, `lambda_hat`).
//!
//! **Verdict** over a run of N steps: the law is *bounded* when the largest ‖Θ‖ of the second
//! half (k > N/2) is at most [`BOUNDED_GROWTH`] × the largest of the first half. A law whose
//! norm has reached its ultimate bound sets no new maximum after it (the reference and the
//! plant's disturbances repeat, so the second half revisits what the first half saw); a
//! drifting law keeps setting new maxima.

use controller_service::saved_state::{SavedState, StateError};
use controller_service::LoopController;
use plant_service::closed_loop::{run_in_process, LoopEnd};
use plant_service::from_scenario::{build_controller, build_plant};
use shared_types::config::ControllerConfig;
use shared_types::Scenario;
use std::ops::ControlFlow;

/// The largest second-half / first-half ratio of the maximum ‖Θ‖ that still counts as bounded
/// (module docs).
pub const BOUNDED_GROWTH: f64 = 1.1;

/// What the book says of a law's weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// A robustifying term (named): must stay bounded.
    Bounded(&'static str),
    /// No robustifying term (why): may drift, reported.
    MayDrift(&'static str),
    /// The loop itself is unstable by design (why): it must end diverged.
    Diverges(&'static str),
}

/// One law of the soak: a scenario, optionally edited.
#[derive(Debug, Clone, Copy)]
pub struct Law {
    pub scenario: &'static str,
    /// A label for the edit (empty: the scenario as written).
    pub variant: &'static str,
    pub edit: Option<fn(&mut Scenario)>,
    pub expect: Expect,
}

const fn law(scenario: &'static str, expect: Expect) -> Law {
    Law {
        scenario,
        variant: "",
        edit: None,
        expect,
    }
}

use Expect::{Bounded, Diverges, MayDrift};

fn hebbian_without_kappa(s: &mut Scenario) {
    if let ControllerConfig::TwoLayerNn(c) = &mut s.controller {
        c.kappa = 0.0;
    }
}

/// Every learning law of `scenarios/` (and the Hebbian law without κ).
pub const LAWS: &[Law] = &[
    law("ex3_4_1_adaptive", MayDrift("gradient law, Table 3.4.1")),
    law(
        "ex3_4_1_adaptive_unmodelled",
        MayDrift("gradient law, wrong regressor"),
    ),
    law("ex4_2_1_flnn", MayDrift("backprop, Table 4.2.1")),
    law("ex4_2_2_flnn_emod", Bounded("κ e-mod, Table 4.2.2")),
    law("ex4_3_1_two_layer_nn", Bounded("κ, Table 4.3.2")),
    law("ex4_3_1_disturbance", Bounded("κ, Table 4.3.2")),
    law("ex4_3_1_hebbian", Bounded("κ, Table 4.3.3")),
    // Table 4.3.2 on URDF arms (the n-joint laws)
    law("ex4_3_1_two_layer_nn_urdf", Bounded("κ, Table 4.3.2")),
    law("arm3_two_layer_nn", Bounded("κ, Table 4.3.2")),
    law("arm6_two_layer_nn", Bounded("κ, Table 4.3.2")),
    Law {
        scenario: "ex4_3_1_hebbian",
        variant: "κ = 0",
        edit: Some(hebbian_without_kappa),
        expect: MayDrift("Hebbian without κ"),
    },
    law("ex4_3_1_ideal", MayDrift("ideal case, Table 4.3.1")),
    law(
        "ex4_4_flnn_exact_basis",
        MayDrift("backprop, Table 4.2.1 (PE)"),
    ),
    law("ex4_4_partitioned_nn", Bounded("κ e-mod, Table 4.2.2")),
    law("ex5_1_1_force_position", Bounded("κ, Table 5.1.1")),
    law(
        "ex5_1_1_force_position_naive",
        Diverges("κ, Table 5.1.1; the raw force one sample late: unstable loop"),
    ),
    law("ex5_3_1_flexible_link_eps01", Bounded("κ, Table 5.3.1")),
    law("ex5_3_1_flexible_link_eps026", Bounded("κ, Table 5.3.1")),
    law(
        "ex5_3_1_flexible_link_no_correction",
        Bounded("κ, Table 5.3.1"),
    ),
    law("ex5_4_1_rled_backstepping_nn", Bounded("κ, Table 5.4.1")),
    law("ex6_2_1_nn_known_g", Bounded("κ, Table 6.2.1")),
    law("ex6_3_1_van_der_pol", Bounded("κ + ĝ floor, Table 6.3.1")),
    law("ex6_3_2_ill_defined", Bounded("κ + ĝ floor, Table 6.3.1")),
    law("ex6_3_3_cstr_case1", Bounded("κ + ĝ floor, Table 6.3.1")),
    law("ex6_3_3_cstr_case2", Bounded("κ + ĝ floor, Table 6.3.1")),
    law("ex6_3_3_cstr_case3", Bounded("κ + ĝ floor, Table 6.3.1")),
    law("ex7_2_1_one_layer_pe", MayDrift("Table 7.2.1, PE needed")),
    law("ex7_2_1_projection", MayDrift("Table 7.2.1, PE needed")),
    law("ex7_2_2_one_layer", Bounded("leakage Γ, Table 7.2.2")),
    law("ex7_3_1_three_layer_pe", MayDrift("Table 7.3.1, PE needed")),
    law("ex7_3_2_three_layer", Bounded("leakage Γ_i, Table 7.3.2")),
    law("ex7_4_passivity_teacher", Bounded("leakage Γ, Table 7.2.2")),
    law(
        "ex7_4_passivity_teacher_lossless",
        MayDrift("Table 7.2.1, PE needed"),
    ),
    law(
        "ex8_3_1_one_layer_pe",
        MayDrift("Table 8.3.1, PE needed (ĝ floor)"),
    ),
    law(
        "ex8_3_2_one_layer",
        Bounded("leakage δ, ρ + ĝ floor, Table 8.3.2"),
    ),
    law(
        "ex8_4_1_multilayer_pe",
        MayDrift("Table 8.4.1, PE needed (ĝ floor)"),
    ),
    law(
        "ex8_4_2_multilayer",
        Bounded("leakage δ_i, ρ_i + ĝ floor, Table 8.4.2"),
    ),
    law(
        "ex8_5_passivity_teacher",
        Bounded("leakage δ, ρ + ĝ floor, Table 8.3.2"),
    ),
    law(
        "ex8_5_passivity_teacher_g",
        Bounded("leakage δ, ρ + ĝ floor, Table 8.3.2"),
    ),
    law(
        "ex8_5_passivity_teacher_g_lossless",
        MayDrift("Table 8.3.1, PE needed (ĝ floor)"),
    ),
];

/// The controller kinds that learn (weights or estimates); every scenario of one of them must
/// be in [`LAWS`] (checked by the test), except `ex9_3_1_identifier`, whose weights the loop
/// interface does not show, and `ex5_4_1_rled_pd`, whose nets are not tuned (`networks = "off"`).
pub const LEARNING_KINDS: &[&str] = &[
    "adaptive",
    "flnn",
    "two_layer_nn",
    "partitioned_nn",
    "force_position_nn",
    "singular_perturbation_nn",
    "rled_backstepping",
    "nn_known_g",
    "nn_unknown_g",
    "discrete_one_layer",
    "discrete_one_layer_pe",
    "discrete_three_layer",
    "discrete_three_layer_pe",
    "discrete_fb_one_layer",
    "discrete_fb_one_layer_pe",
    "discrete_fb_multilayer",
    "discrete_fb_multilayer_pe",
];

/// The scenarios of a learning kind that the soak does not cover, with why.
pub const NOT_COVERED: &[(&str, &str)] = &[
    (
        "ex9_3_1_identifier",
        "the identifier's weights are not shown by the loop interface",
    ),
    (
        "ex5_4_1_rled_pd",
        "PD baseline (networks = \"off\"): the nets are not tuned",
    ),
];

/// One soak result.
#[derive(Debug, Clone)]
pub struct SoakResult {
    pub law: Law,
    pub steps: u64,
    /// ‖Θ‖ at k = 0, at the scenario's own duration (1×), at N/2 and at N.
    pub initial: f64,
    pub at_1x: f64,
    pub mid: f64,
    pub last: f64,
    /// The largest ‖Θ‖ of the first and of the second half.
    pub max_first: f64,
    pub max_second: f64,
    /// How the run ended (`completed` or the divergence).
    pub ended: String,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl SoakResult {
    /// max_second / max_first.
    pub fn growth(&self) -> f64 {
        if self.max_first > 0.0 {
            self.max_second / self.max_first
        } else if self.max_second > 0.0 {
            f64::INFINITY
        } else {
            1.0
        }
    }

    /// Completed with the second half's maximum within [`BOUNDED_GROWTH`] of the first's.
    pub fn bounded(&self) -> bool {
        self.ended == "completed" && self.growth() <= BOUNDED_GROWTH
    }

    /// Whether the result is what [`Law::expect`] requires: bounded for a robustified law, an
    /// unstable loop ended diverged; a law that may drift meets it either way (reported).
    pub fn as_expected(&self) -> bool {
        match self.law.expect {
            Expect::Bounded(_) => self.bounded(),
            Expect::Diverges(_) => self.ended.starts_with("diverged"),
            Expect::MayDrift(_) => true,
        }
    }
}

/// ‖Θ‖ at the sample points of a soak, and the halves' maxima.
#[derive(Debug, Clone, Copy)]
struct Track {
    steps_1x: u64,
    half: u64,
    steps: u64,
    k: u64,
    initial: f64,
    at_1x: f64,
    mid: f64,
    last: f64,
    max_first: f64,
    max_second: f64,
}

impl Track {
    fn record(&mut self, theta: f64) {
        let k = self.k;
        if k == 0 {
            self.initial = theta;
        }
        if k == self.steps_1x {
            self.at_1x = theta;
        }
        if k == self.half {
            self.mid = theta;
        }
        if k == self.steps {
            self.last = theta;
        }
        // NaN compares false: a non-finite ‖Θ‖ leaves the maxima, the runner stops the run.
        if k <= self.half {
            self.max_first = self.max_first.max(theta);
        } else {
            self.max_second = self.max_second.max(theta);
        }
        self.k += 1;
    }
}

/// A controller that measures ‖Θ‖ after every `control` (once per sample k; the runner's
/// observer cannot see the controller); everything else is forwarded unchanged.
struct Probed<'a> {
    inner: &'a mut dyn LoopController,
    /// Indices of the learned state values.
    learned: Vec<usize>,
    n_weight_norms: usize,
    values: Vec<f64>,
    norms: Vec<f64>,
    track: Track,
}

impl LoopController for Probed<'_> {
    fn control(&mut self, t: f64, x: &[f64], u: &mut [f64]) {
        self.inner.control(t, x, u);
        self.inner.state_values(&mut self.values);
        self.inner.weight_norms(&mut self.norms);
        let mut sq = 0.0;
        for &i in &self.learned {
            sq += self.values[i] * self.values[i];
        }
        for w in &self.norms[..self.n_weight_norms] {
            sq += w * w;
        }
        self.track.record(sq.sqrt());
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
}

/// Whether a state value is a learned quantity (module docs).
fn is_learned(name: &str) -> bool {
    name.ends_with("_norm") || name.starts_with("phi[") || name == "lambda_hat"
}

/// Runs `law` for `factor` × its scenario's duration. Errors: the scenario does not load, its
/// controller does not build, or it reports no learned quantity.
pub fn soak(law: &Law, factor: f64) -> Result<SoakResult, String> {
    let mut s = Scenario::load(crate::scenario_path(law.scenario)).map_err(|e| e.to_string())?;
    if let Some(edit) = law.edit {
        edit(&mut s);
    }
    let steps_1x = s.run.steps();
    s.run.duration *= factor;
    let steps = s.run.steps();
    let mut plant = build_plant(&s);
    let mut controller = build_controller(&s).map_err(|e| format!("{}: {e}", law.scenario))?;
    let names = controller.state_names();
    let learned: Vec<usize> = (0..names.len()).filter(|&i| is_learned(names[i])).collect();
    let n_weight_norms = controller.weight_norm_names().len();
    if learned.is_empty() && n_weight_norms == 0 {
        return Err(format!(
            "{}: the controller reports no learned quantity (state values {names:?})",
            law.scenario
        ));
    }
    let mut probed = Probed {
        inner: controller.as_mut(),
        learned,
        n_weight_norms,
        values: vec![0.0; names.len()],
        norms: vec![0.0; n_weight_norms],
        track: Track {
            steps_1x,
            half: steps / 2,
            steps,
            k: 0,
            initial: f64::NAN,
            at_1x: f64::NAN,
            mid: f64::NAN,
            last: f64::NAN,
            max_first: 0.0,
            max_second: 0.0,
        },
    };
    let started = std::time::Instant::now();
    let end = run_in_process(plant.as_mut(), &mut probed, s.run.period, steps, |_| {
        ControlFlow::Continue(())
    });
    let seconds = started.elapsed().as_secs_f64();
    let t = probed.track;
    Ok(SoakResult {
        law: *law,
        steps,
        initial: t.initial,
        at_1x: t.at_1x,
        mid: t.mid,
        last: t.last,
        max_first: t.max_first,
        max_second: t.max_second,
        ended: match end {
            LoopEnd::Completed => "completed".to_owned(),
            other => other.describe(),
        },
        seconds,
    })
}

/// The scenarios of `scenarios/` whose controller kind learns, by file stem.
pub fn learning_scenarios() -> Vec<String> {
    let mut out = Vec::new();
    let dir = crate::workspace_root().join("scenarios");
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    entries.sort();
    for p in entries {
        if let Ok(s) = Scenario::load(&p) {
            if LEARNING_KINDS.contains(&s.controller.kind()) {
                if let Some(stem) = p.file_stem().and_then(|x| x.to_str()) {
                    out.push(stem.to_owned());
                }
            }
        }
    }
    out
}

/// One markdown table row per result (header: [`TABLE_HEADER`]).
pub fn table_row(r: &SoakResult) -> String {
    let (term, class) = match r.law.expect {
        Expect::Bounded(t) => (t, "bounded"),
        Expect::MayDrift(t) => (t, "may drift"),
        Expect::Diverges(t) => (t, "loop unstable"),
    };
    let name = if r.law.variant.is_empty() {
        r.law.scenario.to_owned()
    } else {
        format!("{} ({})", r.law.scenario, r.law.variant)
    };
    let measured = if r.ended != "completed" {
        format!("**{}**", r.ended)
    } else if r.bounded() {
        "bounded".to_owned()
    } else {
        "**drifting**".to_owned()
    };
    let n = |x: f64| {
        if x.is_finite() {
            format!("{x:.4}")
        } else {
            "—".to_owned()
        }
    };
    format!(
        "| {name} | {term} | {class} | {} | {} | {} | {} | {} | {} | {} | {} | {measured} | {:.1} |",
        r.steps,
        n(r.initial),
        n(r.at_1x),
        n(r.mid),
        n(r.last),
        n(r.max_first),
        n(r.max_second),
        n(r.growth()),
        r.seconds
    )
}

/// The header of [`table_row`]'s table.
pub const TABLE_HEADER: &str = "| law (scenario) | robustifying term | book | steps | ‖Θ‖ k = 0 | at 1× | mid | last | max 1st half | max 2nd half | growth | measured | s |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|";
