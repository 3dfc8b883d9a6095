//! `[plant] kind = "urdf"`: the book's arm read from robots/two_link.urdf reproduces the
//! closed-form plant's Ex 4.3.1 trajectory (the shipped ex4_3_1_two_layer_nn_urdf, through the
//! n-joint law family), and unusable URDF plants are refused naming why.

use plant_service::closed_loop::{run_in_process, LoopEnd};
use plant_service::from_scenario::{build_controller, build_plant};
use shared_types::ConfigError;
use shared_types::Scenario;
use std::ops::ControlFlow;
use std::path::PathBuf;

/// Ex 4.3.1's scenario text with its `[plant]` table replaced by `plant`.
fn ex4_3_1_with(plant: &str) -> String {
    let text = std::fs::read_to_string(tests::scenario_path("ex4_3_1_two_layer_nn")).unwrap();
    let start = text.find("[plant]").unwrap();
    let end = text.find("[reference]").unwrap();
    format!("{}{plant}\n\n{}", &text[..start], &text[end..])
}

/// A scenario as if its file lay in scenarios/ (so `file` resolves against that folder).
fn scenario(text: &str) -> Result<Scenario, ConfigError> {
    let file: PathBuf = tests::workspace_root()
        .join("scenarios")
        .join("urdf_check.toml");
    Scenario::from_toml_str(text, &file, "urdf_check")
}

const TWO_LINK: &str = r#"[plant]
kind = "urdf"
file = "../robots/two_link.urdf"
gravity = [0.0, -9.8, 0.0]
q0 = [0.0, 0.0]
dq0 = [0.0, 0.0]"#;

/// Every sample's state x_k of a run.
fn trajectory(s: &Scenario) -> Vec<[f64; 4]> {
    let mut plant = build_plant(s);
    let mut ctrl = build_controller(s).unwrap();
    let mut xs = Vec::new();
    let end = run_in_process(
        plant.as_mut(),
        ctrl.as_mut(),
        s.run.period,
        s.steps(),
        |v| {
            xs.push([v.x[0], v.x[1], v.x[2], v.x[3]]);
            ControlFlow::Continue(())
        },
    );
    assert_eq!(end, LoopEnd::Completed);
    xs
}

#[test]
fn two_link_urdf_reproduces_the_closed_form_ex4_3_1_trajectory() {
    let closed = tests::load_scenario("ex4_3_1_two_layer_nn");
    let urdf = tests::load_scenario("ex4_3_1_two_layer_nn_urdf");
    assert_eq!(build_plant(&urdf).kind(), "urdf");
    // The same run but the plant: the shipped file is Ex 4.3.1 with its [plant] replaced.
    assert_eq!(
        (&urdf.run, &urdf.reference, &urdf.controller),
        (&closed.run, &closed.reference, &closed.controller)
    );
    let same = scenario(&ex4_3_1_with(TWO_LINK)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(same.plant, urdf.plant);
    let (a, b) = (trajectory(&closed), trajectory(&urdf));
    assert_eq!(a.len(), 10_001);
    assert_eq!(a.len(), b.len());
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for (xa, xb) in a.iter().zip(&b) {
        for i in 0..4 {
            worst = worst.max((xa[i] - xb[i]).abs());
            scale = scale.max(xa[i].abs());
        }
    }
    println!("Ex 4.3.1, URDF vs closed form: max |Δx| = {worst:e} (max |x| = {scale})");
    assert!(worst <= 1e-9 * scale, "max |Δx| = {worst:e}");
}

fn refusal(plant: &str) -> String {
    scenario(&ex4_3_1_with(plant)).unwrap_err().to_string()
}

#[test]
fn initial_states_of_another_length_than_the_joints_are_refused_naming_file_key_and_value() {
    let three = TWO_LINK.replace("two_link.urdf", "planar3.urdf");
    let m = refusal(&three);
    assert!(m.contains("`plant.q0`") && m.contains("[0.0, 0.0]"), "{m}");
    assert!(
        m.contains("needs exactly 3 values, one per moving joint of")
            && m.contains("planar3.urdf (joint1, joint2, joint3)"),
        "{m}"
    );
    let m = refusal(&three.replacen("q0 = [0.0, 0.0]", "q0 = [0.0, 0.0, 0.0]", 1));
    assert!(m.contains("`plant.dq0`"), "{m}");
    let m = refusal(&format!(
        "{}
armature = [0.1, -0.2]",
        TWO_LINK
    ));
    assert!(m.contains("plant.armature[1]") && m.contains("-0.2"), "{m}");
    // Without q0/dq0 the arm starts at rest at q = 0, whatever its joint count.
    let rest = three.replace("q0 = [0.0, 0.0]\ndq0 = [0.0, 0.0]", "");
    let s = scenario(&ex4_3_1_with(&rest).replace(
        "amplitude = [1.0, 1.0]\nomega = [1.0, 1.0]\nphase = [0.0, 1.5707963267948966]",
        "amplitude = [1.0, 1.0, 0.5]\nomega = [1.0, 1.0, 2.0]\nphase = [0.0, 1.5707963267948966, 0.0]",
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(build_plant(&s).state(), &[0.0; 6]);
}

#[test]
fn a_missing_or_bad_urdf_is_refused_naming_it() {
    let m = refusal(&TWO_LINK.replace("two_link.urdf", "no_such.urdf"));
    assert!(m.contains("no_such.urdf: cannot read the file"), "{m}");
    let dir = std::env::temp_dir().join(format!("urdf_plant_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("nan.urdf");
    let text =
        std::fs::read_to_string(tests::workspace_root().join("robots/two_link.urdf")).unwrap();
    std::fs::write(
        &bad,
        text.replacen("<mass value=\"2.3\"/>", "<mass value=\"nan\"/>", 1),
    )
    .unwrap();
    let m = refusal(&TWO_LINK.replace("../robots/two_link.urdf", bad.to_str().unwrap()));
    assert!(
        m.contains(&format!(
            "{}: <link name=\"link2\"> <inertial> <mass>",
            bad.display()
        )),
        "{m}"
    );
    assert!(m.contains("`value` = \"nan\""), "{m}");
    std::fs::remove_dir_all(&dir).unwrap();
    let m = refusal(&TWO_LINK.replace("[0.0, -9.8, 0.0]", "[0.0, nan, 0.0]"));
    assert!(m.contains("plant.gravity"), "{m}");
}

#[test]
fn a_model_based_law_believes_the_plant_arm_unless_told_and_two_link_only_laws_say_so() {
    let text = ex4_3_1_with(TWO_LINK);
    let start = text.find("[controller]").unwrap();
    let ct = format!(
        "{}[controller]\nkind = \"pd_computed_torque\"\nkp = 100.0\nkv = 20.0\n",
        &text[..start]
    );
    // No model named: the plant's own arm (as the closed-form arm's laws default to the plant).
    let s = scenario(&ct).unwrap_or_else(|e| panic!("{e}"));
    assert!(build_controller(&s).is_ok());
    let with_model = format!("{ct}model = {{ m1 = 0.8, m2 = 2.3, a1 = 1.0, a2 = 1.0, g = 9.8 }}\n");
    let s = scenario(&with_model).unwrap_or_else(|e| panic!("{e}"));
    assert!(build_controller(&s).is_ok());
    let both = format!("{with_model}urdf_model = {{ mass_scale = 1.2 }}\n");
    let m = scenario(&both).unwrap_err().to_string();
    assert!(
        m.contains("controller.urdf_model") && m.contains("controller.model"),
        "{m}"
    );
    let m = scenario(&format!("{ct}urdf_model = {{ mass_scale = -1.0 }}\n"))
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("controller.urdf_model.mass_scale") && m.contains("-1"),
        "{m}"
    );
    let m = scenario(&format!(
        "{ct}urdf_model = {{ file = \"../robots/planar3.urdf\" }}\n"
    ))
    .unwrap_err()
    .to_string();
    assert!(
        m.contains("controller.urdf_model.file") && m.contains("has 3 moving joints"),
        "{m}"
    );
    // The adaptive law (Ex 3.4.1) is the closed-form arm's regression: it must name that arm.
    let adaptive = format!(
        "{}[controller]\nkind = \"adaptive\"\nkv = 20.0\nlambda = 5.0\ngamma = 10.0\n",
        &text[..start]
    );
    let s = scenario(&adaptive).unwrap_or_else(|e| panic!("{e}"));
    let e = build_controller(&s).err().expect("refused").to_string();
    assert!(
        e.contains("adaptive") && e.contains("controller.model"),
        "{e}"
    );
}

#[test]
fn effort_clips_are_counted_in_the_summary() {
    use plant_service::process::simulate::simulate;
    let mut s = scenario(&ex4_3_1_with(TWO_LINK)).unwrap();
    s.run.duration = 1.0;
    let free = simulate(&s, None, |_| {}).unwrap();
    assert_eq!(free.extra["effort_clips"], 0.0);
    // The same arm with 5 N·m actuators: Ex 4.3.1 asks for more, so the plant clips.
    let dir = std::env::temp_dir().join(format!("urdf_clips_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        std::fs::read_to_string(tests::workspace_root().join("robots/two_link.urdf")).unwrap();
    let limited = dir.join("two_link_5nm.urdf");
    std::fs::write(
        &limited,
        text.replace(
            "<axis xyz=\"0 0 1\"/>",
            "<axis xyz=\"0 0 1\"/><limit effort=\"5\"/>",
        ),
    )
    .unwrap();
    let mut s = scenario(&ex4_3_1_with(
        &TWO_LINK.replace("../robots/two_link.urdf", limited.to_str().unwrap()),
    ))
    .unwrap();
    s.run.duration = 1.0;
    let clipped = simulate(&s, None, |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let clips = clipped.extra["effort_clips"].as_f64().unwrap();
    assert!(
        free.max_abs_torque.iter().any(|t| *t > 5.0),
        "{:?}",
        free.max_abs_torque
    );
    assert!(clips > 0.0 && clips <= 2.0 * 1000.0, "{clips}");
    assert_ne!(clipped.trajectory_digest, free.trajectory_digest);
}
