//! Scenario text: parsed and validated, or refused with the field named; whatever is accepted
//! plans one replan from its start without a panic (validation checks what the planner needs).
#![no_main]

use cldnav::model::learning::DataLedger;
use cldnav::planner::{Planner, RobotState, Snapshot, WarmStart};
use cldnav::scenario::{Scenario, ScenarioError};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match Scenario::from_toml(text) {
        Ok(sc) => {
            let m = &sc.mission;
            let ledger = DataLedger::new(m.sensors.len(), m.models.len());
            let state = RobotState { pose: sc.start, control: [0.0, 0.0], time_s: 0.0 };
            let snap = Snapshot { state, obstacles: &sc.obstacles, mission: m, ledger: &ledger };
            let _ = Planner::new().plan(&snap, &mut WarmStart::default());
        }
        Err(ScenarioError::Invalid { field, .. }) => assert!(!field.is_empty()),
        Err(_) => {}
    }
});
