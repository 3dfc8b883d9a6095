//! The chapter 3–4 laws on serial arms of n joints read from URDF: the book's claim that the
//! two-layer NN (Table 4.3.2) tracks a real 6-joint arm far better than its PD loop alone,
//! without any model; the computed-torque law's dependence on the model it believes; the
//! per-joint figures; and the n-joint references and their errors.

use plant_service::process::simulate::{simulate, OutputPaths};
use shared_types::{ConfigError, Scenario};
use std::path::PathBuf;
use tests::load_scenario;

/// Runs `s` in-process with figures into a fresh folder; the summary and the folder.
fn run(s: &Scenario, tag: &str) -> (shared_io::recorder::Summary, PathBuf) {
    let dir = tests::temp_dir(&format!("njoint-{tag}"));
    let mut out = OutputPaths::new(&dir);
    out.record_every = 1000;
    let summary = simulate(s, Some(&out), |_| {}).unwrap_or_else(|e| panic!("{tag}: {e}"));
    assert_eq!(summary.ended, "completed", "{tag}");
    (summary, dir)
}

/// Width and height of a PNG (its IHDR chunk).
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[1..4], b"PNG");
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

/// The book's claim (§4.3, Ex 4.3.1) on a 6-joint industrial arm: with the same Kv and Λ, the
/// net's late max error is at least 3× below the PD loop's on every joint, and no model of the
/// arm is used (the NN law's table has none; its builder gets none).
#[test]
fn on_arm6_the_two_layer_nn_beats_its_pd_loop_3x_on_every_joint() {
    let nn = load_scenario("arm6_two_layer_nn");
    let pd = load_scenario("arm6_pd");
    assert!(nn.controller.urdf_model().is_none() && nn.controller.closed_form_model().is_none());
    match (&nn.controller, &pd.controller) {
        (
            shared_types::config::ControllerConfig::TwoLayerNn(a),
            shared_types::config::ControllerConfig::NoNn(b),
        ) => assert_eq!((a.kv, a.lambda), (b.kv, b.lambda)),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        (&nn.plant, &nn.reference, &nn.run),
        (&pd.plant, &pd.reference, &pd.run)
    );
    let (a, dir_a) = run(&nn, "arm6-nn");
    let (b, dir_b) = run(&pd, "arm6-pd");
    assert_eq!(a.outputs, ["q1", "q2", "q3", "q4", "q5", "q6"]);
    assert_eq!(a.max_abs_error_late.len(), 6);
    for j in 0..6 {
        let (e_nn, e_pd) = (a.max_abs_error_late[j], b.max_abs_error_late[j]);
        println!(
            "q{}: late max |e| NN {e_nn:.5}, PD {e_pd:.5} ({:.1}x)",
            j + 1,
            e_pd / e_nn
        );
        assert!(
            e_nn > 0.0 && 3.0 * e_nn <= e_pd,
            "joint {}: NN {e_nn}, PD {e_pd}",
            j + 1
        );
    }
    // The figures: tracking.png with a row of panels per joint (6 rows of 230 px + 2 panels).
    for (summary, dir) in [(&a, &dir_a), (&b, &dir_b)] {
        assert_eq!(
            summary.files["tracking.png"], "written",
            "{:?}",
            summary.files
        );
        let (w, h) = png_size(&dir.join("tracking.png"));
        assert!(w >= 1800 && h >= 6 * 230 + 300, "{w} x {h}");
    }
    std::fs::remove_dir_all(&dir_a).ok();
    std::fs::remove_dir_all(&dir_b).ok();
}

/// Ex 4.3.1's gains carry over to the planar three-link arm: 3× below PD on every joint.
#[test]
fn on_arm3_the_book_gains_beat_the_pd_loop_on_every_joint() {
    let nn = load_scenario("arm3_two_layer_nn");
    let mut pd = nn.clone();
    pd.controller =
        shared_types::config::ControllerConfig::NoNn(shared_types::config::NoNnConfig {
            kv: 20.0,
            lambda: 5.0,
        });
    let (a, dir_a) = run(&nn, "arm3-nn");
    let (b, dir_b) = run(&pd, "arm3-pd");
    for j in 0..3 {
        let (e_nn, e_pd) = (a.max_abs_error_late[j], b.max_abs_error_late[j]);
        assert!(3.0 * e_nn <= e_pd, "joint {}: NN {e_nn}, PD {e_pd}", j + 1);
    }
    std::fs::remove_dir_all(&dir_a).ok();
    std::fs::remove_dir_all(&dir_b).ok();
}

/// Computed torque (§3.3) believing the plant's own arm tracks better on the gravity-loaded
/// shoulder than believing every link 20 % heavier; the summary names the scenario's model.
#[test]
fn computed_torque_on_arm6_suffers_from_a_model_20_percent_off() {
    let wrong = load_scenario("arm6_computed_torque_wrong_model");
    let m = wrong
        .controller
        .urdf_model()
        .expect("a believed URDF model");
    assert_eq!(m.mass_scale, 1.2);
    let mut exact = wrong.clone();
    if let shared_types::config::ControllerConfig::PdComputedTorque(c) = &mut exact.controller {
        c.urdf_model = None;
    }
    let (a, dir_a) = run(&exact, "ct-exact");
    let (b, dir_b) = run(&wrong, "ct-wrong");
    let (e_exact, e_wrong) = (a.max_abs_error_late[1], b.max_abs_error_late[1]);
    assert!(
        2.0 * e_exact < e_wrong,
        "q2: exact {e_exact}, 20 % off {e_wrong}"
    );
    std::fs::remove_dir_all(&dir_a).ok();
    std::fs::remove_dir_all(&dir_b).ok();
}

/// arm6's scenario text with its `[reference]` table replaced.
fn arm6_with_reference(reference: &str) -> Result<Scenario, ConfigError> {
    let path = tests::scenario_path("arm6_pd");
    let text = std::fs::read_to_string(&path).unwrap();
    let (start, end) = (
        text.find("[reference]").unwrap(),
        text.find("[controller]").unwrap(),
    );
    let text = format!("{}{reference}\n\n{}", &text[..start], &text[end..]);
    Scenario::from_toml_str(&text, &path, "arm6_check")
}

#[test]
fn n_joint_references_of_the_wrong_length_or_not_finite_are_refused_naming_them() {
    let m = arm6_with_reference(
        "[reference]\nkind = \"sinusoid\"\namplitude = [0.1, 0.1]\nomega = [1.0, 1.0]",
    )
    .unwrap_err()
    .to_string();
    assert!(
        m.contains("arm6_pd.toml") && m.contains("`reference.amplitude`"),
        "{m}"
    );
    assert!(
        m.contains("[0.1, 0.1]") && m.contains("needs exactly 6 values"),
        "{m}"
    );
    let m = arm6_with_reference(
        "[reference]\nkind = \"constant\"\nvalue = [0.0, 0.0, nan, 0.0, 0.0, 0.0]",
    )
    .unwrap_err()
    .to_string();
    assert!(
        m.contains("`reference.value[2]`") && m.contains("NaN"),
        "{m}"
    );
    let m = arm6_with_reference(
        "[reference]\nkind = \"minimum_jerk\"\nstart = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nend = [0.1]\nduration = 2.0",
    )
    .unwrap_err()
    .to_string();
    assert!(
        m.contains("`reference.end`") && m.contains("needs exactly 6 values"),
        "{m}"
    );
}

/// The minimum-jerk move and the set-point on 6 joints. On arm6 without its friction (the URDF
/// with `<dynamics>` removed, written here) computed torque believing that arm makes the error
/// obey ë + Kv ė + Kp e = 0 from e(0) = 0 but for the sampling (τ held over the 1 ms period
/// while q̈_d moves, an O(h·q⃛_d/Kp) forcing of ~1e-6 rad): the move is tracked to 1e-5 rad
/// rms on every joint, and q̈_d is continuous
/// (zero at both ends of the move). (With the friction the sign of q̇ held over a period leaves
/// a stick-slip error of ~1e-2 rad at rest, which the comments of
/// arm6_computed_torque_wrong_model describe.)
#[test]
fn a_minimum_jerk_move_and_a_set_point_are_tracked_on_six_joints() {
    let start = [0.0, -0.5, 0.5, 0.6, 0.6, 0.6];
    let end = [0.3, -0.6, 0.8, 0.4, 0.5, -0.3];
    let dir = tests::temp_dir("minjerk-urdf");
    let urdf = std::fs::read_to_string(tests::workspace_root().join("robots/arm6.urdf")).unwrap();
    let mut frictionless = String::new();
    for line in urdf
        .lines()
        .filter(|l| !l.trim_start().starts_with("<dynamics"))
    {
        frictionless.push_str(line);
        frictionless.push('\n');
    }
    let file = dir.join("arm6_frictionless.urdf");
    std::fs::write(&file, frictionless).unwrap();
    let mj = arm6_with_reference(&format!(
        "[reference]\nkind = \"minimum_jerk\"\nstart = {start:?}\nend = {end:?}\nduration = 3.0\nstart_time = 0.5"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let r = shared_types::reference::Reference::from_config(&mj.reference);
    for j in 0..6 {
        for t in [0.5, 3.5] {
            assert!(r.value(j, 2, t).abs() < 1e-12, "q̈_d({t}) of joint {j}");
        }
        assert_eq!(r.value(j, 0, 0.0), start[j]);
        assert_eq!(r.value(j, 0, 10.0), end[j]);
    }
    let mut ct = mj.clone();
    let shared_types::config::PlantConfig::Urdf(plant) = &mut ct.plant else {
        panic!("a URDF plant")
    };
    plant.chain = Some(Box::new(
        shared_types::rigid_body::urdf::load_urdf(&file).unwrap(),
    ));
    plant.q0 = start.to_vec();
    plant.dq0 = vec![0.0; 6];
    ct.controller = shared_types::config::ControllerConfig::PdComputedTorque(
        shared_types::config::PdComputedTorqueConfig {
            kp: 100.0,
            kv: 20.0,
            model: None,
            urdf_model: None,
        },
    );
    ct.run.duration = 5.0;
    let (a, out) = run(&ct, "minjerk");
    for j in 0..6 {
        let e = a.rms_error[j];
        assert!(e < 1e-5, "joint {}: rms error {e:e}", j + 1);
    }
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_dir_all(&dir).ok();
    let set = arm6_with_reference(&format!(
        "[reference]\nkind = \"constant\"\nvalue = {end:?}"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let r = shared_types::reference::Reference::from_config(&set.reference);
    assert_eq!(r.len(), 6);
    assert_eq!(r.value(5, 0, 1.0), -0.3);
    assert_eq!(r.value(5, 1, 1.0), 0.0);
}
