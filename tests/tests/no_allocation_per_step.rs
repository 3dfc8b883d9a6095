//! Per-step code does not allocate: a counting global allocator watches the closed loop of
//! every shipped scenario (among them the URDF arms of 2, 3 and 6 joints) and of a 7-joint URDF
//! arm under every n-joint law (controller torque + advance + plant RK4 step).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    // Only the test's own thread is counted: the test harness's main thread allocates while it
    // waits (output capture, timing), which used to show up as "allocated 4 times" at random.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    // try_with: the allocator may run while thread-locals are being torn down.
    if COUNTED.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: forwards to the system allocator; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn closed_loop_steps_do_not_allocate() {
    COUNTED.with(|c| c.set(true));
    // The counter works: one allocation on this thread is seen.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    drop(std::hint::black_box(vec![1u8; 16]));
    assert!(
        ALLOCATIONS.load(Ordering::SeqCst) > before,
        "the counting allocator counts nothing"
    );
    let dir = tests::workspace_root().join("scenarios");
    let mut checked = 0;
    let mut names = Vec::new();
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    for path in paths {
        let s = shared_types::Scenario::load(&path).unwrap();
        let mut plant = plant_service::from_scenario::build_plant(&s);
        let mut ctrl = plant_service::from_scenario::build_controller(&s).unwrap();
        let mut sum = 0.0;
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut at_last_sample = before;
        let end = plant_service::closed_loop::run_in_process(
            plant.as_mut(),
            ctrl.as_mut(),
            s.run.period,
            500,
            |v| {
                sum += v.u[0];
                at_last_sample = ALLOCATIONS.load(Ordering::SeqCst);
                std::ops::ControlFlow::Continue(())
            },
        );
        // A run that diverges by design (ex5_1_1_force_position_naive) names its non-finite
        // signal once, after its last sample: count its steps up to that sample.
        let after = match end {
            plant_service::closed_loop::LoopEnd::Diverged(_) => at_last_sample,
            _ => ALLOCATIONS.load(Ordering::SeqCst),
        };
        assert!(sum.is_finite());
        assert_eq!(
            after - before,
            0,
            "{} allocated {} times in 500 steps",
            path.display(),
            after - before
        );
        checked += 1;
        names.push(s.name.clone());
    }
    assert!(checked >= 10);
    // A 7-joint URDF arm (RNEA + CRBA + Cholesky in each RK4 stage) under every n-joint law,
    // the two-layer NN at L = 50 (its 36-input, 50-neuron V and 51 × 7 W).
    let dir = tests::temp_dir("noalloc-arm7");
    let urdf = dir.join("arm7.urdf");
    std::fs::write(&urdf, arm7_urdf()).unwrap();
    let controllers = [
        "kind = \"two_layer_nn\"\nkv = 20.0\nlambda = 5.0\nhidden = 50\nf = 10.0\ng = 10.0\nkappa = 0.01\nkz = 0.1\nzb = 10.0",
        "kind = \"two_layer_nn\"\ntuning = \"hebbian\"\nkv = 20.0\nlambda = 5.0\nhidden = 20\nf = 10.0\ng = 10.0\nkappa = 0.01",
        "kind = \"flnn\"\nbasis = \"random_sigmoid\"\nhidden = 30\ntuning = \"emod\"\nkv = 20.0\nlambda = 5.0\nf = 10.0\nkappa = 0.1",
        "kind = \"partitioned_nn\"\ntuning = \"emod\"\nkv = 20.0\nlambda = 5.0\nf = 1.0\nf_g = 30.0\nkappa = 0.01\nhidden_m = 16\nhidden_v = 16\nhidden_g = 16",
        "kind = \"no_nn\"\nkv = 20.0\nlambda = 5.0",
        "kind = \"independent_joint_pd\"\nkp = 100.0\nkv = 20.0",
        "kind = \"pd_computed_torque\"\nkp = 100.0\nkv = 20.0\nurdf_model = { mass_scale = 1.2 }",
        "kind = \"pid_computed_torque\"\nkp = 100.0\nkv = 20.0\nki = 10.0",
        "kind = \"pd_gravity\"\nkp = 100.0\nkv = 20.0",
        "kind = \"robust_saturation\"\nkv = 20.0\nlambda = 5.0\nbound = 5.0\nepsilon = 0.1",
    ];
    for controller in controllers {
        let text = format!(
            "[run]\nperiod = 0.001\nduration = 1.0\n\n[plant]\nkind = \"urdf\"\nfile = \"arm7.urdf\"\n\
             gravity = [0.0, 0.0, -9.81]\n\n[reference]\nkind = \"sinusoid\"\n\
             amplitude = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]\nomega = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6]\n\n\
             [controller]\n{controller}\n"
        );
        let s = shared_types::Scenario::from_toml_str(&text, &dir.join("arm7.toml"), "arm7")
            .unwrap_or_else(|e| panic!("{e}"));
        let mut plant = plant_service::from_scenario::build_plant(&s);
        assert_eq!(plant.state().len(), 14);
        let mut ctrl = plant_service::from_scenario::build_controller(&s).unwrap();
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut sum = 0.0;
        let end = plant_service::closed_loop::run_in_process(
            plant.as_mut(),
            ctrl.as_mut(),
            s.run.period,
            500,
            |v| {
                sum += v.u[6];
                std::ops::ControlFlow::Continue(())
            },
        );
        assert_eq!(end, plant_service::closed_loop::LoopEnd::Completed);
        assert!(sum.is_finite() && sum != 0.0, "{controller}: {sum}");
        let n = ALLOCATIONS.load(Ordering::SeqCst) - before;
        assert_eq!(
            n, 0,
            "the 7-joint arm under {controller} allocated {n} times in 500 steps"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    // Chapters 8 and 9 (the switching, both nets' updates, the floor projection, the identifier).
    for name in [
        "ex8_pd_only",
        "ex8_3_1_one_layer_pe",
        "ex8_3_2_one_layer",
        "ex8_4_1_multilayer_pe",
        "ex8_4_2_multilayer",
        "ex9_3_1_identifier",
    ] {
        assert!(names.iter().any(|n| n == name), "{name} not checked");
    }
}

/// A 7-joint serial arm (alternating z and y axes, 0.3 m links of 2 kg), written for this test.
fn arm7_urdf() -> String {
    let mut t = String::from("<robot name=\"arm7\"><link name=\"l0\"/>\n");
    for i in 1..=7 {
        let axis = if i % 2 == 1 { "0 0 1" } else { "0 1 0" };
        let origin = if i == 1 { "0 0 0.1" } else { "0.3 0 0" };
        t.push_str(&format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"{origin}\"/><axis xyz=\"{axis}\"/><dynamics damping=\"0.1\"/></joint>\n\
             <link name=\"l{i}\"><inertial><origin xyz=\"0.15 0 0\"/><mass value=\"2\"/>\
             <inertia ixx=\"0.002\" ixy=\"0\" ixz=\"0\" iyy=\"0.016\" iyz=\"0\" izz=\"0.016\"/></inertial></link>\n",
            i - 1
        ));
    }
    t.push_str("</robot>\n");
    t
}
