//! The loop's one wait: until odometry, a scan, a goal, a path or tracked obstacles come on DDS,
//! or the daemon signals a plan, whichever is first, or a deadline.
//!
//! One epoll (mio) over every source. iceoryx2's timed wait on the plan-ready event alone was
//! not enough: its timeout has the kernel's socket-timeout granularity (a 1 ms wait took 8 or
//! 12 ms on these machines), so odometry waited up to that long before the loop took it.

use std::os::fd::AsRawFd;
use std::time::Duration;

use cldnav_client::Client;
use mio::unix::SourceFd;
use mio::{Events, Interest, Poll, Token};
use tracing::warn;

use crate::ros_ports::Ports;

/// What the loop waits on.
pub(super) struct Wake {
    poll: Poll,
    events: Events,
    failed: bool,
}

impl Wake {
    /// A wait on the subscriptions of `ports` and the plan-ready event of `client`.
    pub(super) fn new(ports: &mut Ports, client: &Client) -> std::io::Result<Self> {
        let poll = Poll::new()?;
        let r = poll.registry();
        r.register(&mut ports.odom, Token(0), Interest::READABLE)?;
        r.register(&mut ports.scan, Token(1), Interest::READABLE)?;
        r.register(&mut ports.goal, Token(2), Interest::READABLE)?;
        r.register(&mut ports.path, Token(3), Interest::READABLE)?;
        r.register(&mut ports.obstacles, Token(4), Interest::READABLE)?;
        r.register(&mut SourceFd(&client.plan_ready_fd().as_raw_fd()), Token(5), Interest::READABLE)?;
        Ok(Self { poll, events: Events::with_capacity(16), failed: false })
    }

    /// Waits until a source is ready or `timeout` has passed; a signal ends it early. Should
    /// the wait itself fail, it sleeps `timeout` (at most 1 ms), so that the loop goes on.
    pub(super) fn wait(&mut self, timeout: Duration) {
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => {
                if !std::mem::replace(&mut self.failed, true) {
                    warn!("the loop's wait failed ({e}): polling every millisecond");
                }
                std::thread::sleep(timeout.min(Duration::from_millis(1)));
            }
        }
    }
}
