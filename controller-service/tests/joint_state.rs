//! Every n-joint law's saved state (the one state-save mechanism) restores into a fresh law of
//! the same scenario, which then continues bit for bit; a state of another law is refused and
//! leaves the law unchanged.

use controller_service::arm::joints::tracking::ReferencedJointController;
use controller_service::LoopController;
use shared_types::Scenario;
use std::path::Path;

const CONTROLLERS: &[&str] = &[
    "kind = \"two_layer_nn\"\nkv = 20.0\nlambda = 5.0\nhidden = 12\nf = 10.0\ng = 10.0\nkappa = 0.01\nkz = 0.1\nzb = 10.0\ninit = \"random\"",
    "kind = \"flnn\"\nbasis = \"random_sigmoid\"\nhidden = 9\ntuning = \"emod\"\nkv = 20.0\nlambda = 5.0\nf = 10.0\nkappa = 0.1",
    "kind = \"partitioned_nn\"\nkv = 20.0\nlambda = 5.0\nf = 1.0\nf_g = 30.0",
    "kind = \"no_nn\"\nkv = 20.0\nlambda = 5.0",
    "kind = \"independent_joint_pd\"\nkp = 100.0\nkv = 20.0",
    "kind = \"pid_computed_torque\"\nkp = 100.0\nkv = 20.0\nki = 5.0\nurdf_model = { mass_scale = 0.9 }",
    "kind = \"pd_gravity\"\nkp = 100.0\nkv = 20.0",
    "kind = \"robust_saturation\"\nkv = 20.0\nlambda = 5.0\nbound = 3.0\nepsilon = 0.1",
];

fn controller(body: &str) -> ReferencedJointController {
    on_arm(body, "planar3.urdf", "[0.5, 0.4, 0.3]", "[1.0, 1.5, 2.0]")
}

fn on_arm(body: &str, urdf: &str, amplitude: &str, omega: &str) -> ReferencedJointController {
    let text = format!(
        "[run]\nperiod = 0.001\nduration = 1.0\n\n[plant]\nkind = \"urdf\"\nfile = \"../robots/{urdf}\"\n\
         gravity = [0.0, 0.0, -9.81]\n\n[reference]\nkind = \"sinusoid\"\namplitude = {amplitude}\n\
         omega = {omega}\n\n[controller]\n{body}\n"
    );
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/joint_state.toml");
    let s = Scenario::from_toml_str(&text, &file, "joint_state").unwrap_or_else(|e| panic!("{e}"));
    ReferencedJointController::from_scenario(&s).unwrap_or_else(|e| panic!("{body}: {e}"))
}

fn step(c: &mut ReferencedJointController, k: u64) -> [f64; 3] {
    let t = k as f64 * 1e-3;
    let x = [
        0.1 * t.sin(),
        -0.2 * t,
        0.3 * t.cos(),
        0.1 * t.cos(),
        -0.2,
        -0.3 * t.sin(),
    ];
    let mut u = [0.0; 3];
    c.control(t, &x, &mut u);
    c.advance(1e-3);
    u
}

#[test]
fn every_n_joint_law_restores_and_continues_bit_for_bit() {
    for body in CONTROLLERS {
        let mut a = controller(body);
        assert_eq!(a.joints(), 3);
        for k in 0..200 {
            step(&mut a, k);
        }
        let saved = a.save_state().unwrap();
        let mut b = controller(body);
        b.restore_state(&saved)
            .unwrap_or_else(|e| panic!("{body}: {e}"));
        for k in 200..400 {
            let (ua, ub) = (step(&mut a, k), step(&mut b, k));
            assert_eq!(
                ua.map(f64::to_bits),
                ub.map(f64::to_bits),
                "{body} at k = {k}"
            );
            assert!(ua.iter().all(|v| v.is_finite()), "{body}");
        }
        let (mut va, mut vb) = ([0.0; 4], [0.0; 4]);
        a.state_values(&mut va);
        b.state_values(&mut vb);
        assert_eq!(va, vb, "{body}");
    }
    // Another law's state is refused, naming both kinds, and changes nothing.
    let nn = controller(CONTROLLERS[0]).save_state().unwrap();
    let mut pd = controller(CONTROLLERS[3]);
    let before = step(&mut pd.clone(), 7);
    let e = pd.restore_state(&nn).unwrap_err().to_string();
    assert!(e.contains("two_layer_nn") && e.contains("no_nn"), "{e}");
    assert_eq!(step(&mut pd, 7), before);
    // A state of the same law on an arm of another joint count is refused naming both counts.
    let mut six = on_arm(
        CONTROLLERS[0],
        "arm6.urdf",
        "[0.1, 0.1, 0.1, 0.1, 0.1, 0.1]",
        "[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
    );
    let e = six.restore_state(&nn).unwrap_err().to_string();
    assert!(
        e.contains("arm of 3 joints") && e.contains("this arm has 6"),
        "{e}"
    );
}
