//! `cldnav bench ipc`: the raw round trip of the plan type between two processes over iceoryx2,
//! woken by events (as the daemon and the client are) and by busy polling, for comparison.
//!
//! The parent publishes a loaned `PlanSample` written in place on `<prefix>/plan` and notifies
//! `<prefix>/plan-ready`; the echo process (the same binary, started by [`measure`] with
//! `--echo <prefix>`) takes it and answers with a loaned `PlanSample` on `<prefix>/echo` carrying
//! the same sequence number. Each side writes only the fields it changes: no copy of the payload
//! is made.

use std::time::{Duration, Instant};

use cldnav_schema::services::{self, Service};
use cldnav_schema::PlanSample;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use crate::stats::quantile;

/// Warm-up round trips before timing starts (the echo process may still be starting).
const WARM_UP: usize = 50;

/// Why a round-trip measurement or the echo side failed.
#[derive(Debug, thiserror::Error)]
pub enum IpcBenchError {
    /// An iceoryx2 operation failed (node, service, port, loan, send, receive or wait).
    #[error("iceoryx2: {step}")]
    Ipc {
        /// What was being done.
        step: &'static str,
        /// iceoryx2's (or the schema crate's) error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The echo process could not be started.
    #[error("starting the echo process")]
    Spawn(#[source] std::io::Error),
    /// Timed round trips that got no answer.
    #[error("{lost} round trips got no answer within 1 s")]
    Unanswered {
        /// How many.
        lost: usize,
    },
}

/// Wraps an iceoryx2 error with the step that failed.
fn ipc<E: std::error::Error + Send + Sync + 'static>(step: &'static str) -> impl FnOnce(E) -> IpcBenchError {
    move |e| IpcBenchError::Ipc { step, source: Box::new(e) }
}

type Publisher = iceoryx2::port::publisher::Publisher<ipc::Service, PlanSample, ()>;
type Subscriber = iceoryx2::port::subscriber::Subscriber<ipc::Service, PlanSample, ()>;

fn echo_service(
    node: &Node<ipc::Service>,
    prefix: &str,
) -> Result<PortFactory<ipc::Service, PlanSample, ()>, IpcBenchError> {
    let name: ServiceName = format!("{prefix}/echo").as_str().try_into().map_err(ipc("echo service name"))?;
    node.service_builder(&name)
        .publish_subscribe::<PlanSample>()
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(4)
        .history_size(1)
        .open_or_create()
        .map_err(ipc("opening the echo service"))
}

fn echo_event(
    node: &Node<ipc::Service>,
    prefix: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, IpcBenchError> {
    let name: ServiceName = format!("{prefix}/echo-ready").as_str().try_into().map_err(ipc("echo event name"))?;
    node.service_builder(&name).event().open_or_create().map_err(ipc("opening the echo event"))
}

fn loan_plan(
    publisher: &Publisher,
) -> Result<iceoryx2::sample_mut::SampleMut<ipc::Service, PlanSample, ()>, IpcBenchError> {
    let mut loan = publisher.loan_uninit().map_err(ipc("loaning a plan sample"))?;
    // SAFETY: placement_default initialises every field of the loaned sample in place.
    Ok(unsafe {
        PlanSample::placement_default(loan.payload_mut().as_mut_ptr());
        loan.assume_init()
    })
}

fn node() -> Result<Node<ipc::Service>, IpcBenchError> {
    NodeBuilder::new().create::<ipc::Service>().map_err(ipc("creating the node"))
}

/// The echo side: answers every plan sample until `rounds` answers were sent or 60 s passed.
pub fn echo(prefix: &str, rounds: usize, busy: bool) -> Result<(), IpcBenchError> {
    let node = node()?;
    let sub = services::plan(&node, prefix)
        .map_err(ipc("opening the plan service"))?
        .subscriber_builder()
        .create()
        .map_err(ipc("creating the plan subscriber"))?;
    let ready = services::event(&node, prefix, Service::PlanReady)
        .map_err(ipc("opening the plan-ready event"))?
        .listener_builder()
        .create()
        .map_err(ipc("creating the plan-ready listener"))?;
    let publisher =
        echo_service(&node, prefix)?.publisher_builder().create().map_err(ipc("creating the echo publisher"))?;
    let notifier = echo_event(&node, prefix)?.notifier_builder().create().map_err(ipc("creating the echo notifier"))?;
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut answered = 0;
    while answered < rounds && Instant::now() < deadline {
        if !busy {
            ready.timed_wait(|_| {}, Duration::from_millis(100)).map_err(ipc("waiting for plan-ready"))?;
        }
        while let Some(s) = sub.receive().map_err(ipc("receiving a plan"))? {
            let mut out = loan_plan(&publisher)?;
            out.payload_mut().sequence = s.sequence;
            out.send().map_err(ipc("sending the echo"))?;
            if !busy {
                notifier.notify().map_err(ipc("notifying echo-ready"))?;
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

/// The measuring side's ports.
struct Ports {
    publisher: Publisher,
    notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
    sub: Subscriber,
    listener: iceoryx2::port::listener::Listener<ipc::Service>,
}

impl Ports {
    fn open(node: &Node<ipc::Service>, prefix: &str) -> Result<Self, IpcBenchError> {
        let publisher = services::plan(node, prefix)
            .map_err(ipc("opening the plan service"))?
            .publisher_builder()
            .create()
            .map_err(ipc("creating the plan publisher"))?;
        let notifier = services::event(node, prefix, Service::PlanReady)
            .map_err(ipc("opening the plan-ready event"))?
            .notifier_builder()
            .create()
            .map_err(ipc("creating the plan-ready notifier"))?;
        let sub =
            echo_service(node, prefix)?.subscriber_builder().create().map_err(ipc("creating the echo subscriber"))?;
        let listener =
            echo_event(node, prefix)?.listener_builder().create().map_err(ipc("creating the echo listener"))?;
        Ok(Self { publisher, notifier, sub, listener })
    }

    /// One round trip of sequence number `sequence`: whether the answer came within 1 s.
    fn round_trip(&self, sequence: u64, busy: bool, started: Instant) -> Result<bool, IpcBenchError> {
        let mut s = loan_plan(&self.publisher)?;
        s.payload_mut().sequence = sequence;
        s.send().map_err(ipc("sending a plan"))?;
        if !busy {
            self.notifier.notify().map_err(ipc("notifying plan-ready"))?;
        }
        let deadline = started + Duration::from_secs(1);
        let mut done = false;
        while !done && Instant::now() < deadline {
            if !busy {
                self.listener.timed_wait(|_| {}, Duration::from_millis(50)).map_err(ipc("waiting for echo-ready"))?;
            }
            while let Some(r) = self.sub.receive().map_err(ipc("receiving the echo"))? {
                if r.sequence == sequence {
                    done = true;
                }
            }
        }
        Ok(done)
    }
}

/// The measuring side: spawns `program <echo_args> --echo <prefix> --rounds <n> [--busy]` (the
/// binary's echo mode; `echo_args` select its subcommand) and times `rounds` round trips after
/// 50 warm-up rounds.
pub fn measure(
    program: &std::path::Path,
    echo_args: &[&str],
    rounds: usize,
    busy: bool,
) -> Result<RoundTrip, IpcBenchError> {
    let prefix = format!("cldnav-bench-ipc-{}-{}", std::process::id(), u8::from(busy));
    let node = node()?;
    let ports = Ports::open(&node, &prefix)?;
    let total = rounds + WARM_UP;
    let mut args: Vec<String> = echo_args.iter().map(|a| a.to_string()).collect();
    args.extend(["--echo".into(), prefix.clone(), "--rounds".into(), total.to_string()]);
    if busy {
        args.push("--busy".into());
    }
    let mut child = std::process::Command::new(program).args(&args).spawn().map_err(IpcBenchError::Spawn)?;
    let mut times = Vec::with_capacity(rounds);
    let mut lost = 0;
    for i in 0..total as u64 {
        let t = Instant::now();
        if !ports.round_trip(i + 1, busy, t)? {
            // The echo process may still be starting during the warm-up rounds.
            lost += usize::from(i >= WARM_UP as u64);
            continue;
        }
        if i >= WARM_UP as u64 {
            times.push(t.elapsed().as_secs_f64() * 1e6);
        }
    }
    let _ = child.wait();
    if lost > 0 {
        return Err(IpcBenchError::Unanswered { lost });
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The step that failed is the message; iceoryx2's error stays reachable as the source.
    #[test]
    fn an_ipc_error_names_its_step_and_keeps_its_cause() {
        let cause = std::io::Error::other("no shared memory");
        let e = ipc("creating the node")(cause);
        assert_eq!(e.to_string(), "iceoryx2: creating the node");
        let source = std::error::Error::source(&e).map(ToString::to_string);
        assert_eq!(source.as_deref(), Some("no shared memory"));
        assert_eq!(IpcBenchError::Unanswered { lost: 3 }.to_string(), "3 round trips got no answer within 1 s");
    }
}
