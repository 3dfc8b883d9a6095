//! `fmu-package`: writes the FMI 2.0 and FMI 3.0 Co-Simulation FMUs of every model in the FMU
//! library (`libfmi_wrapper.so`, built together with this executable).
//!
//! ```text
//! cargo run --release -p fmi-wrapper --bin fmu-package
//!   -> target/fmu/NnController.fmu  target/fmu/NnController_fmi3.fmu
//!      target/fmu/TwoLinkArm.fmu    target/fmu/TwoLinkArm_fmi3.fmu
//!      target/fmu/NnBrunovsky.fmu   target/fmu/NnBrunovsky_fmi3.fmu
//!      target/fmu/VanDerPol.fmu     target/fmu/VanDerPol_fmi3.fmu
//! ```
//!
//! modelDescription.xml, the resources and the symbol check all come from the library itself
//! (its `fmiw_manifest` export), so the FMU describes exactly the binary it contains.

use fmi_wrapper::package::*;
use std::path::PathBuf;

const USAGE: &str = "usage: fmu-package [--lib PATH.so | --crate NAME [--release] [--manifest-path Cargo.toml]] \
[--out DIR] [--fmi 2|3|both] [--model NAME]... [--list]

Default library: libfmi_wrapper.so next to this executable (no rebuild).
Writes DIR/<Model>.fmu (FMI 2.0) and DIR/<Model>_fmi3.fmu (FMI 3.0); default DIR: <target dir>/fmu.";

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu-package: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let (mut lib, mut krate, mut release, mut manifest) =
        (None::<PathBuf>, None::<String>, false, None::<PathBuf>);
    let (mut out, mut versions, mut only, mut list) =
        (default_out_dir(), vec![2u8, 3], Vec::new(), false);
    while let Some(a) = args.next() {
        let mut val = |n: &str| args.next().ok_or(format!("{n} needs a value\n{USAGE}"));
        match a.as_str() {
            "--lib" => lib = Some(val("--lib")?.into()),
            "--crate" => krate = Some(val("--crate")?),
            "--release" => release = true,
            "--manifest-path" => manifest = Some(val("--manifest-path")?.into()),
            "--out" => out = val("--out")?.into(),
            "--fmi" => {
                versions = match val("--fmi")?.as_str() {
                    "2" => vec![2],
                    "3" => vec![3],
                    "both" => vec![2, 3],
                    v => return Err(format!("--fmi {v}: expected 2, 3 or both")),
                }
            }
            "--model" => only.push(val("--model")?),
            "--list" => list = true,
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            x => return Err(format!("unknown argument {x}\n{USAGE}")),
        }
    }
    let lib = match (lib, krate) {
        (Some(l), _) => l,
        (None, Some(k)) => build_cdylib(&k, release, manifest.as_deref())?,
        (None, None) => library_next_to_executable()?,
    };
    let models = read_library(&lib)?;
    if list {
        for m in &models {
            println!("{}\t{}", m.name, m.token);
        }
        return Ok(());
    }
    for p in write_fmus(&models, &lib, &out, &versions, &only)? {
        println!("{}", p.display());
    }
    Ok(())
}
