//! `cldnav bench-ipc`: the raw round trip of the plan type between two processes over iceoryx2,
//! woken by events (as the daemon and the client are) and by busy polling, for comparison.
//!
//! The parent publishes a loaned `PlanSample` written in place on `<prefix>/plan` and notifies
//! `<prefix>/plan-ready`; the echo process (this binary, `bench-ipc --echo <prefix>`) takes it and
//! answers with a loaned `PlanSample` on `<prefix>/echo` carrying the same sequence number. Each
//! side writes only the fields it changes: no copy of the payload is made.

use std::time::{Duration, Instant};

use cldnav_schema::services::{self, Service};
use cldnav_schema::PlanSample;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use crate::stats::quantile;

fn echo_service(node: &Node<ipc::Service>, prefix: &str) -> Result<PortFactory<ipc::Service, PlanSample, ()>, String> {
    let name: ServiceName = format!("{prefix}/echo").as_str().try_into().map_err(|e| format!("{e:?}"))?;
    node.service_builder(&name)
        .publish_subscribe::<PlanSample>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(4)
        .history_size(1)
        .open_or_create()
        .map_err(|e| format!("{e:?}"))
}

fn echo_event(
    node: &Node<ipc::Service>,
    prefix: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, String> {
    let name: ServiceName = format!("{prefix}/echo-ready").as_str().try_into().map_err(|e| format!("{e:?}"))?;
    node.service_builder(&name).event().open_or_create().map_err(|e| format!("{e:?}"))
}

fn loan_plan(
    publisher: &iceoryx2::port::publisher::Publisher<ipc::Service, PlanSample, ()>,
) -> Result<iceoryx2::sample_mut::SampleMut<ipc::Service, PlanSample, ()>, String> {
    let mut loan = publisher.loan_uninit().map_err(|e| format!("{e:?}"))?;
    // SAFETY: placement_default initialises every field of the loaned sample in place.
    Ok(unsafe {
        PlanSample::placement_default(loan.payload_mut().as_mut_ptr());
        loan.assume_init()
    })
}

/// The echo side: answers every plan sample until `rounds` answers were sent or 30 s passed.
pub fn echo(prefix: &str, rounds: usize, busy: bool) -> Result<(), String> {
    let node = NodeBuilder::new().create::<ipc::Service>().map_err(|e| format!("{e:?}"))?;
    let sub = services::plan(&node, prefix)
        .map_err(|e| e.to_string())?
        .subscriber_builder()
        .create()
        .map_err(|e| format!("{e:?}"))?;
    let ready = services::event(&node, prefix, Service::PlanReady)
        .map_err(|e| e.to_string())?
        .listener_builder()
        .create()
        .map_err(|e| format!("{e:?}"))?;
    let publisher = echo_service(&node, prefix)?.publisher_builder().create().map_err(|e| format!("{e:?}"))?;
    let notifier = echo_event(&node, prefix)?.notifier_builder().create().map_err(|e| format!("{e:?}"))?;
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut answered = 0;
    while answered < rounds && Instant::now() < deadline {
        if !busy {
            ready.timed_wait(|_| {}, Duration::from_millis(100)).map_err(|e| format!("{e:?}"))?;
        }
        while let Some(s) = sub.receive().map_err(|e| format!("{e:?}"))? {
            let mut out = loan_plan(&publisher)?;
            out.payload_mut().sequence = s.sequence;
            out.send().map_err(|e| format!("{e:?}"))?;
            if !busy {
                notifier.notify().map_err(|e| format!("{e:?}"))?;
            }
            answered += 1;
        }
    }
    Ok(())
}

/// Round-trip percentiles, microseconds.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RoundTrip {
    /// How the sides wake up: "event" or "busy-poll".
    pub mode: &'static str,
    /// Round trips measured.
    pub rounds: usize,
    /// Size of the plan type, bytes.
    pub payload_bytes: usize,
    /// Median, microseconds.
    pub p50_us: f64,
    /// 99th percentile, microseconds.
    pub p99_us: f64,
    /// Slowest, microseconds.
    pub max_us: f64,
}

/// The measuring side: spawns `exe bench-ipc --echo <prefix> [--busy]` and times `rounds`
/// round trips after 50 warm-up rounds.
pub fn measure(exe: &std::path::Path, rounds: usize, busy: bool) -> Result<RoundTrip, String> {
    let prefix = format!("cldnav-bench-ipc-{}-{}", std::process::id(), u8::from(busy));
    let node = NodeBuilder::new().create::<ipc::Service>().map_err(|e| format!("{e:?}"))?;
    let publisher = services::plan(&node, &prefix)
        .map_err(|e| e.to_string())?
        .publisher_builder()
        .create()
        .map_err(|e| format!("{e:?}"))?;
    let notifier = services::event(&node, &prefix, Service::PlanReady)
        .map_err(|e| e.to_string())?
        .notifier_builder()
        .create()
        .map_err(|e| format!("{e:?}"))?;
    let sub = echo_service(&node, &prefix)?.subscriber_builder().create().map_err(|e| format!("{e:?}"))?;
    let listener = echo_event(&node, &prefix)?.listener_builder().create().map_err(|e| format!("{e:?}"))?;
    let total = rounds + 50;
    let mut args = vec!["bench-ipc".to_string(), "--echo".into(), prefix.clone(), "--rounds".into(), total.to_string()];
    if busy {
        args.push("--busy".into());
    }
    let mut child = std::process::Command::new(exe).args(&args).spawn().map_err(|e| e.to_string())?;
    let mut times = Vec::with_capacity(rounds);
    let mut lost = 0;
    for i in 0..total as u64 {
        let t = Instant::now();
        let mut s = loan_plan(&publisher)?;
        s.payload_mut().sequence = i + 1;
        s.send().map_err(|e| format!("{e:?}"))?;
        if !busy {
            notifier.notify().map_err(|e| format!("{e:?}"))?;
        }
        let deadline = t + Duration::from_secs(1);
        let mut done = false;
        while !done && Instant::now() < deadline {
            if !busy {
                listener.timed_wait(|_| {}, Duration::from_millis(50)).map_err(|e| format!("{e:?}"))?;
            }
            while let Some(r) = sub.receive().map_err(|e| format!("{e:?}"))? {
                if r.sequence == i + 1 {
                    done = true;
                }
            }
        }
        if !done {
            // The echo process may still be starting during the warm-up rounds.
            lost += usize::from(i >= 50);
            continue;
        }
        if i >= 50 {
            times.push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    let _ = child.wait();
    if lost > 0 {
        return Err(format!("{lost} round trips got no answer within 1 s"));
    }
    Ok(RoundTrip {
        mode: if busy { "busy-poll" } else { "event" },
        rounds: times.len(),
        payload_bytes: std::mem::size_of::<PlanSample>(),
        p50_us: quantile(&mut times, 0.5),
        p99_us: quantile(&mut times, 0.99),
        max_us: quantile(&mut times, 1.0),
    })
}
