//! MCAP trace bytes: read (up to the first damage, reported with its offset) and summarised,
//! never a panic or an allocation the file does not justify.
#![no_main]

use cldnav::trace::reader::read_bytes;
use cldnav::trace::summary::summarize;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(t) = read_bytes(data, "fuzz") {
        if let Some(d) = &t.damage {
            assert!((d.offset as usize) <= data.len());
        }
        let _ = summarize(&t);
    }
});
