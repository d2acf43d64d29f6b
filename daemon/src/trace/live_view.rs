//! `cldnav daemon --live ADDR`: the trace's scene and solve channels (and the configuration)
//! served to Foxglove over its WebSocket protocol while the daemon runs, by the `foxglove`
//! crate's server.
//!
//! Decisions:
//! - **Fed from the trace writer's thread, with the bytes it writes**: the solve thread never
//!   sees the viewer, and nothing is serialized twice. A message is handed over only while a
//!   viewer is subscribed to its channel (`RawChannel::has_sinks`), so with none connected the
//!   view costs a check per message.
//! - **Lossy, never blocking**: the server keeps a backlog of [`BACKLOG`] messages per viewer and
//!   drops the oldest when a viewer falls behind (the crate disconnects one that stays behind).
//!   The crate does not report those drops; what is counted here is every message handed over
//!   (`LiveStats`), which a viewer compares with what it received.
//! - **It listens only where told**: `--live` alone is `127.0.0.1:8765` (Foxglove's default
//!   connection); another address is the operator's explicit choice.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use foxglove::{ChannelBuilder, Context, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};

use super::foxglove::scene_update_schema;
use super::record::{TOPIC_CONFIG, TOPIC_SCENE, TOPIC_SOLVE};
use super::schema;

/// Messages the server buffers per viewer before it drops the oldest.
pub const BACKLOG: usize = 256;

/// The live view's default address: Foxglove's default connection, on loopback.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Why the live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveViewError {
    /// A channel's schema could not be made.
    #[error("the live view's schemas")]
    Schema(#[source] serde_json::Error),
    /// The server refused a channel or could not bind.
    #[error("serving on {addr}")]
    Server {
        /// The address.
        addr: SocketAddr,
        /// The crate's error.
        source: foxglove::FoxgloveError,
    },
}

/// How many messages were handed to the server, per channel.
#[derive(Debug, Default)]
pub struct LiveStats {
    /// Solve records.
    pub solves: AtomicU64,
    /// Scenes.
    pub scenes: AtomicU64,
    /// Configurations.
    pub configs: AtomicU64,
}

/// A running live view.
pub struct LiveView {
    server: Option<WebSocketServerHandle>,
    /// The channels' context, kept: the server advertises only the channels of a live context.
    _context: Arc<Context>,
    solve: Arc<RawChannel>,
    scene: Arc<RawChannel>,
    config: Arc<RawChannel>,
    /// What was handed over.
    pub stats: Arc<LiveStats>,
}

impl LiveView {
    /// Starts the server on `addr` with the three channels.
    pub fn start(addr: SocketAddr) -> Result<Self, LiveViewError> {
        let ctx = Context::new();
        let server_err = |source| LiveViewError::Server { addr, source };
        let channel = |topic: &str, name: &str, data: Vec<u8>| {
            ChannelBuilder::new(topic)
                .message_encoding("json")
                .schema(Schema::new(name, "jsonschema", data))
                .context(&ctx)
                .build_raw()
                .map_err(server_err)
        };
        let scene_schema = serde_json::to_vec(&scene_update_schema()).map_err(LiveViewError::Schema)?;
        let solve = channel(TOPIC_SOLVE, "cldnav.Solve", schema::solve().map_err(LiveViewError::Schema)?)?;
        let scene = channel(TOPIC_SCENE, "foxglove.SceneUpdate", scene_schema)?;
        let config = channel(TOPIC_CONFIG, "cldnav.Config", schema::config().map_err(LiveViewError::Schema)?)?;
        let server = WebSocketServer::new()
            .name(concat!("cldnav ", env!("CARGO_PKG_VERSION")))
            .bind(addr.ip().to_string(), addr.port())
            .message_backlog_size(BACKLOG)
            .context(&ctx)
            .start_blocking()
            .map_err(server_err)?;
        Ok(Self { server: Some(server), _context: ctx, solve, scene, config, stats: Arc::default() })
    }

    /// The port it listens on (the one asked for, or the one chosen for port 0).
    pub fn port(&self) -> u16 {
        self.server.as_ref().map_or(0, WebSocketServerHandle::port)
    }

    fn send(channel: &RawChannel, count: &AtomicU64, data: &[u8]) {
        if channel.has_sinks() {
            channel.log(data);
            count.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// A solve record's JSON, as written to the file.
    pub(crate) fn solve(&self, data: &[u8]) {
        Self::send(&self.solve, &self.stats.solves, data);
    }

    /// A scene's JSON.
    pub(crate) fn scene(&self, data: &[u8]) {
        Self::send(&self.scene, &self.stats.scenes, data);
    }

    /// A configuration's JSON.
    pub(crate) fn config(&self, data: &[u8]) {
        Self::send(&self.config, &self.stats.configs, data);
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }
}
