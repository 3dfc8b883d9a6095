//! Library part of `fmu-package`: locate/build the cdylib, read its manifest
//! through `fmiw_manifest`, and write one `.fmu` per model and FMI version.

use crate::manifest::{decode, PackagedModel};
use crate::zip::ZipWriter;
use std::ffi::{c_void, CString};
use std::path::{Path, PathBuf};
use std::process::Command;

/// FMI 2.0 platform folder of the running host.
pub fn fmi2_platform() -> Result<&'static str, String> {
    match (std::env::consts::ARCH, std::env::consts::OS) {
        ("x86_64", "linux") => Ok("linux64"),
        ("x86", "linux") => Ok("linux32"),
        (a, o) => Err(format!("FMI 2.0 defines no platform folder for {a}-{o}")),
    }
}

/// FMI 3.0 platform tuple of the running host.
pub fn fmi3_platform() -> Result<String, String> {
    match std::env::consts::OS {
        "linux" => Ok(format!("{}-linux", std::env::consts::ARCH)),
        o => Err(format!("only Linux is supported by this packager, not {o}")),
    }
}

/// Build `crate_name` as a library with cargo and return the cdylib path.
pub fn build_cdylib(
    crate_name: &str,
    release: bool,
    manifest_path: Option<&Path>,
) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.args([
        "build",
        "--lib",
        "-p",
        crate_name,
        "--message-format=json-render-diagnostics",
    ]);
    if release {
        cmd.arg("--release");
    }
    if let Some(m) = manifest_path {
        cmd.arg("--manifest-path").arg(m);
    }
    let out = cmd
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !out.status.success() {
        return Err(format!("cargo build failed ({})", out.status));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut found = None;
    for line in stdout.lines() {
        if !line.contains("\"reason\":\"compiler-artifact\"") || !line.contains("\"cdylib\"") {
            continue;
        }
        if let Some(start) = line.find("\"filenames\":[") {
            let rest = &line[start + 13..];
            let list = &rest[..rest.find(']').unwrap_or(rest.len())];
            for item in list.split(',') {
                let p = item.trim().trim_matches('"');
                if p.ends_with(".so") {
                    found = Some(PathBuf::from(p));
                }
            }
        }
    }
    found.ok_or_else(|| format!("cargo did not report a cdylib for crate {crate_name} (is crate-type = [\"cdylib\", ...] set?)"))
}

/// Load the library, check every FMI symbol and read its manifest.
pub fn read_library(lib: &Path) -> Result<Vec<PackagedModel>, String> {
    let path = CString::new(lib.to_string_lossy().as_bytes()).map_err(|_| "bad path")?;
    unsafe {
        let h = libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        if h.is_null() {
            let e = std::ffi::CStr::from_ptr(libc::dlerror())
                .to_string_lossy()
                .into_owned();
            return Err(format!("dlopen {}: {e}", lib.display()));
        }
        let result = (|| {
            let missing: Vec<&str> = crate::fmi2::FMI2_FUNCTIONS
                .iter()
                .chain(crate::fmi3::FMI3_FUNCTIONS.iter())
                .copied()
                .filter(|n| libc::dlsym(h, CString::new(*n).unwrap().as_ptr()).is_null())
                .collect();
            if !missing.is_empty() {
                return Err(format!("{} does not export {missing:?}", lib.display()));
            }
            let sym = libc::dlsym(h, c"fmiw_manifest".as_ptr());
            if sym.is_null() {
                return Err(format!(
                    "{} has no fmiw_manifest symbol (did it use fmi_wrapper::export_fmus!?)",
                    lib.display()
                ));
            }
            let f: unsafe extern "C" fn(*mut u8, usize) -> usize =
                std::mem::transmute::<*mut c_void, _>(sym);
            let n = f(std::ptr::null_mut(), 0);
            if n == 0 {
                return Err("fmiw_manifest failed".into());
            }
            let mut buf = vec![0u8; n];
            if f(buf.as_mut_ptr(), n) != n {
                return Err("fmiw_manifest size changed".into());
            }
            decode(&buf)
        })();
        libc::dlclose(h);
        result
    }
}

/// File name of the FMU of `model` for FMI `version`: `<Model>.fmu` (FMI 2.0) and
/// `<Model>_fmi3.fmu` (FMI 3.0); both have the modelIdentifier `<Model>`.
pub fn fmu_file_name(model: &str, version: u8) -> String {
    if version == 2 {
        format!("{model}.fmu")
    } else {
        format!("{model}_fmi{version}.fmu")
    }
}

/// The FMU library built with the running executable: `libfmi_wrapper.so` in the same
/// directory (`<target>/release/` for `cargo run --release`), so that packaging never rebuilds.
pub fn library_next_to_executable() -> Result<PathBuf, String> {
    let exe = std::env::current_exe()
        .map_err(|e| format!("cannot locate the running executable: {e}"))?;
    let dir = exe
        .parent()
        .ok_or("the executable has no parent directory")?;
    let lib = dir.join(format!(
        "{}fmi_wrapper{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(format!(
            "{} does not exist; build it with `cargo build --release -p fmi-wrapper` (or run `cargo run --release -p fmi-wrapper --bin fmu-package`)",
            lib.display()
        ))
    }
}

/// Default output folder: `<target>/fmu`, where `<target>` is the target directory holding the
/// running executable (so `CARGO_TARGET_DIR` is honoured), else `target/fmu`.
pub fn default_out_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            exe.parent()
                .and_then(|profile| profile.parent())
                .map(|t| t.join("fmu"))
        })
        .unwrap_or_else(|| PathBuf::from("target/fmu"))
}

/// Write `<out>/<Model>.fmu` (FMI 2.0) and/or `<out>/<Model>_fmi3.fmu` (FMI 3.0).
pub fn write_fmus(
    models: &[PackagedModel],
    lib: &Path,
    out: &Path,
    versions: &[u8],
    only: &[String],
) -> Result<Vec<PathBuf>, String> {
    let so = std::fs::read(lib).map_err(|e| format!("read {}: {e}", lib.display()))?;
    let mut written = Vec::new();
    for m in models {
        if !only.is_empty() && !only.iter().any(|o| o == &m.name) {
            continue;
        }
        if !m.problems.is_empty() {
            return Err(format!(
                "model {} has an invalid variable table:\n  {}",
                m.name,
                m.problems.join("\n  ")
            ));
        }
        for &v in versions {
            let (xml, platform) = match v {
                2 => (&m.fmi2_xml, fmi2_platform()?.to_string()),
                3 => (&m.fmi3_xml, fmi3_platform()?),
                _ => return Err(format!("unknown FMI version {v}")),
            };
            let mut z = ZipWriter::new();
            z.add("modelDescription.xml", xml.as_bytes())?;
            z.add(&format!("binaries/{platform}/{}.so", m.name), &so)?;
            for (name, data) in &m.resources {
                let name = name.trim_start_matches('/');
                z.add(&format!("resources/{name}"), data)?;
            }
            std::fs::create_dir_all(out).map_err(|e| format!("mkdir {}: {e}", out.display()))?;
            let path = out.join(fmu_file_name(&m.name, v));
            std::fs::write(&path, z.finish())
                .map_err(|e| format!("write {}: {e}", path.display()))?;
            written.push(path);
        }
    }
    if !only.is_empty() && written.is_empty() {
        return Err(format!("none of the models {only:?} is in the library"));
    }
    Ok(written)
}
