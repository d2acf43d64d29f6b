//! Scenario text: parsed and validated, or refused with the field named; whatever is accepted
//! plans one replan from its start without a panic (validation checks what the planner needs).
#![no_main]

use cldnav::planner::{Planner, Snapshot, WarmStart};
use cldnav::scenario::{Scenario, ScenarioError};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match Scenario::from_toml(text) {
        Ok(sc) => {
            let m = &sc.mission;
            let ledger = m.empty_ledger();
            let state = sc.start_state();
            let snap = Snapshot::new(state, &sc.obstacles, m, &ledger);
            let _ = Planner::new().plan(&snap, &mut WarmStart::default());
        }
        Err(ScenarioError::Invalid { field, .. }) => assert!(!field.is_empty()),
        Err(_) => {}
    }
});
