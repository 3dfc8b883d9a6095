//! The bare floor of a transport (issue 12): a ping-pong of the loop's own messages (a
//! `StateMsg` out, a `CommandMsg` back) over the same [`Link`], the same wait strategy and the
//! same realtime period as `plant-service launch --mode realtime`, with no plant, no
//! controller and no recording. `latency-report` runs it next to every loop so each loop's
//! overhead over its transport is a ratio of two numbers measured in the same report.
//!
//! `transport-floor --transport iceoryx2 --wait spin --period 1ms --duration 10s --warmup 200
//!  --run-id ID --out DIR/floor.json` spawns its echo side (this binary with `--echo`) and
//! writes the round-trip percentiles (ns) as summary.json's `latency.rtt_ns` does.
//!
//! `--lockstep` drops the period: the ping side sends the next state as soon as the echo
//! answers, for `--duration`, and reports `round_trips_per_s` — the bare floor of
//! `lockstep-throughput`'s steps per second.

use hdrhistogram::Histogram;
use plant_service::process::serve::{percentiles, wait_until};
use shared_io::ipc::{
    create_node, new_waitset, ControllerEndpoint, PlantEndpoint, Role, WaitOutcome, WaitStrategy,
};
use shared_io::messages::{monotonic_ns, CommandMsg, StateMsg, STATE_END};
use shared_io::transport::{IceoryxLink, Link, SocketLink, TransportKind};
use shared_io::zenoh_link::{ZenohArgs, ZenohLink, DEFAULT_LEASE};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The bare ping-pong floor of a transport (see the module doc).
#[derive(clap::Parser, Debug)]
#[command(name = "transport-floor")]
struct Cli {
    #[arg(long, default_value = "iceoryx2")]
    transport: TransportKind,
    #[arg(long, default_value = "spin")]
    wait: WaitStrategy,
    /// The period between two pings (as the realtime loop's control period).
    #[arg(long, value_parser = shared_io::cli::parse_time, default_value = "1ms")]
    period: f64,
    #[arg(long, value_parser = shared_io::cli::parse_time, default_value = "10s")]
    duration: f64,
    /// Pings at the start left out of the statistics.
    #[arg(long, default_value_t = 200)]
    warmup: u64,
    #[arg(long)]
    run_id: String,
    /// Where the ping side writes its JSON (the echo side writes nothing).
    #[arg(long, default_value = "floor.json")]
    out: PathBuf,
    /// Pin the ping side to core 0 and the echo side to core 1.
    #[arg(long)]
    pin: bool,
    /// No period: ping again as soon as the echo answers (the lockstep floor).
    #[arg(long)]
    lockstep: bool,
    /// Be the echo side (spawned by the ping side).
    #[arg(long, hide = true)]
    echo: bool,
}

fn main() -> ExitCode {
    shared_io::cli::init_logging();
    shared_io::ipc::quiet_iceoryx2_logging();
    let cli = <Cli as clap::Parser>::parse();
    let pin = cli.pin.then_some(if cli.echo { 1 } else { 0 });
    let _ = shared_io::rt::apply(&shared_io::rt::RtRequest {
        pin_core: pin,
        fifo_priority: None,
        mlock: false,
    });
    let result = if cli.echo {
        open_and(&cli, Role::Controller)
    } else {
        let me = std::env::current_exe().expect("own path");
        let mut child = std::process::Command::new(me)
            .args(std::env::args().skip(1))
            .arg("--echo")
            .spawn()
            .expect("spawn the echo side");
        let r = open_and(&cli, Role::Plant);
        let _ = child.wait();
        r
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!(
                "transport-floor ({}): {e}",
                if cli.echo { "echo" } else { "ping" }
            );
            ExitCode::FAILURE
        }
    }
}

/// Opens this side's link over the chosen transport and runs its half.
fn open_and(cli: &Cli, role: Role) -> Result<(), String> {
    let e = |e: shared_io::ipc::IpcError| e.to_string();
    let (id, wait) = (cli.run_id.as_str(), cli.wait);
    let plant = role == Role::Plant;
    match cli.transport {
        TransportKind::Iceoryx2 => {
            let node = create_node(&format!("floor-{}", std::process::id())).map_err(e)?;
            let waitset = new_waitset().map_err(e)?;
            if plant {
                let ep = PlantEndpoint::plant(&node, id, wait).map_err(e)?;
                let link = IceoryxLink {
                    endpoint: &ep,
                    waiter: ep.event_waiter(&waitset).map_err(e)?,
                };
                ping(&link, cli)
            } else {
                let ep = ControllerEndpoint::controller(&node, id, wait).map_err(e)?;
                let link = IceoryxLink {
                    endpoint: &ep,
                    waiter: ep.event_waiter(&waitset).map_err(e)?,
                };
                echo(&link)
            }
        }
        TransportKind::Zenoh => {
            let args = ZenohArgs::default();
            if plant {
                ping(
                    &ZenohLink::open(&args, id, role, wait, DEFAULT_LEASE).map_err(e)?,
                    cli,
                )
            } else {
                echo(&ZenohLink::open(&args, id, role, wait, DEFAULT_LEASE).map_err(e)?)
            }
        }
        kind => {
            if plant {
                ping(&SocketLink::open(kind, id, true, wait).map_err(e)?, cli)
            } else {
                echo(&SocketLink::open(kind, id, false, wait).map_err(e)?)
            }
        }
    }
}

/// The ping side: a `StateMsg` at every period's deadline, the round trip to its echo.
fn ping(link: &dyn Link<StateMsg, CommandMsg>, cli: &Cli) -> Result<(), String> {
    if !matches!(
        link.wait_for_peer(Duration::from_secs(30), "echo"),
        WaitOutcome::Message(())
    ) {
        return Err("the echo side never appeared".into());
    }
    if cli.lockstep {
        return ping_lockstep(link, cli);
    }
    let steps = (cli.duration / cli.period).round() as u64;
    let mut rtt = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
    let mut missed = 0u64;
    let t_start = Instant::now() + Duration::from_millis(2);
    let deadline = |k: u64| t_start + Duration::from_secs_f64(k as f64 * cli.period);
    for k in 0..steps {
        wait_until(deadline(k), cli.wait);
        let msg = StateMsg {
            seq: k,
            send_time_ns: monotonic_ns(),
            ..StateMsg::default()
        };
        link.send(msg).map_err(|e| e.to_string())?;
        match link
            .wait_for(deadline(k + 1), &mut |c: &CommandMsg| c.seq == k)
            .map_err(|e| e.to_string())?
        {
            WaitOutcome::Message(_) => {
                if k >= cli.warmup {
                    rtt.saturating_record(monotonic_ns().saturating_sub(msg.send_time_ns).max(1));
                }
            }
            WaitOutcome::TimedOut => missed += u64::from(k >= cli.warmup),
            other => return Err(format!("the echo side ended: {other:?}")),
        }
    }
    link.send(StateMsg {
        flags: STATE_END,
        ..StateMsg::default()
    })
    .map_err(|e| e.to_string())?;
    let report = serde_json::json!({
        "transport": cli.transport.name(),
        "wait": cli.wait.name(),
        "period_s": cli.period,
        "steps": steps,
        "warmup_steps": cli.warmup,
        "rtt_ns": percentiles(&rtt),
        "missed_deadlines": missed,
    });
    std::fs::write(
        &cli.out,
        serde_json::to_string_pretty(&report).unwrap() + "\n",
    )
    .map_err(|e| format!("{}: {e}", cli.out.display()))
}

/// The lockstep ping side: the next state as soon as the echo answered the last one, for
/// `--duration`; the echo is waited for while it lives (as the plant waits in lockstep).
fn ping_lockstep(link: &dyn Link<StateMsg, CommandMsg>, cli: &Cli) -> Result<(), String> {
    let mut rtt = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
    let start = Instant::now();
    let end = start + Duration::from_secs_f64(cli.duration);
    let mut k = 0u64;
    let mut measured_from = start;
    loop {
        if k == cli.warmup {
            measured_from = Instant::now();
        }
        let msg = StateMsg {
            seq: k,
            send_time_ns: monotonic_ns(),
            ..StateMsg::default()
        };
        link.send(msg).map_err(|e| e.to_string())?;
        match shared_io::transport::wait_while_alive(link, Duration::from_secs(5), &mut |c| {
            c.seq == k
        })
        .map_err(|e| e.to_string())?
        {
            WaitOutcome::Message(_) => {
                if k >= cli.warmup {
                    rtt.saturating_record(monotonic_ns().saturating_sub(msg.send_time_ns).max(1));
                }
            }
            other => return Err(format!("the echo side ended: {other:?}")),
        }
        k += 1;
        // the clock every 64 round trips: reading it is part of no step
        if k % 64 == 0 && k > cli.warmup && Instant::now() >= end {
            break;
        }
    }
    let seconds = measured_from.elapsed().as_secs_f64();
    link.send(StateMsg {
        flags: STATE_END,
        ..StateMsg::default()
    })
    .map_err(|e| e.to_string())?;
    let counted = k.saturating_sub(cli.warmup);
    let report = serde_json::json!({
        "transport": cli.transport.name(),
        "wait": cli.wait.name(),
        "mode": "lockstep",
        "round_trips": counted,
        "seconds": seconds,
        "round_trips_per_s": counted as f64 / seconds,
        "warmup_steps": cli.warmup,
        "rtt_ns": percentiles(&rtt),
    });
    std::fs::write(
        &cli.out,
        serde_json::to_string_pretty(&report).unwrap() + "\n",
    )
    .map_err(|e| format!("{}: {e}", cli.out.display()))
}

/// The echo side: answers every state with a command of the same sequence number at once.
fn echo(link: &dyn Link<CommandMsg, StateMsg>) -> Result<(), String> {
    if !matches!(
        link.wait_for_peer(Duration::from_secs(30), "ping"),
        WaitOutcome::Message(())
    ) {
        return Err("the ping side never appeared".into());
    }
    loop {
        match shared_io::transport::wait_while_alive(link, Duration::from_secs(5), &mut |_| true)
            .map_err(|e| e.to_string())?
        {
            WaitOutcome::Message(s) if s.flags & STATE_END != 0 => return Ok(()),
            WaitOutcome::Message(s) => {
                let now = monotonic_ns();
                link.send(CommandMsg {
                    seq: s.seq,
                    recv_time_ns: now,
                    send_time_ns: now,
                    ..CommandMsg::default()
                })
                .map_err(|e| e.to_string())?;
            }
            other => return Err(format!("the ping side ended: {other:?}")),
        }
    }
}
