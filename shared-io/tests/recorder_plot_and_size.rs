//! The recorder never hides a NaN in a statistic, decimates the CSV without changing the digest,
//! the plot survives any data range, and the output size guard refuses what it should
//! (issue 11, items 4, 5 and 6).

use shared_io::plot::{axis_range, draw_tracking, TrackingFigure, AXIS_LIMIT};
use shared_io::recorder::{
    available_bytes, check_output_size, estimate_csv_bytes, Layout, OutputSizeError, PlotBuffer,
    PlotPoint, Recorder, RunInfo, SampleView,
};
use shared_types::config::ReferenceConfig;
use shared_types::reference::Reference;
use std::path::{Path, PathBuf};

const LAYOUT: Layout = Layout {
    state_names: &["q1", "q2", "dq1", "dq2"],
    output_names: &["q1", "q2"],
    input_names: &["tau1", "tau2"],
    controller_state_names: &["W_norm"],
};

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nncontrol-io-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn recorder(steps: u64, csv: Option<&Path>) -> Recorder {
    recorder_with(steps, csv, None)
}

fn recorder_with(steps: u64, csv: Option<&Path>, plot: Option<PlotBuffer>) -> Recorder {
    let info = RunInfo {
        scenario: "t".into(),
        plant: "two_link_arm".into(),
        controller: "no_nn".into(),
        transport: "in-process".into(),
        period_s: 0.01,
        duration_s: steps as f64 * 0.01,
    };
    let reference = Reference::from_config(&ReferenceConfig::Constant {
        value: vec![0.0, 0.0],
    });
    match plot {
        None => Recorder::new(info, LAYOUT, reference, steps, csv).unwrap(),
        Some(p) => Recorder::made_in_run(info, LAYOUT, reference, steps, csv, p).unwrap(),
    }
}

fn sample(rec: &mut Recorder, k: u64, q1: f64) {
    let x = [q1, -0.5 * k as f64, 0.0, 0.0];
    let u = [k as f64, 1.0];
    rec.record(&SampleView {
        k,
        t: k as f64 * 0.01,
        x: &x,
        u: &u,
        r_norm: 1.0,
        controller_state: &[2.0],
    });
}

/// The controller makes the figure's buffer before the run for the length it expects; the
/// plant's first state may announce another. Either way the figure is the one `Recorder::new`
/// keeps, and recording never moves the buffer (no allocation while the run goes on).
#[test]
fn a_figure_buffer_made_beforehand_is_used_or_replaced_never_grown() {
    for (expected, steps) in [(50_000, 50_000), (100_000, 10), (100, 50_000), (0, 30_001)] {
        let mut plain = recorder(steps, None);
        let mut prepared = recorder_with(steps, None, Some(PlotBuffer::for_steps(expected)));
        let start = prepared.plot_points().as_ptr();
        for k in 0..=steps {
            let q1 = (k as f64 * 1e-3).sin();
            sample(&mut plain, k, q1);
            sample(&mut prepared, k, q1);
            if k == 0 {
                assert_eq!(prepared.plot_points().as_ptr(), start);
            }
        }
        assert_eq!(
            prepared.plot_points().as_ptr(),
            start,
            "{expected} → {steps}: moved"
        );
        assert!(!prepared.plot_points().is_empty());
        // Debug writes every field, each number with the digits that read back to it
        assert_eq!(
            format!("{:?}", prepared.plot_points()),
            format!("{:?}", plain.plot_points()),
            "{expected} → {steps}"
        );
    }
}

/// A recorder made once the run has started (the controller's) moves an earlier run's
/// trajectory.csv aside instead of truncating it (freeing its blocks is the slow part) and
/// removes it after the run, finished or dropped, with any such file a killed run left; one
/// made before the run (`Recorder::new`) truncates in place; a symbolic link stays a link.
#[test]
fn an_earlier_runs_trajectory_is_moved_aside_and_removed_after_the_run() {
    use std::os::unix::fs::MetadataExt;
    let dir = temp("replace");
    let csv = dir.join("trajectory.csv");
    let aside = dir.join(format!(".trajectory.csv.previous-{}", std::process::id()));
    let killed = dir.join(".trajectory.csv.previous-999999999");
    let listing = || {
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with(".summary.json.tmp-"))
            .collect();
        names.sort();
        names
    };
    let in_run = |steps| recorder_with(steps, Some(&csv), Some(PlotBuffer::for_steps(steps)));
    let ino = |p: &Path| std::fs::symlink_metadata(p).unwrap().ino();
    for finish in [true, false] {
        std::fs::write(&csv, "an earlier run's rows\n".repeat(1000)).unwrap();
        // what a killed run left: removed after this run, not renamed over now
        std::fs::write(&killed, "a killed run's moved file").unwrap();
        let (earlier, left) = (ino(&csv), ino(&killed));
        let mut rec = in_run(3);
        assert_ne!(ino(&csv), earlier, "a new file");
        assert_eq!(ino(&aside), earlier, "the earlier one aside");
        assert_eq!(
            ino(&killed),
            left,
            "a killed run's file stays until the end"
        );
        for k in 0..=3 {
            sample(&mut rec, k, 0.1);
        }
        if finish {
            rec.finish("completed", Default::default()).unwrap();
        } else {
            drop(rec);
        }
        assert_eq!(listing(), ["trajectory.csv"], "finish: {finish}");
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(
            text.starts_with("t,") && text.lines().count() == 5,
            "{text}"
        );
    }
    // no earlier file: nothing to move
    std::fs::remove_file(&csv).unwrap();
    drop(in_run(3));
    assert_eq!(listing(), ["trajectory.csv"]);
    // made before the run: the same file, truncated
    let before = ino(&csv);
    drop(recorder(3, Some(&csv)));
    assert_eq!(ino(&csv), before);
    assert_eq!(listing(), ["trajectory.csv"]);
    // a symbolic link is written through (its target truncated), not moved
    let target = dir.join("elsewhere.csv");
    std::fs::remove_file(&csv).unwrap();
    std::fs::write(&target, "old\n").unwrap();
    std::os::unix::fs::symlink(&target, &csv).unwrap();
    let mut rec = in_run(3);
    sample(&mut rec, 0, 0.1);
    rec.finish("completed", Default::default()).unwrap();
    assert!(std::fs::symlink_metadata(&csv)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&target).unwrap().starts_with("t,"));
    assert_eq!(listing(), ["elsewhere.csv", "trajectory.csv"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_nan_sample_is_counted_and_poisons_the_maxima_instead_of_vanishing() {
    let mut rec = recorder(9, None);
    for k in 0..10 {
        sample(&mut rec, k, if k == 7 { f64::NAN } else { 0.1 });
    }
    let s = rec.finish("completed", Default::default()).unwrap();
    assert_eq!(s.non_finite_samples, 1);
    // f64::max would have dropped the NaN and reported 0.1 as if tracking were fine.
    assert!(
        s.max_abs_error_late[0].is_nan(),
        "{:?}",
        s.max_abs_error_late
    );
    assert!(s.rms_error[0].is_nan());
    assert!(s.max_abs_error_late[1].is_finite());
    let json = serde_json::to_value(&s).unwrap();
    assert!(json["max_abs_error_late"][0].is_null());
    assert_eq!(json["non_finite_samples"], 1);
}

#[test]
fn a_decimated_csv_keeps_the_digest_and_statistics_of_every_sample() {
    let dir = temp("decimate");
    let (full, every) = (dir.join("full.csv"), dir.join("every.csv"));
    let mut a = recorder(100, Some(&full));
    let mut b = recorder(100, Some(&every)).with_csv_every(7);
    for k in 0..=100 {
        sample(&mut a, k, 0.01 * k as f64);
        sample(&mut b, k, 0.01 * k as f64);
    }
    let (sa, sb) = (
        a.finish("completed", Default::default()).unwrap(),
        b.finish("completed", Default::default()).unwrap(),
    );
    assert_eq!(sa.trajectory_digest, sb.trajectory_digest);
    assert_eq!(sa.rms_error, sb.rms_error);
    assert_eq!(sa.max_abs_torque, sb.max_abs_torque);
    assert_eq!((sa.csv_every, sb.csv_every), (1, 7));
    let rows = |p: &Path| {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().to_owned())
            .collect::<Vec<_>>()
    };
    let (ra, rb) = (rows(&full), rows(&every));
    assert_eq!(ra.len(), 101);
    // k = 0, 7, …, 98, and the last sample k = 100.
    let expected: Vec<String> = (0..=100u64)
        .filter(|k| k % 7 == 0 || *k == 100)
        .map(|k| ra[k as usize].clone())
        .collect();
    assert_eq!(rb, expected);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn axis_ranges_are_finite_ordered_and_wide_enough() {
    let cases = [
        (-1e308, 1e308),
        (f64::MAX, f64::MAX),
        (1e308, 1e308),
        (0.0, 0.0),
        (1e10, 1e10),
        (f64::NAN, 1.0),
        (f64::NEG_INFINITY, f64::INFINITY),
        (5.0, -5.0),
        (-1.0, 2.0),
    ];
    for (lo, hi) in cases {
        for pad in [0.0, 0.05] {
            let (a, b) = axis_range(lo, hi, pad);
            assert!(a.is_finite() && b.is_finite(), "{lo}..{hi} gave {a}..{b}");
            assert!(a < b, "{lo}..{hi} gave {a}..{b}");
            assert!(a.abs() <= 2.0 * AXIS_LIMIT && b.abs() <= 2.0 * AXIS_LIMIT);
            assert!(b - a >= 1e-9 * a.abs().max(b.abs()), "{lo}..{hi}: {a}..{b}");
        }
    }
    assert_eq!(axis_range(-1.0, 2.0, 0.0), (-1.0, 2.0));
    // A constant signal gets an axis its ticks can tell apart.
    assert_eq!(axis_range(0.0, 0.0, 0.05), (-1.0, 1.0));
    let (a, b) = axis_range(300.0, 300.0, 0.05);
    assert!(
        (a - 270.0).abs() < 1e-9 && (b - 330.0).abs() < 1e-9,
        "{a}..{b}"
    );
}

/// `reference.amplitude = 1e308` hung forever in plotters' key points; any data must plot.
#[test]
fn the_plot_draws_extreme_and_degenerate_data() {
    let dir = temp("plot");
    let point = |t: f64, v: f64| {
        let mut p = PlotPoint {
            t,
            y: [0.0; shared_types::sample::MAX_DIM],
            yd: [0.0; shared_types::sample::MAX_DIM],
            u: [0.0; shared_types::sample::MAX_DIM],
            r_norm: v,
            controller_state: [0.0; 4],
        };
        p.y[0] = v;
        p.yd[0] = -v;
        p.u[0] = v;
        p.controller_state[0] = v;
        p
    };
    let series: [Vec<PlotPoint>; 5] = [
        (0..50)
            .map(|k| point(k as f64 * 0.1, 1e308 * (k as f64).sin()))
            .collect(),
        (0..50).map(|k| point(k as f64 * 0.1, f64::MAX)).collect(),
        vec![point(0.0, 1.0)],
        (0..50)
            .map(|k| point(k as f64, 1e10 + k as f64 * 1e-7))
            .collect(),
        (0..50)
            .map(|k| point(k as f64, if k % 2 == 0 { f64::NAN } else { f64::INFINITY }))
            .collect(),
    ];
    for (i, pts) in series.iter().enumerate() {
        let png = dir.join(format!("p{i}.png"));
        draw_tracking(&png, "extreme", &LAYOUT, pts, TrackingFigure::default()).unwrap();
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_size_guard_refuses_large_runs_unless_allowed_and_always_beyond_free_space() {
    let dir = temp("size");
    // 1e9 samples of the arm's 13 columns: hundreds of GB.
    let huge = estimate_csv_bytes(13, 1_000_000_001, 1);
    assert!(huge > 100 << 30, "{huge}");
    // Decimation divides the estimate.
    assert!(estimate_csv_bytes(13, 1_000_000_001, 1000) < huge / 900);
    let limit = 1 << 30;
    match check_output_size(&dir, huge, 1_000_000_001, limit, false) {
        Err(e @ OutputSizeError::TooLarge { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("--record-every") && msg.contains("--allow-large-output"),
                "{msg}"
            );
        }
        other => panic!("expected TooLarge, got {other:?}"),
    }
    let free = available_bytes(&dir).unwrap();
    assert!(free > 0);
    // Allowed past the limit, but never past the free space.
    assert!(matches!(
        check_output_size(&dir, free.saturating_add(1 << 40), 1, limit, true),
        Err(OutputSizeError::NoSpace { .. })
    ));
    assert!(check_output_size(&dir, 1 << 20, 1000, limit, false).is_ok());
    // A directory that does not exist yet is measured on its nearest existing ancestor.
    assert!(available_bytes(&dir.join("not/yet/there")).unwrap() > 0);
    std::fs::remove_dir_all(&dir).ok();
}
