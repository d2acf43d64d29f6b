//! The fits' CSV readers (channel samples against the factory scene's sensors, learning results,
//! then the learning fit): rows, or an error that names the line.
#![no_main]

use cldnav::fit::learning::fit_learning;
use cldnav::fit::samples::{parse_channel_samples, parse_learning_results};
use cldnav::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else { return };
    let text = String::from_utf8_lossy(rest);
    if which % 2 == 0 {
        let Ok(sc) = Scenario::load("factory") else { return };
        if let Err(e) = parse_channel_samples(&text, &sc.mission.sensors) {
            assert!(e.to_string().starts_with("line "));
        }
    } else {
        match parse_learning_results(&text) {
            Ok(rows) => {
                let _ = fit_learning(&rows);
            }
            Err(e) => assert!(e.to_string().starts_with("line ")),
        }
    }
});
