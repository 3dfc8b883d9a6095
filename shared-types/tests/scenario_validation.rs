//! Bad scenario files are rejected with errors that name the file, the key and the value.

use shared_types::config::{ControllerConfig, TwoLayerTuning};
use shared_types::{ConfigError, Scenario};
use std::path::Path;

const GOOD: &str = r#"
[run]
period = 0.001
duration = 10.0

[plant]
kind = "two_link_arm"

[reference]
kind = "sinusoid"
amplitude = [1.0, 1.0]
omega = [1.0, 1.0]

[controller]
kind = "two_layer_nn"
kv = 20.0
lambda = 5.0
hidden = 10
f = 10.0
g = 10.0
kappa = 0.01
kz = 0.1
zb = 10.0
"#;

fn parse(text: &str) -> Result<Scenario, ConfigError> {
    Scenario::from_toml_str(text, Path::new("bad.toml"), "bad")
}

/// Replaces the first line starting with `key =` by `key = value`.
fn with(key: &str, value: &str) -> String {
    let mut done = false;
    GOOD.lines()
        .map(|l| {
            if !done && l.starts_with(&format!("{key} =")) {
                done = true;
                format!("{key} = {value}")
            } else {
                l.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn invalid(text: &str) -> (String, String, String) {
    match parse(text) {
        Err(ConfigError::InvalidValue {
            file, key, value, ..
        }) => {
            assert_eq!(file, Path::new("bad.toml"));
            (key, value, parse(text).unwrap_err().to_string())
        }
        other => panic!("expected InvalidValue, got {other:?}"),
    }
}

#[test]
fn good_file_parses_with_documented_defaults() {
    let s = parse(GOOD).unwrap();
    assert_eq!(s.name, "bad");
    assert_eq!(s.run.substeps, 1);
    assert_eq!(s.steps(), 10_000);
    match s.controller {
        ControllerConfig::TwoLayerNn(shared_types::config::TwoLayerNnConfig { tuning, .. }) => {
            assert_eq!(tuning, TwoLayerTuning::AugmentedBackprop)
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_positive_period_and_duration_are_rejected() {
    for (key, value) in [("period", "0.0"), ("period", "-0.001"), ("duration", "0.0")] {
        let (k, v, msg) = invalid(&with(key, value));
        assert_eq!(k, format!("run.{key}"));
        assert_eq!(v.parse::<f64>().unwrap(), value.parse::<f64>().unwrap());
        assert!(msg.contains("bad.toml") && msg.contains(&k), "{msg}");
    }
}

#[test]
fn negative_gains_are_rejected() {
    for key in ["kv", "lambda", "f", "g", "kappa", "kz", "zb"] {
        let (k, v, _) = invalid(&with(key, "-1.0"));
        assert_eq!(k, format!("controller.{key}"));
        assert_eq!(v, "-1");
    }
}

#[test]
fn zero_hidden_neurons_are_rejected() {
    let (k, v, msg) = invalid(&with("hidden", "0"));
    assert_eq!((k.as_str(), v.as_str()), ("controller.hidden", "0"));
    assert!(msg.contains("1..=64"), "{msg}");
    let (_, v, _) = invalid(&with("hidden", "65"));
    assert_eq!(v, "65");
}

#[test]
fn nan_and_infinity_are_rejected() {
    let (k, v, _) = invalid(&with("kv", "nan"));
    assert_eq!((k.as_str(), v.as_str()), ("controller.kv", "NaN"));
    let (k, v, _) = invalid(&with("duration", "inf"));
    assert_eq!((k.as_str(), v.as_str()), ("run.duration", "inf"));
    let (k, _, _) = invalid(&with("amplitude", "[1.0, nan]"));
    assert_eq!(k, "reference.amplitude[1]");
}

#[test]
fn unknown_keys_are_rejected_with_their_name() {
    let text = GOOD.replace("hidden = 10", "hidden = 10\nhiden_layers = 3");
    match parse(&text) {
        Err(ConfigError::Parse { file, message }) => {
            assert_eq!(file, Path::new("bad.toml"));
            assert!(message.contains("hiden_layers"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let text = GOOD.replace("period = 0.001", "period = 0.001\nperiods = 2");
    let msg = parse(&text).unwrap_err().to_string();
    assert!(msg.contains("periods") && msg.contains("bad.toml"), "{msg}");
}

#[test]
fn wrong_types_and_unknown_kinds_are_rejected() {
    let msg = parse(&with("kv", "\"fast\"")).unwrap_err().to_string();
    assert!(msg.contains("bad.toml"), "{msg}");
    let msg = parse(&GOOD.replace("two_layer_nn", "three_layer_nn"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("three_layer_nn"), "{msg}");
}

#[test]
fn reference_needs_one_channel_per_joint() {
    let (k, _, _) = invalid(&with("amplitude", "[1.0]"));
    assert_eq!(k, "reference.amplitude");
}

#[test]
fn augmented_tuning_needs_positive_kappa() {
    let (k, _, _) = invalid(&with("kappa", "0.0"));
    assert_eq!(k, "controller.kappa");
    let ideal = with("kappa", "0.0").replace(
        "kind = \"two_layer_nn\"",
        "kind = \"two_layer_nn\"\ntuning = \"ideal\"",
    );
    parse(&ideal).unwrap();
}

#[test]
fn missing_file_names_the_path() {
    let err = Scenario::load("/nonexistent/scenario.toml").unwrap_err();
    assert!(matches!(err, ConfigError::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/scenario.toml"));
}

/// The line of the first line of `text` that starts with `prefix` (1-based).
fn line_of(text: &str, prefix: &str) -> usize {
    text.lines().position(|l| l.starts_with(prefix)).unwrap() + 1
}

fn parse_message(text: &str) -> String {
    match parse(text) {
        Err(ConfigError::Parse { message, .. }) => message,
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn misspelt_controller_key_is_reported_at_its_own_line() {
    let text = format!("{GOOD}kapa = 0.01\n");
    let msg = parse_message(&text);
    let line = line_of(&text, "kapa");
    assert!(msg.contains(&format!("at line {line},")), "{msg}");
    assert!(msg.contains("unknown field `kapa`"), "{msg}");
}

#[test]
fn wrongly_typed_controller_value_names_the_key_and_its_line() {
    let text = with("hidden", "\"ten\"");
    let msg = parse_message(&text);
    let line = line_of(&text, "hidden");
    assert!(msg.contains(&format!("at line {line},")), "{msg}");
    assert!(msg.contains("hidden = \"ten\""), "{msg}");
}

#[test]
fn unknown_plant_key_and_unknown_kinds_point_at_their_lines() {
    let text = GOOD.replace(
        "kind = \"two_link_arm\"",
        "kind = \"two_link_arm\"\nmass = 3.0",
    );
    let msg = parse_message(&text);
    assert!(
        msg.contains(&format!("at line {},", line_of(&text, "mass"))),
        "{msg}"
    );
    let text = GOOD.replace("kind = \"two_layer_nn\"", "kind = \"two_layer\"");
    let msg = parse_message(&text);
    assert!(
        msg.contains(&format!(
            "at line {},",
            line_of(&text, "kind = \"two_layer\"")
        )),
        "{msg}"
    );
    assert!(
        msg.contains("two_layer_nn") && msg.contains("nn_unknown_g"),
        "{msg}"
    );
}

#[test]
fn missing_controller_kind_is_an_error_naming_kind() {
    let text = GOOD.replace("kind = \"two_layer_nn\"", "");
    let msg = parse_message(&text);
    assert!(msg.contains("missing field `kind`"), "{msg}");
}

#[test]
fn every_listed_numeric_key_reads_and_writes_its_field() {
    use shared_types::config::{ARM_NUMERIC_KEYS, MODEL_KEYS};
    use shared_types::two_link_arm::ArmParams;
    let plant = ArmParams::default();
    for (kind, keys) in ARM_NUMERIC_KEYS {
        // A config of the kind with every key given distinct values.
        let value = |k: &str| Some(1.0 + k.len() as f64);
        let mut c = ControllerConfig::arm_from_values(kind, value, None).unwrap();
        assert_eq!(c.kind(), *kind);
        for key in *keys {
            let key = if *key == "model" {
                "model.m2".to_owned()
            } else {
                (*key).to_owned()
            };
            c.set_numeric(&key, 7.0, &plant).unwrap();
            assert_eq!(c.numeric(&key, &plant), Some(7.0), "{kind}.{key}");
            assert!(ControllerConfig::kind_has(kind, &key));
        }
        if keys.contains(&"model") {
            // The other model values come from the plant.
            for m in MODEL_KEYS.iter().filter(|m| **m != "m2") {
                let k = format!("model.{m}");
                let expected = match *m {
                    "m1" => plant.m1,
                    "a1" => plant.a1,
                    "a2" => plant.a2,
                    _ => plant.g,
                };
                assert_eq!(c.numeric(&k, &plant), Some(expected), "{kind}.{k}");
            }
        }
        assert!(c.set_numeric("no_such_key", 1.0, &plant).is_err());
        assert_eq!(c.numeric("no_such_key", &plant), None);
    }
    let e = ControllerConfig::arm_from_values("pd_computed_torque", |_| None, None).unwrap_err();
    assert_eq!(
        e.to_string(),
        "controller kind `pd_computed_torque` needs `kp`"
    );
    assert!(ControllerConfig::arm_from_values("nn_unknown_g", |_| Some(1.0), None).is_err());
}

/// Values the fault campaign found accepted although they only produce NaN (issue 11, item 4):
/// each is now refused, naming the key and the value.
#[test]
fn physically_meaningless_values_are_rejected() {
    let arm = GOOD.replace(
        "kind = \"two_link_arm\"",
        "kind = \"two_link_arm\"\nm1 = 5e-324",
    );
    let (k, v, msg) = invalid(&arm);
    assert_eq!((k.as_str(), v.as_str()), ("plant.m1", "5e-324"));
    assert!(msg.contains("kg") && msg.contains("bad.toml"), "{msg}");
    let long = GOOD.replace(
        "kind = \"two_link_arm\"",
        "kind = \"two_link_arm\"\na2 = 1e5",
    );
    assert_eq!(invalid(&long).0, "plant.a2");
    let (k, v, _) = invalid(&with("kv", "1e308"));
    assert_eq!((k.as_str(), v.as_str()), ("controller.kv", "1e308"));
    let (k, v, msg) = invalid(&with("period", "7.5"));
    assert_eq!((k.as_str(), v.as_str()), ("run.period", "7.5"));
    assert!(msg.contains("1e0 s"), "{msg}");
    let (k, _, _) = invalid(&with("period", "1e-9"));
    assert_eq!(k, "run.period");
    let (k, v, _) = invalid(&with("amplitude", "[1e308, 1.0]"));
    assert_eq!(
        (k.as_str(), v.as_str()),
        ("reference.amplitude[0]", "1e308")
    );
    // The documented bounds themselves are accepted.
    assert!(parse(&with("period", "1.0")).is_ok());
    assert!(parse(&with("kv", "1e6")).is_ok());
}

fn shipped(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"));
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn cstr_reference_must_stay_above_zero_kelvin() {
    let text = shipped("ex6_3_3_cstr_case1").replace("value = [300.0]", "value = [0.0]");
    let (k, v, msg) = invalid(&text);
    assert_eq!((k.as_str(), v.as_str()), ("reference.value", "0"));
    assert!(msg.contains("K"), "{msg}");
}

#[test]
fn g_net_initial_weight_must_be_positive() {
    let text = shipped("ex6_3_1_van_der_pol").replace("g_init = { w0 = 0.4", "g_init = { w0 = 0.0");
    let (k, v, _) = invalid(&text);
    assert_eq!((k.as_str(), v.as_str()), ("controller.g_init.w0", "0"));
}

#[test]
fn every_shipped_scenario_stays_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 25, "only {n} scenarios found");
}

#[test]
fn g_projection_keys_are_validated_with_file_key_and_value() {
    let base = shipped("ex6_3_1_van_der_pol");
    let margin = |value: &str| {
        base.replace(
            "g_projection_margin = 0.05",
            &format!("g_projection_margin = {value}"),
        )
    };
    for (value, shown) in [("-0.1", "-0.1"), ("1.5", "1.5"), ("nan", "NaN")] {
        let (k, v, msg) = invalid(&margin(value));
        assert_eq!(
            (k.as_str(), v.as_str()),
            ("controller.g_projection_margin", shown)
        );
        assert!(msg.contains("bad.toml"), "{msg}");
    }
    assert!(parse(&margin("0.0")).is_ok() && parse(&margin("1.0")).is_ok());
    // A margin without the projection it belongs to is refused, not ignored.
    let literal = margin("0.2").replace("g_projection = \"floor\"", "g_projection = \"none\"");
    let (k, v, msg) = invalid(&literal);
    assert_eq!(
        (k.as_str(), v.as_str()),
        ("controller.g_projection_margin", "0.2")
    );
    assert!(msg.contains("floor"), "{msg}");
    let literal = base.replace("g_projection = \"floor\"", "g_projection = \"none\"");
    assert!(parse(&literal).is_ok());
    let wrong = base.replace("g_projection = \"floor\"", "g_projection = \"clip\"");
    let msg = parse(&wrong).unwrap_err().to_string();
    assert!(
        msg.contains("g_projection") || msg.contains("clip"),
        "{msg}"
    );
}

#[test]
fn cstr_steady_state_start_needs_a_coolant_above_zero_kelvin() {
    let base = shipped("ex6_3_3_cstr_open_loop_case1");
    assert!(base.contains("start = \"steady_state\""));
    let cold = base.replace("x2c = 0.0", "x2c = -20.0");
    let (k, v, msg) = invalid(&cold);
    assert_eq!((k.as_str(), v.as_str()), ("plant.x2c", "-20"));
    assert!(msg.contains("steady_state"), "{msg}");
    // The same coolant is accepted when the run starts from x0.
    let from_x0 = cold.replace("start = \"steady_state\"", "start = \"x0\"");
    assert!(parse(&from_x0).is_ok());
    let wrong = base.replace("start = \"steady_state\"", "start = \"equilibrium\"");
    assert!(parse(&wrong).is_err());
}

/// Table 5.3.1 on the flexible link: a fast pole outside the open left half-plane, a quintic
/// without positive duration or with the wrong channel count, and the controller on another
/// plant are refused, naming the key.
#[test]
fn table_5_3_1_and_quintic_reference_are_validated() {
    let flexible = |controller_extra: &str, reference: &str| {
        format!(
            "[run]\nperiod = 0.001\nduration = 1.0\n\n[plant]\nkind = \"flexible_link\"\n\n\
             [reference]\n{reference}\n\n[controller]\nkind = \"singular_perturbation_nn\"\n\
             lambda = 5.0\nkv = 10.0\nf = 10.0\ng = 10.0\nkappa = 0.1\n{controller_extra}\n"
        )
    };
    let quintic = "kind = \"quintic\"\nstart = [0.0, 0.0, 0.0, 0.0]\nend = [1.0, 1.0, 0.0, 0.0]\nduration = 2.0";
    let good = parse(&flexible("", quintic)).unwrap();
    let ControllerConfig::SingularPerturbationNn(c) = &good.controller else {
        panic!("kind");
    };
    assert_eq!(c.fast_poles, [[-4.0, 6.928], [-9.0, 15.588]]);
    let (key, value, _) = invalid(&flexible("fast_poles = [[0.0, 1.0], [-1.0, 1.0]]", quintic));
    assert_eq!(
        (key.as_str(), value.as_str()),
        ("controller.fast_poles[0][0]", "0")
    );
    let (key, _, _) = invalid(&flexible(
        "fast_poles = [[-1.0, -1.0], [-1.0, 1.0]]",
        quintic,
    ));
    assert_eq!(key, "controller.fast_poles[0][1]");
    let (key, _, _) = invalid(&flexible(
        "",
        &quintic.replace("duration = 2.0", "duration = 0.0"),
    ));
    assert_eq!(key, "reference.duration");
    let (key, _, _) = invalid(&flexible(
        "",
        &quintic.replace("end = [1.0, 1.0, 0.0, 0.0]", "end = [1.0]"),
    ));
    assert_eq!(key, "reference.end");
    let (key, _, _) = invalid(&flexible("", &format!("{quintic}\nstart_time = -1.0")));
    assert_eq!(key, "reference.start_time");
    let on_arm = GOOD.replace(
        "kind = \"two_layer_nn\"",
        "kind = \"singular_perturbation_nn\"\ncorrection = \"off\"",
    );
    let (key, _, _) = invalid(
        &on_arm
            .replace("hidden = 10\n", "")
            .replace("kz = 0.1\nzb = 10.0\n", ""),
    );
    assert_eq!(key, "controller.kind");
}

/// A URDF scenario's fingerprint is its arm's, not its file's path: the same scenario loaded
/// by a relative and an absolute path, or from a copy of the folders elsewhere, pairs with
/// itself over a transport; another arm does not.
#[test]
fn a_urdf_scenarios_fingerprint_is_the_arm_not_the_path() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let abs = root
        .join("scenarios/arm3_two_layer_nn.toml")
        .canonicalize()
        .unwrap();
    let a = Scenario::load(&abs).unwrap();
    let copy = std::env::temp_dir().join(format!("fp-urdf-{}", std::process::id()));
    std::fs::create_dir_all(copy.join("scenarios")).unwrap();
    std::fs::create_dir_all(copy.join("robots")).unwrap();
    std::fs::copy(&abs, copy.join("scenarios/arm3_two_layer_nn.toml")).unwrap();
    let urdf = std::fs::read_to_string(root.join("robots/planar3.urdf")).unwrap();
    std::fs::write(copy.join("robots/planar3.urdf"), &urdf).unwrap();
    let b = Scenario::load(copy.join("scenarios/arm3_two_layer_nn.toml")).unwrap();
    assert_eq!(a.fingerprint(), b.fingerprint());
    // another arm: the last link's mass changed
    let at = urdf.rfind("<mass value=\"").unwrap() + "<mass value=\"".len();
    let heavier = format!("{}1{}", &urdf[..at], &urdf[at..]);
    assert_ne!(heavier, urdf);
    std::fs::write(copy.join("robots/planar3.urdf"), heavier).unwrap();
    let c = Scenario::load(copy.join("scenarios/arm3_two_layer_nn.toml")).unwrap();
    let _ = std::fs::remove_dir_all(&copy);
    assert_ne!(a.fingerprint(), c.fingerprint());
}
