//! A misbehaving peer for the transport tests (never used in production):
//!
//! * `schema-v0 RUN_ID SECONDS`: opens the run's state service with a state message of another
//!   schema version and holds it open, so a real plant must refuse to connect.
//! * `nan-controller RUN_ID`: answers every state like a controller, but with a NaN torque on
//!   every 10th step (zero torque otherwise), until the plant ends the run.
//! * `huge-plant RUN_ID SCENARIO`: acts as the plant and sends one finite but huge state, so a
//!   real controller computes a non-finite torque; prints the controller's answer.

use iceoryx2::prelude::*;
use shared_io::ipc::{
    create_node, new_waitset, open_pubsub, ControllerEndpoint, PlantEndpoint, WaitOutcome,
    WaitStrategy,
};
use shared_io::messages::{CommandMsg, StateMsg, ABORT, STATE_END};
use std::time::{Duration, Instant};

/// The layout of `StateMsg` v1, an older schema version.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("nncontrol.StateMsg.v0")]
#[repr(C)]
struct StateMsgV0 {
    seq: u64,
    t: f64,
    steps: u64,
    scenario_fingerprint: u64,
    wait_strategy: u32,
    flags: u32,
    reason: u32,
    dim: u32,
    x: [f64; 8],
    send_time_ns: u64,
}

/// A misbehaving peer for the transport tests (never used in production).
#[derive(clap::Parser, Debug)]
#[command(name = "ipc-test-peer")]
enum Cli {
    /// Hold the run's state service open with a state message of another schema version.
    SchemaV0 {
        run_id: String,
        /// How long to hold it (s).
        #[arg(value_parser = shared_io::cli::parse_seconds)]
        seconds: Duration,
    },
    /// Answer like a controller, with a NaN torque on every 10th step.
    NanController { run_id: String },
    /// Act as the plant of SCENARIO: send one finite but huge state (1e307 in every entry) and
    /// print what the controller answers (`abort reason=R u=[..]` or `command u=[..]`).
    HugePlant {
        run_id: String,
        scenario: std::path::PathBuf,
    },
}

fn main() {
    shared_io::ipc::quiet_iceoryx2_logging();
    match <Cli as clap::Parser>::parse() {
        Cli::SchemaV0 { run_id, seconds } => schema_v0(&run_id, seconds.as_secs_f64()),
        Cli::NanController { run_id } => nan_controller(&run_id),
        Cli::HugePlant { run_id, scenario } => huge_plant(&run_id, &scenario),
    }
}

fn schema_v0(run_id: &str, seconds: f64) {
    let node = create_node("schema-v0-peer").expect("node");
    // The project's own builder, so only the message type differs from a real plant's.
    let _service = open_pubsub::<StateMsgV0>(&node, &format!("nncontrol/{run_id}/state"))
        .expect("create v0 service");
    println!("ready");
    std::thread::sleep(Duration::from_secs_f64(seconds));
}

fn nan_controller(run_id: &str) {
    let node = create_node("nan-controller").expect("node");
    let ep =
        ControllerEndpoint::controller(&node, run_id, WaitStrategy::SpinYield).expect("endpoint");
    let ws = new_waitset().expect("waitset");
    let waiter = ep.event_waiter(&ws).expect("waiter");
    assert!(matches!(
        ep.wait_for_peer(Duration::from_secs(20), "plant"),
        WaitOutcome::Message(())
    ));
    loop {
        match ep
            .wait_for(
                &waiter,
                Instant::now() + Duration::from_secs(5),
                |_: &StateMsg| true,
            )
            .expect("wait")
        {
            WaitOutcome::Message(s) if s.flags & (STATE_END | ABORT) != 0 => return,
            WaitOutcome::Message(s) => {
                let mut c = CommandMsg {
                    seq: s.seq,
                    dim: 2,
                    ..CommandMsg::default()
                };
                if s.seq % 10 == 5 {
                    c.u[0] = f64::NAN;
                }
                ep.send(c).expect("send");
            }
            other => panic!("plant gone: {other:?}"),
        }
    }
}

fn huge_plant(run_id: &str, scenario: &std::path::Path) {
    let scenario = shared_types::Scenario::load(scenario).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2);
    });
    let node = create_node("huge-plant").expect("node");
    let ep = PlantEndpoint::plant(&node, run_id, WaitStrategy::SpinYield).expect("endpoint");
    let ws = new_waitset().expect("waitset");
    let waiter = ep.event_waiter(&ws).expect("waiter");
    assert!(matches!(
        ep.wait_for_peer(Duration::from_secs(20), "controller"),
        WaitOutcome::Message(())
    ));
    let n = scenario.plant.layout().state_names.len();
    let mut msg = StateMsg {
        seq: 0,
        steps: scenario.steps(),
        scenario_fingerprint: scenario.fingerprint(),
        wait_strategy: WaitStrategy::SpinYield.code(),
        dim: n as u32,
        period: scenario.run.period,
        substeps: scenario.run.substeps,
        ..StateMsg::default()
    };
    msg.x[..n].fill(1e307);
    ep.send(msg).expect("send");
    match ep
        .wait_for(
            &waiter,
            Instant::now() + Duration::from_secs(10),
            |_: &CommandMsg| true,
        )
        .expect("wait")
    {
        WaitOutcome::Message(c) if c.flags & ABORT != 0 => {
            println!("abort reason={} u={:?}", c.reason, &c.u[..c.dim as usize]);
        }
        WaitOutcome::Message(c) => println!("command u={:?}", &c.u[..c.dim as usize]),
        other => println!("no answer: {other:?}"),
    }
    let end = StateMsg {
        seq: 1,
        flags: STATE_END,
        ..msg
    };
    let _ = ep.send(end);
}
