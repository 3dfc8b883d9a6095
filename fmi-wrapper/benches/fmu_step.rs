//! Native-master benchmark of the FMU library through its C ABI (dlopen, as an importer does):
//! one controller period = fmi2SetReal(q, dq) + fmi2GetReal(tau) + fmi2DoStep, target ≤ 1 µs;
//! and the same plus the plant FMU (the whole closed loop of Ex 4.3.1 per period).
//!
//! The library is `$FMI_WRAPPER_LIB`, else `libfmi_wrapper.so` of the target directory this
//! bench was built into (`target/release/`, the same file fmu-package packs).
//!
//! `cargo bench -p fmi-wrapper --bench fmu_step`

use criterion::{criterion_group, criterion_main, Criterion};
use fmi_wrapper::fmi2::{
    fmi2CallbackFunctions, fmi2Component, fmi2Real, fmi2Status, fmi2ValueReference,
};
use fmi_wrapper::models::{nn_controller, two_link_arm, NnController, TwoLinkArmFmu};
use fmi_wrapper::{FmuModel, Layout};
use libloading::{Library, Symbol};
use std::ffi::{c_char, CString};
use std::hint::black_box;
use std::path::PathBuf;

type Instantiate = unsafe extern "C" fn(
    *const c_char,
    i32,
    *const c_char,
    *const c_char,
    *const fmi2CallbackFunctions,
    i32,
    i32,
) -> fmi2Component;
type Setup = unsafe extern "C" fn(fmi2Component, i32, f64, f64, i32, f64) -> fmi2Status;
type Mode = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type Reals = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2Real,
) -> fmi2Status;
type SetReals = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
) -> fmi2Status;
type DoStep = unsafe extern "C" fn(fmi2Component, f64, f64, i32) -> fmi2Status;
type Free = unsafe extern "C" fn(fmi2Component);

fn library_path() -> PathBuf {
    if let Some(p) = std::env::var_os("FMI_WRAPPER_LIB") {
        return PathBuf::from(p);
    }
    let exe = std::env::current_exe().expect("current_exe");
    // <target>/release/deps/fmu_step-… -> <target>/release/libfmi_wrapper.so
    exe.parent()
        .and_then(|d| d.parent())
        .expect("target dir")
        .join("libfmi_wrapper.so")
}

struct Fmi2 {
    _lib: &'static Library,
    instantiate: Symbol<'static, Instantiate>,
    setup: Symbol<'static, Setup>,
    enter: Symbol<'static, Mode>,
    exit: Symbol<'static, Mode>,
    get_real: Symbol<'static, Reals>,
    set_real: Symbol<'static, SetReals>,
    do_step: Symbol<'static, DoStep>,
    free: Symbol<'static, Free>,
}

impl Fmi2 {
    fn load() -> Fmi2 {
        let path = library_path();
        let lib: &'static Library = Box::leak(Box::new(
            unsafe { Library::new(&path) }
                .unwrap_or_else(|e| panic!("dlopen {}: {e}", path.display())),
        ));
        unsafe {
            Fmi2 {
                _lib: lib,
                instantiate: lib.get(b"fmi2Instantiate").unwrap(),
                setup: lib.get(b"fmi2SetupExperiment").unwrap(),
                enter: lib.get(b"fmi2EnterInitializationMode").unwrap(),
                exit: lib.get(b"fmi2ExitInitializationMode").unwrap(),
                get_real: lib.get(b"fmi2GetReal").unwrap(),
                set_real: lib.get(b"fmi2SetReal").unwrap(),
                do_step: lib.get(b"fmi2DoStep").unwrap(),
                free: lib.get(b"fmi2FreeInstance").unwrap(),
            }
        }
    }

    fn start(&self, name: &str, token: &str) -> fmi2Component {
        let cb = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let (name, token) = (CString::new(name).unwrap(), CString::new(token).unwrap());
        unsafe {
            let c = (self.instantiate)(
                name.as_ptr(),
                1,
                token.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            );
            assert!(!c.is_null());
            assert_eq!((self.setup)(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!((self.enter)(c), 0);
            assert_eq!((self.exit)(c), 0);
            c
        }
    }
}

/// The bare controller step of the default scenario (what `controller-service`'s
/// `controller_step` bench measures), so that the C-ABI figure has its reference in the same run.
fn bench_bare(c: &mut Criterion) {
    use controller_service::{ArmControlLaw, ArmController, ArmSample, Vec2};
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!(
        "../scenarios/{}.toml",
        nn_controller::DEFAULT_SCENARIO
    ));
    let s = shared_types::Scenario::load(p).expect("scenario loads");
    let shared_types::config::PlantConfig::TwoLinkArm(arm) = &s.plant else {
        panic!("the default scenario is not an arm scenario");
    };
    let mut ctrl = ArmController::from_config(&s.controller, &arm.params());
    let mut k = 0u64;
    c.bench_function("bare controller step (torque + advance, L = 10)", |b| {
        b.iter(|| {
            let t = k as f64 * 1e-3;
            k += 1;
            let sample = ArmSample {
                q: Vec2::new(0.9 * t.sin(), 0.9 * t.cos()),
                dq: Vec2::new(0.9 * t.cos(), -0.9 * t.sin()),
                qd: Vec2::new(t.sin(), t.cos()),
                dqd: Vec2::new(t.cos(), -t.sin()),
                ddqd: Vec2::new(-t.sin(), -t.cos()),
            };
            let tau = ctrl.torque(black_box(&sample));
            ctrl.advance(1e-3);
            black_box(tau)
        })
    });
}

fn bench(c: &mut Criterion) {
    bench_bare(c);
    let f = Fmi2::load();
    let cl = Layout::new(NnController::variables());
    let pl = Layout::new(TwoLinkArmFmu::variables());
    use nn_controller::var as cv;
    use two_link_arm::var as pv;
    let c_in: [u32; 4] = [
        cl.fmi2_vr(cv::Q, 0),
        cl.fmi2_vr(cv::Q, 1),
        cl.fmi2_vr(cv::DQ, 0),
        cl.fmi2_vr(cv::DQ, 1),
    ];
    let c_tau: [u32; 2] = [cl.fmi2_vr(cv::TAU, 0), cl.fmi2_vr(cv::TAU, 1)];
    let p_out: [u32; 4] = [
        pl.fmi2_vr(pv::Q, 0),
        pl.fmi2_vr(pv::Q, 1),
        pl.fmi2_vr(pv::DQ, 0),
        pl.fmi2_vr(pv::DQ, 1),
    ];
    let p_tau: [u32; 2] = [pl.fmi2_vr(pv::TAU, 0), pl.fmi2_vr(pv::TAU, 1)];
    let h = 0.001;

    let ctrl = f.start("bench-controller", NnController::INSTANTIATION_TOKEN);
    let mut k: u64 = 0;
    c.bench_function(
        "NnController FMU step via C ABI (set q,dq + get tau + doStep, L = 10)",
        |b| {
            b.iter(|| unsafe {
                let t = k as f64 * h;
                let x = [t.sin() * 0.9, t.cos() * 0.9, t.cos() * 0.9, -t.sin() * 0.9];
                let mut tau = [0.0; 2];
                (f.set_real)(ctrl, c_in.as_ptr(), 4, x.as_ptr());
                (f.get_real)(ctrl, c_tau.as_ptr(), 2, tau.as_mut_ptr());
                black_box(tau);
                let s = (f.do_step)(ctrl, t, h, 1);
                debug_assert_eq!(s, 0);
                k += 1;
            })
        },
    );
    unsafe { (f.free)(ctrl) };

    let ctrl = f.start("bench-controller", NnController::INSTANTIATION_TOKEN);
    let plant = f.start("bench-plant", TwoLinkArmFmu::INSTANTIATION_TOKEN);
    let mut k: u64 = 0;
    c.bench_function(
        "closed loop NnController + TwoLinkArm FMUs via C ABI, per period",
        |b| {
            b.iter(|| unsafe {
                let t = k as f64 * h;
                let mut x = [0.0; 4];
                let mut tau = [0.0; 2];
                (f.get_real)(plant, p_out.as_ptr(), 4, x.as_mut_ptr());
                (f.set_real)(ctrl, c_in.as_ptr(), 4, x.as_ptr());
                (f.get_real)(ctrl, c_tau.as_ptr(), 2, tau.as_mut_ptr());
                (f.set_real)(plant, p_tau.as_ptr(), 2, tau.as_ptr());
                (f.do_step)(plant, t, h, 1);
                (f.do_step)(ctrl, t, h, 1);
                k += 1;
            })
        },
    );
    unsafe {
        (f.free)(ctrl);
        (f.free)(plant);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
