//! Chapter 8's long runs: ĝ and the tracking of Tables 8.3.1–8.4.2 over many steps, in
//! process and without outputs, under the u_r readings and the ĝ guards (docs/book/ch8.md,
//! "Long runs"). Used by the `ch8-long-run` binary (10⁶ steps, the docs' table) and by the
//! claim test that pins the bounded case over 10⁵ steps.

use plant_service::process::simulate::simulate_observed;
use shared_types::config::{ControllerConfig, RobustControlKind, SwitchingConfig};
use shared_types::Scenario;
use std::ops::ControlFlow;

/// The four chapter 8 tables' scenarios.
pub const TABLES: &[&str] = &[
    "ex8_3_1_one_layer_pe",
    "ex8_3_2_one_layer",
    "ex8_4_1_multilayer_pe",
    "ex8_4_2_multilayer",
];

/// A reading of u_r, an optional ceiling g_high and, for the multilayer tables, an optional
/// fixed rate of both nets' inner layers (None: the scenario's, 1e-4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    pub robust: RobustControlKind,
    pub g_high: Option<f64>,
    pub inner_rate: Option<f64>,
}

impl Variant {
    /// The label in the table, e.g. `ce_floored, g_high = 2.5`.
    pub fn label(&self) -> String {
        let robust = match self.robust {
            RobustControlKind::CeGLow => "ce_g_low",
            RobustControlKind::CeFloored => "ce_floored",
            RobustControlKind::Sign => "sign",
        };
        let mut label = robust.to_owned();
        if let Some(h) = self.g_high {
            label += &format!(", g_high = {h}");
        }
        if let Some(a) = self.inner_rate {
            label += &format!(", inner rates {a:e}");
        }
        label
    }
}

/// The switching table of a chapter 8 scenario.
pub fn switching(s: &mut Scenario) -> Option<&mut SwitchingConfig> {
    match &mut s.controller {
        ControllerConfig::DiscreteFbOneLayer(c) | ControllerConfig::DiscreteFbOneLayerPe(c) => {
            Some(&mut c.switching)
        }
        ControllerConfig::DiscreteFbMultilayer(c) | ControllerConfig::DiscreteFbMultilayerPe(c) => {
            Some(&mut c.switching)
        }
        _ => None,
    }
}

/// What a long run shows.
#[derive(Debug, Clone)]
pub struct LongRun {
    pub scenario: String,
    pub variant: Variant,
    pub steps: u64,
    /// The largest ĝ(x(k)) of each quarter of the run.
    pub g_hat_max: [f64; 4],
    /// The smallest ĝ(x(k)) after the first quarter.
    pub g_hat_min_late: f64,
    /// ‖Ŵ_g‖ at the end of each quarter.
    pub w_g: [f64; 4],
    /// ‖Ŵ_f‖ at the end.
    pub w_f: f64,
    /// rms ‖r‖ of each quarter (the tracking over time).
    pub r_rms: [f64; 4],
    /// Fraction of the samples with ĝ on the ceiling (0 without one).
    pub at_ceiling: f64,
    /// rms and max |e| over the second half (summary.json's `*_late`).
    pub rms_late: f64,
    pub max_late: f64,
    pub ended: String,
}

impl LongRun {
    /// The run completed and ĝ's largest value in the last quarter is at most 1.1× that of
    /// the first quarter (an ĝ that drifts keeps setting new maxima; soak.rs's criterion).
    pub fn g_hat_bounded(&self) -> bool {
        self.ended == "completed" && self.g_hat_max[3] <= 1.1 * self.g_hat_max[0]
    }
}

/// Runs `scenario` (a file stem of `scenarios/`) for `steps` steps under `variant`.
pub fn long_run(scenario: &str, variant: Variant, steps: u64) -> Result<LongRun, String> {
    let mut s = Scenario::load(crate::scenario_path(scenario)).map_err(|e| e.to_string())?;
    let sw = switching(&mut s).ok_or_else(|| format!("{scenario}: not a chapter 8 table"))?;
    sw.robust = variant.robust;
    sw.g_high = variant.g_high;
    if let Some(a) = variant.inner_rate {
        use shared_types::config::RateConfig;
        match &mut s.controller {
            ControllerConfig::DiscreteFbMultilayer(c)
            | ControllerConfig::DiscreteFbMultilayerPe(c) => {
                for r in c.rates_f[..2].iter_mut().chain(c.rates_g[..2].iter_mut()) {
                    *r = RateConfig::Fixed { alpha: a };
                }
            }
            _ => {
                return Err(format!(
                    "{scenario}: inner rates are the multilayer tables'"
                ))
            }
        }
    }
    s.run.duration = steps as f64 * s.run.period;
    s.validate(&crate::scenario_path(scenario))
        .map_err(|e| e.to_string())?;
    let names = plant_service::from_scenario::build_controller(&s)
        .map_err(|e| e.to_string())?
        .state_names();
    let at = |n: &str| {
        names
            .iter()
            .position(|x| *x == n)
            .ok_or_else(|| format!("{scenario}: no {n} among {names:?}"))
    };
    let (ig, iwg, iwf) = (at("g_hat")?, at("W_g_norm")?, at("W_f_norm")?);
    let quarter = (steps / 4).max(1);
    let mut g_max = [f64::NEG_INFINITY; 4];
    let mut w_g = [0.0; 4];
    let mut g_min_late = f64::INFINITY;
    let mut w_f = 0.0;
    let mut r_sq = [0.0; 4];
    let mut n_q = [0u64; 4];
    let mut on_ceiling = 0u64;
    let run = simulate_observed(
        &s,
        None,
        |_| {},
        |v| {
            let q = ((v.k / quarter) as usize).min(3);
            let g = v.controller_state[ig];
            g_max[q] = g_max[q].max(g);
            if q > 0 {
                g_min_late = g_min_late.min(g);
            }
            w_g[q] = v.controller_state[iwg];
            w_f = v.controller_state[iwf];
            r_sq[q] += v.r_norm * v.r_norm;
            n_q[q] += 1;
            on_ceiling += u64::from(variant.g_high.is_some_and(|h| g >= h * (1.0 - 1e-12)));
            ControlFlow::Continue(())
        },
    )
    .map_err(|e| e.to_string())?;
    Ok(LongRun {
        scenario: scenario.to_owned(),
        variant,
        steps,
        g_hat_max: g_max,
        g_hat_min_late: g_min_late,
        w_g,
        w_f,
        r_rms: std::array::from_fn(|q| (r_sq[q] / n_q[q].max(1) as f64).sqrt()),
        at_ceiling: on_ceiling as f64 / (steps + 1) as f64,
        rms_late: run.summary.rms_error_late[0],
        max_late: run.summary.max_abs_error_late[0],
        ended: run.summary.ended,
    })
}

/// The markdown header of [`table_row`].
pub const TABLE_HEADER: &str = "| table | variant | ĝ max per quarter | ĝ min (k > N/4) | on the ceiling | ‖Ŵ_g‖ per quarter | ‖Ŵ_f‖ end | rms ‖r‖ per quarter | late rms / max \\|e\\| | ĝ bounded |\n|---|---|---|---|---|---|---|---|---|---|";

/// One row of the docs' table.
pub fn table_row(r: &LongRun) -> String {
    let list = |v: &[f64; 4], digits: usize| {
        v.iter()
            .map(|x| format!("{x:.digits$}"))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    format!(
        "| {} | {} | {} | {:.3} | {:.1} % | {} | {:.2} | {} | {:.3} / {:.3} | {} |",
        r.scenario,
        r.variant.label(),
        list(&r.g_hat_max, 2),
        r.g_hat_min_late,
        100.0 * r.at_ceiling,
        list(&r.w_g, 2),
        r.w_f,
        list(&r.r_rms, 3),
        r.rms_late,
        r.max_late,
        if r.ended != "completed" {
            r.ended.as_str()
        } else if r.g_hat_bounded() {
            "yes"
        } else {
            "**drifts**"
        }
    )
}
