//! The controller process: runs the scenario's controller against a plant process over iceoryx2.

fn main() -> std::process::ExitCode {
    controller_service::process::main()
}
