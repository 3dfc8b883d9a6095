//! The `fmu-package` executable: its command line (clap: `--help`, refused arguments exit 2),
//! its errors (exit 1 with context) and the archives it writes from the built library.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const EXE: &str = env!("CARGO_BIN_EXE_fmu-package");

fn run(args: &[&str]) -> Output {
    Command::new(EXE)
        .args(args)
        .output()
        .expect("run fmu-package")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn fresh_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fmu-package-cli-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn help_lists_every_option_and_exits_0() {
    let o = run(&["--help"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let help = text(&o.stdout);
    for opt in [
        "--lib",
        "--crate",
        "--release",
        "--manifest-path",
        "--out",
        "--fmi",
        "--model",
        "--list",
        "--scenario",
        "--generic",
    ] {
        assert!(help.contains(opt), "{opt} missing from\n{help}");
    }
}

#[test]
fn bad_command_lines_are_refused_with_exit_2() {
    for args in [
        &["--bogus"][..],
        &["--fmi", "4"],
        &["--fmi"],
        &["--lib", "a.so", "--crate", "x"],
        &["--release"],
        &["positional"],
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(o.stdout.is_empty(), "{args:?} printed {}", text(&o.stdout));
    }
    let o = run(&["--bogus"]);
    assert!(text(&o.stderr).contains("--bogus"), "{}", text(&o.stderr));
}

#[test]
fn a_library_that_cannot_be_loaded_fails_with_exit_1_and_the_reason() {
    let o = run(&["--lib", "/nonexistent/libnothing.so", "--list"]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.starts_with("fmu-package: cannot load /nonexistent/libnothing.so: "),
        "{err}"
    );
}

#[test]
fn an_unknown_model_fails_with_exit_1() {
    let out = fresh_dir("unknown");
    let o = run(&["--model", "NoSuchModel", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("none of the models [\"NoSuchModel\"] is in the library"),
        "{}",
        text(&o.stderr)
    );
    assert!(!out.exists());
}

#[test]
fn list_names_the_four_models_and_the_two_generic_ones() {
    let o = run(&["--list"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let names: Vec<String> = text(&o.stdout)
        .lines()
        .map(|l| l.split('\t').next().unwrap().to_string())
        .collect();
    assert_eq!(
        names,
        [
            "NnController",
            "TwoLinkArm",
            "NnBrunovsky",
            "VanDerPol",
            "ScenarioController",
            "ScenarioPlant"
        ]
    );
    assert!(text(&o.stdout).contains("--scenario FILE --generic"));
}

#[test]
fn generic_needs_a_scenario_and_a_plain_stem() {
    let o = run(&["--generic"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("--scenario"),
        "{}",
        text(&o.stderr)
    );
    let out = fresh_dir("generic-name");
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let o = run(&[
        "--scenario",
        scenarios
            .join("ex5_2_2_dc_motor_rigid.toml")
            .to_str()
            .unwrap(),
        "--generic",
        "--name",
        "1bad",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("--name \"1badController\""),
        "{}",
        text(&o.stderr)
    );
    let o = run(&[
        "--scenario",
        scenarios
            .join("ex5_2_2_dc_motor_rigid.toml")
            .to_str()
            .unwrap(),
        "--generic",
        "--fmi",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let written: Vec<String> = text(&o.stdout).lines().map(str::to_owned).collect();
    assert_eq!(
        written,
        [
            out.join("Ex522DcMotorRigidController.fmu")
                .display()
                .to_string(),
            out.join("Ex522DcMotorRigidPlant.fmu").display().to_string()
        ]
    );
}

fn library() -> PathBuf {
    Path::new(EXE).with_file_name(format!(
        "{}fmi_wrapper{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ))
}

#[test]
fn packs_stored_fmus_of_the_library_next_to_it() {
    let out = fresh_dir("pack");
    let o = run(&[
        "--model",
        "VanDerPol",
        "--fmi",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let fmu = out.join("VanDerPol_fmi3.fmu");
    assert_eq!(text(&o.stdout).trim(), fmu.display().to_string());
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);

    let mut a = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let so_name = format!("binaries/{}-linux/VanDerPol.so", std::env::consts::ARCH);
    assert_eq!(a.by_index(0).unwrap().name(), "modelDescription.xml");
    assert_eq!(a.by_index(1).unwrap().name(), so_name);
    for i in 0..a.len() {
        let f = a.by_index(i).unwrap();
        assert_eq!(
            f.compression(),
            zip::CompressionMethod::Stored,
            "{}",
            f.name()
        );
    }
    let mut so = Vec::new();
    a.by_name(&so_name).unwrap().read_to_end(&mut so).unwrap();
    assert_eq!(so, std::fs::read(library()).unwrap());
    let mut md = String::new();
    a.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut md)
        .unwrap();
    assert!(md.contains("fmiVersion=\"3.0\""), "{md}");
    assert!(md.contains("modelIdentifier=\"VanDerPol\""), "{md}");
    std::fs::remove_dir_all(&out).unwrap();
}
