//! The live view: the run's topics served over the Foxglove WebSocket protocol while it executes
//! (cargo feature `live`, on for the CLI and the Python wheel, off for the library by default).
//!
//! The server is the Foxglove SDK's (`foxglove::WebSocketServer`, subprotocol `foxglove.sdk.v1`)
//! on a context of its own, so nothing leaks into the SDK's global context. It advertises the same
//! topics, schemas and JSON messages as the MCAP log and broadcasts the simulated clock (capability
//! `time`), so Foxglove's playback bar follows the simulation. A client that lags or disconnects
//! only loses messages: the SDK queues a bounded backlog per client and never blocks the run.
use std::sync::Arc;

use foxglove::websocket::Capability;
use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use serde_json::Value;

use super::{schemas, topics};
use crate::Error;

/// Where the live view listens by default (Foxglove's own default connection).
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// A running live-view server with the run's channels.
pub struct LiveServer {
    // Keeps the channels' context alive as long as the server.
    _ctx: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    addr: String,
    state: Arc<RawChannel>,
    tf: Arc<RawChannel>,
    geometry: Arc<RawChannel>,
    events: Arc<RawChannel>,
    metrics: Arc<RawChannel>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer").field("addr", &self.addr).finish_non_exhaustive()
    }
}

/// Splits `HOST:PORT` (IPv6 as `[::1]:8765`); the error names the value.
pub fn parse_addr(addr: &str) -> Result<(String, u16), Error> {
    let bad = |why: &str| Error::Live { addr: addr.to_string(), message: why.to_string() };
    let (host, port) = addr.rsplit_once(':').ok_or_else(|| bad("expected HOST:PORT, e.g. 127.0.0.1:8765"))?;
    let port: u16 = port.parse().map_err(|_| bad("the port must be a number from 0 to 65535"))?;
    let host = host.strip_prefix('[').and_then(|h| h.strip_suffix(']')).unwrap_or(host);
    if host.is_empty() {
        return Err(bad("expected HOST:PORT, e.g. 127.0.0.1:8765"));
    }
    Ok((host.to_string(), port))
}

impl LiveServer {
    /// Starts serving on `addr` (`HOST:PORT`; port 0 picks a free one, see [`port`](Self::port)).
    /// A malformed address or a port in use is an [`Error::Live`] naming the address.
    pub fn start(addr: &str) -> Result<Self, Error> {
        let (host, port) = parse_addr(addr)?;
        let ctx = Context::new();
        let channel = |topic: &str, name: &str, schema: Value| -> Result<Arc<RawChannel>, Error> {
            let data = serde_json::to_vec(&schema).expect("schema serialises");
            ctx.channel_builder(topic)
                .message_encoding("json")
                .schema(Schema::new(name, "jsonschema", data))
                .build_raw()
                .map_err(|e| Error::Live { addr: addr.to_string(), message: e.to_string() })
        };
        let state = channel(topics::STATE, "rafsmc.ArmState", schemas::arm_state())?;
        let tf = channel(topics::TF, "foxglove.FrameTransforms", schemas::frame_transforms())?;
        let geometry = channel(topics::GEOMETRY, "foxglove.SceneUpdate", schemas::scene_update())?;
        let events = channel(topics::EVENTS, "foxglove.Log", schemas::log())?;
        let metrics = channel(topics::METRICS, "rafsmc.Metrics", schemas::metrics())?;
        let server = WebSocketServer::new()
            .name(concat!("rafsmc ", env!("CARGO_PKG_VERSION")))
            .context(&ctx)
            .bind(host, port)
            .capabilities([Capability::Time])
            .start_blocking()
            .map_err(|e| match e {
                // A port in use or an address not on this machine: the OS's word, with the address.
                foxglove::FoxgloveError::Bind(source) => {
                    Error::Io { path: format!("live view on {addr}"), source }
                }
                e => Error::Live { addr: addr.to_string(), message: e.to_string() },
            })?;
        Ok(LiveServer {
            _ctx: ctx,
            server: Some(server),
            addr: addr.to_string(),
            state,
            tf,
            geometry,
            events,
            metrics,
        })
    }

    /// The port it listens on (the chosen one when started with port 0).
    pub fn port(&self) -> u16 {
        self.server.as_ref().map_or(0, |s| s.port())
    }

    fn send(channel: &RawChannel, ns: u64, data: &[u8]) {
        channel.log_with_meta(data, PartialMetadata { log_time: Some(ns) });
    }

    /// One sample's `/arm/state` and `/tf`, then the simulated clock.
    pub(crate) fn sample(&self, ns: u64, state: &[u8], tf: &[u8]) {
        Self::send(&self.state, ns, state);
        Self::send(&self.tf, ns, tf);
        if let Some(s) = &self.server {
            s.broadcast_time(ns);
        }
    }

    /// The link geometry (sent at the start and again every chunk, for clients that join late).
    pub(crate) fn geometry(&self, ns: u64, data: &[u8]) {
        Self::send(&self.geometry, ns, data);
    }

    /// An `/events` message.
    pub(crate) fn event(&self, ns: u64, data: &[u8]) {
        Self::send(&self.events, ns, data);
    }

    /// The `/arm/metrics` message.
    pub(crate) fn metrics(&self, ns: u64, data: &[u8]) {
        Self::send(&self.metrics, ns, data);
    }

    /// Stops the server, letting connected clients receive what was queued.
    pub fn stop(mut self) {
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }
}
