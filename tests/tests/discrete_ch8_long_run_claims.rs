//! Chapter 8 over 10⁵ steps (docs/book/ch8.md, "Long runs"): with the default u_r reading ĝ
//! drifts far above g ∈ [1, 2]; with the ĝ ceiling `switching.g_high = 4` it stays in
//! [g_low, 4], ‖Ŵ_g‖ settles and the tracking does not degrade, in Tables 8.3.1 and 8.3.2 and,
//! with fixed inner layers, in 8.4.1 (whose tracking over long runs is lost to its inner layers'
//! drift, ceiling or not). In process, about a second in all.

use shared_types::config::RobustControlKind;
use tests::ch8_long_run::{long_run, LongRun, Variant};

const STEPS: u64 = 100_000;

fn run(table: &str, g_high: Option<f64>, inner_rate: Option<f64>) -> LongRun {
    let r = long_run(
        table,
        Variant {
            robust: RobustControlKind::CeGLow,
            g_high,
            inner_rate,
        },
        STEPS,
    )
    .unwrap();
    assert_eq!(r.ended, "completed", "{r:?}");
    eprintln!("{}", tests::ch8_long_run::table_row(&r));
    r
}

/// ĝ on [0.525, g_high] at every sample (and on the ceiling at some), ‖Ŵ_g‖ of the last quarter
/// within 1.3× the first's, the tracking (rms ‖r‖) of the last quarter no worse than the
/// first's, and a late rms error of at most `rms`.
fn assert_bounded_and_tracking(r: &LongRun, g_high: f64, rms: f64) {
    let top = r
        .g_hat_max
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(top <= g_high * (1.0 + 1e-12), "ĝ above the ceiling: {r:?}");
    assert!(
        r.g_hat_min_late >= 0.525 - 1e-12,
        "ĝ below the floor: {r:?}"
    );
    assert!(r.at_ceiling > 0.0, "the ceiling never acted: {r:?}");
    assert!(r.w_g[3] <= 1.3 * r.w_g[0], "‖Ŵ_g‖ grows: {r:?}");
    assert!(r.r_rms[3] <= r.r_rms[0], "the tracking degrades: {r:?}");
    assert!(
        r.rms_late <= rms,
        "late rms error {} > {rms}: {r:?}",
        r.rms_late
    );
}

#[test]
fn g_hat_drifts_over_long_runs_and_the_ceiling_keeps_it_bounded_with_good_tracking() {
    // Table 8.3.1: without the ceiling ĝ ends far above any g of the plant (g <= 2).
    let free = run("ex8_3_1_one_layer_pe", None, None);
    assert!(free.g_hat_max[3] > 10.0, "{free:?}");
    let capped = run("ex8_3_1_one_layer_pe", Some(4.0), None);
    assert_bounded_and_tracking(&capped, 4.0, 0.06);
    assert!(capped.rms_late <= free.rms_late, "{capped:?} {free:?}");

    // Table 8.3.2: the leakage alone lets ĝ reach 64 and ‖Ŵ_g‖ grow 3.5x over 10⁵ steps.
    let free = run("ex8_3_2_one_layer", None, None);
    assert!(
        free.g_hat_max[3] > 30.0 && free.w_g[3] > 3.0 * free.w_g[0],
        "{free:?}"
    );
    let capped = run("ex8_3_2_one_layer", Some(4.0), None);
    assert_bounded_and_tracking(&capped, 4.0, 0.07);

    // Table 8.4.1: the ceiling bounds ĝ (which reaches 400 without it), but the tracking over a
    // long run is lost to the inner layers at their rate 1e-4, ceiling or not; with inner
    // layers fixed (1e-6) it stays good.
    let free = run("ex8_4_1_multilayer_pe", None, None);
    assert!(free.g_hat_max[3] > 100.0, "{free:?}");
    let capped = run("ex8_4_1_multilayer_pe", Some(4.0), None);
    assert!(capped.rms_late > 0.3, "{capped:?}");
    let fixed_inner = run("ex8_4_1_multilayer_pe", Some(4.0), Some(1e-6));
    assert_bounded_and_tracking(&fixed_inner, 4.0, 0.07);
}

#[test]
fn a_ceiling_below_the_floor_or_g_init_or_not_finite_is_refused_naming_the_key() {
    let text = std::fs::read_to_string(tests::scenario_path("ex8_3_1_one_layer_pe")).unwrap();
    assert!(text.contains("g_init = 1.5"));
    for (value, says) in [
        ("0.5", "must be > the floor 0.525 and g_init 1.5"),
        ("1.5", "must be > the floor 0.525 and g_init 1.5"),
        ("nan", "g_high"),
    ] {
        let bad = text.replacen(
            "g_init = 1.5",
            &format!("g_init = 1.5\ng_high = {value}"),
            1,
        );
        let err =
            shared_types::Scenario::from_toml_str(&bad, std::path::Path::new("bad.toml"), "bad")
                .expect_err(value)
                .to_string();
        assert!(
            err.contains("bad.toml")
                && err.contains("controller.switching.g_high")
                && err.contains(says),
            "{value}: {err}"
        );
    }
    let good = text.replacen("g_init = 1.5", "g_init = 1.5\ng_high = 4", 1);
    assert!(
        shared_types::Scenario::from_toml_str(&good, std::path::Path::new("ok.toml"), "ok").is_ok()
    );
}
