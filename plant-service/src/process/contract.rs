//! `plant-service contract`: what a plant written elsewhere (another language, another
//! simulator) needs to take this plant's place in a run of a scenario, as JSON: the scenario
//! fingerprint the controller checks every state against, the timing, the signals, the
//! initial state and the message types (docs/reference/wire-contract.md). The numbers come
//! from the scenario as this binary loads it, so a foreign plant never reads TOML itself.

use crate::from_scenario::build_plant;
use serde_json::{json, Value};
use shared_io::ipc::IpcError;
use shared_io::messages::{
    CommandMsg, StateMsg, MAX_DIAG, MAX_INPUT_DIM, MAX_STATE_DIM, SCHEMA_VERSION,
};
use shared_io::peer_facts::{command_type_name, iceoryx2_namespace, state_type_name};
use shared_types::config::{PlantConfig, TimingMode};
use shared_types::Scenario;

/// The run contract of `scenario` (after any `--period` / `--duration` override); fails only if
/// iceoryx2 cannot make a node (the namespace is read from one).
pub fn contract(scenario: &Scenario) -> Result<Value, IpcError> {
    let plant = build_plant(scenario);
    let mode = match scenario.run.mode {
        TimingMode::Lockstep => "lockstep",
        TimingMode::Realtime => "realtime",
    };
    let (root_path, prefix) = iceoryx2_namespace()?;
    let message = |type_name: &str, size: usize, alignment: usize| json!({ "type_name": type_name, "size": size, "alignment": alignment });
    Ok(json!({
        "scenario": scenario.name,
        // hexadecimal: a u64 does not survive JSON readers that parse numbers as doubles
        "fingerprint": format!("{:016x}", scenario.fingerprint()),
        "period": scenario.run.period,
        "substeps": scenario.run.substeps,
        "steps": scenario.steps(),
        "duration": scenario.run.duration,
        "mode": mode,
        "plant": scenario.plant.kind(),
        "state_names": plant.state_names(),
        "output_names": plant.output_names(),
        "input_names": plant.input_names(),
        "initial_state": plant.state(),
        // a URDF arm's base-frame gravity, so that a plant of another simulator can check its
        // own model's against it (its model file may say otherwise)
        "gravity": match &scenario.plant {
            PlantConfig::Urdf(cfg) => json!(cfg.gravity),
            _ => Value::Null,
        },
        "messages": {
            "schema_version": SCHEMA_VERSION,
            "state": message(state_type_name(), size_of::<StateMsg>(), align_of::<StateMsg>()),
            "command": message(
                command_type_name(),
                size_of::<CommandMsg>(),
                align_of::<CommandMsg>()
            ),
            "max_state_dim": MAX_STATE_DIM,
            "max_input_dim": MAX_INPUT_DIM,
            "max_diag": MAX_DIAG,
        },
        "iceoryx2": { "root_path": root_path, "prefix": prefix },
    }))
}

#[cfg(test)]
mod tests {
    use super::contract;
    use shared_types::Scenario;

    #[test]
    fn the_contract_of_ex4_3_1_names_what_the_states_carry() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios/ex4_3_1_two_layer_nn.toml");
        let s = Scenario::load(&path).unwrap();
        let c = contract(&s).unwrap();
        assert_eq!(c["fingerprint"], format!("{:016x}", s.fingerprint()));
        assert_eq!(c["period"], s.run.period);
        assert_eq!(c["steps"], s.steps());
        assert_eq!(
            c["state_names"],
            serde_json::json!(["q1", "q2", "dq1", "dq2"])
        );
        assert_eq!(c["input_names"], serde_json::json!(["tau1", "tau2"]));
        assert_eq!(c["initial_state"].as_array().unwrap().len(), 4);
        assert_eq!(c["messages"]["state"]["type_name"], "nncontrol.StateMsg.v3");
        assert_eq!(c["messages"]["state"]["size"], 264);
        assert_eq!(
            c["messages"]["command"]["type_name"],
            "nncontrol.CommandMsg.v3"
        );
        assert_eq!(c["messages"]["command"]["size"], 176);
        // the closed-form arm has no gravity vector of its own
        assert!(c["gravity"].is_null());
        assert!(c["iceoryx2"]["root_path"]
            .as_str()
            .unwrap()
            .starts_with('/'));
    }
}
