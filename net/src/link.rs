//! A zenoh session between the orchestrator and an agent, and the publishers and
//! subscribers of sample bytes on it. The session is a peer that listens and connects only
//! where it is told: no multicast scouting, no gossip, no default listener on every
//! interface.

use std::path::PathBuf;
use std::time::Duration;

use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

use crate::NetError;

/// The files of one side of mutual TLS (PEM).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LinkTls {
    /// This side's certificate, shown to the other.
    pub certificate: PathBuf,
    pub key: PathBuf,
    /// The authority the other side's certificate must be signed by.
    pub ca: PathBuf,
}

/// Where a session listens and whom it connects to.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LinkConfig {
    /// zenoh locators to listen on (`tls/192.0.2.7:7447`); empty: none.
    pub listen: Vec<String>,
    /// zenoh locators to connect to; the session opens only once every one answered.
    pub connect: Vec<String>,
    /// How long opening may wait for `connect` to answer.
    pub connect_timeout: Duration,
    /// Mutual TLS for `tls/` locators.
    pub tls: Option<LinkTls>,
    /// How long a silent peer is kept before it counts as gone (zenoh's link lease; its
    /// default, 10 s, when zero). A lost link or a killed peer is noticed within it.
    pub lease: Duration,
}

/// An open session (a handle: clones share it).
#[derive(Clone)]
pub struct Link {
    session: zenoh::Session,
}

/// Publishes sample bytes on one key.
pub struct Sender {
    publisher: zenoh::pubsub::Publisher<'static>,
}

/// This side's presence on a key, for [`Link::watch`] on the other; withdrawn when
/// dropped, and by zenoh when this side's link goes.
pub struct Presence {
    _token: zenoh::liveliness::LivelinessToken,
}

/// What a [`Link::watch`] saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Seen {
    /// The presence appeared (or was there when the watch began).
    Came,
    /// It was withdrawn, or its side's link was lost.
    Went,
}

/// The comings and goings of the presences on a key.
pub struct Watch {
    subscriber:
        zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
}

/// The requests made to a key this side answers (see [`Link::answer`]).
pub struct Requests {
    queryable: zenoh::query::Queryable<zenoh::handlers::FifoChannelHandler<zenoh::query::Query>>,
}

/// One request, to be answered once.
pub struct Request {
    query: zenoh::query::Query,
}

/// Receives the sample bytes published on one key, in order.
pub struct Receiver {
    subscriber:
        zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
}

impl LinkConfig {
    fn zenoh_config(&self) -> Result<zenoh::Config, NetError> {
        let mut config = zenoh::Config::default();
        let mut set = |key: &str, value: String| {
            config
                .insert_json5(key, &value)
                .map_err(|e| NetError::zenoh(format!("setting {key} = {value}"), e))
        };
        let json_list = |items: &[String]| -> String {
            let quoted: Vec<String> = items.iter().map(|s| json_string(s)).collect();
            format!("[{}]", quoted.join(","))
        };
        set("mode", json_string("peer"))?;
        set("listen/endpoints", json_list(&self.listen))?;
        set("connect/endpoints", json_list(&self.connect))?;
        if !self.connect.is_empty() {
            let ms = self.connect_timeout.as_millis().max(1);
            set("connect/timeout_ms", ms.to_string())?;
            set("connect/exit_on_failure", "true".into())?;
            // Retries soon, so that an agent that starts a moment late is found.
            set(
                "connect/retry",
                "{period_init_ms: 100, period_max_ms: 500, period_increase_factor: 2}".into(),
            )?;
        }
        if !self.lease.is_zero() {
            // zenoh sends 4 keep-alives per lease.
            let ms = self.lease.as_millis().max(4);
            set("transport/link/tx/lease", ms.to_string())?;
        }
        set("scouting/multicast/enabled", "false".into())?;
        set("scouting/gossip/enabled", "false".into())?;
        if let Some(tls) = &self.tls {
            for path in [&tls.certificate, &tls.key, &tls.ca] {
                if let Err(e) = std::fs::metadata(path) {
                    return Err(NetError::TlsFile {
                        path: path.clone(),
                        why: e.to_string(),
                    });
                }
            }
            let path = |p: &PathBuf| json_string(&p.display().to_string());
            set("transport/link/tls/root_ca_certificate", path(&tls.ca))?;
            set(
                "transport/link/tls/listen_certificate",
                path(&tls.certificate),
            )?;
            set("transport/link/tls/listen_private_key", path(&tls.key))?;
            set(
                "transport/link/tls/connect_certificate",
                path(&tls.certificate),
            )?;
            set("transport/link/tls/connect_private_key", path(&tls.key))?;
            set("transport/link/tls/enable_mtls", "true".into())?;
        }
        Ok(config)
    }
}

impl Link {
    /// Opens the session: listening where told, and connected to every `connect` locator
    /// within the config's timeout.
    pub fn open(config: &LinkConfig) -> Result<Link, NetError> {
        let zenoh_config = config.zenoh_config()?;
        let what = if config.connect.is_empty() {
            format!("listening on {}", config.listen.join(", "))
        } else {
            format!("connecting to {}", config.connect.join(", "))
        };
        let session = zenoh::open(zenoh_config)
            .wait()
            .map_err(|e| NetError::zenoh(what, e))?;
        Ok(Link { session })
    }

    /// A sender on `key`. Lockstep samples are small and each is awaited: they go out at
    /// once (express, no batching), at real-time priority, and block rather than drop when
    /// the link is congested.
    pub fn sender(&self, key: &str) -> Result<Sender, NetError> {
        let publisher = self
            .session
            .declare_publisher(key.to_string())
            .congestion_control(CongestionControl::Block)
            .priority(Priority::RealTime)
            .express(true)
            .wait()
            .map_err(|e| NetError::zenoh(format!("publisher on {key}"), e))?;
        Ok(Sender { publisher })
    }

    /// A receiver of what is published on `key` (from the moment it is made).
    pub fn receiver(&self, key: &str) -> Result<Receiver, NetError> {
        let subscriber = self
            .session
            .declare_subscriber(key.to_string())
            .wait()
            .map_err(|e| NetError::zenoh(format!("subscriber on {key}"), e))?;
        Ok(Receiver { subscriber })
    }

    /// Announces this side on `key` until the [`Presence`] is dropped.
    pub fn announce(&self, key: &str) -> Result<Presence, NetError> {
        let token = self
            .session
            .liveliness()
            .declare_token(key.to_string())
            .wait()
            .map_err(|e| NetError::zenoh(format!("presence on {key}"), e))?;
        Ok(Presence { _token: token })
    }

    /// Watches the presences on `key` (those already there are seen as they come).
    pub fn watch(&self, key: &str) -> Result<Watch, NetError> {
        let subscriber = self
            .session
            .liveliness()
            .declare_subscriber(key.to_string())
            .history(true)
            .wait()
            .map_err(|e| NetError::zenoh(format!("watch on {key}"), e))?;
        Ok(Watch { subscriber })
    }

    /// Asks whoever answers `key` (see [`Link::answer`]) with `payload`, waiting at most
    /// `timeout` for the answer; `None` when nobody answered (no one answers there yet,
    /// or the answer did not come in time).
    pub fn request(
        &self,
        key: &str,
        payload: &[u8],
        timeout: Duration,
    ) -> Result<Option<Vec<u8>>, NetError> {
        let replies = self
            .session
            .get(key.to_string())
            .payload(payload.to_vec())
            .timeout(timeout)
            .wait()
            .map_err(|e| NetError::zenoh(format!("request on {key}"), e))?;
        // The channel closes when the request is over: answered, timed out or unanswerable.
        let Ok(reply) = replies.recv() else {
            return Ok(None);
        };
        match reply.result() {
            Ok(sample) => Ok(Some(sample.payload().to_bytes().into_owned())),
            Err(e) => Err(NetError::zenoh(
                format!("request on {key}"),
                String::from_utf8_lossy(&e.payload().to_bytes()),
            )),
        }
    }

    /// Answers the requests made to `key` (see [`Requests::next`]).
    pub fn answer(&self, key: &str) -> Result<Requests, NetError> {
        let queryable = self
            .session
            .declare_queryable(key.to_string())
            .wait()
            .map_err(|e| NetError::zenoh(format!("answering on {key}"), e))?;
        Ok(Requests { queryable })
    }

    /// The zenoh ids of the peers this session is connected to.
    pub fn peers(&self) -> Vec<String> {
        self.session
            .info()
            .peers_zid()
            .wait()
            .map(|z| z.to_string())
            .collect()
    }

    /// Closes the session (its peers see it leave at once, not after the lease).
    pub fn close(self) -> Result<(), NetError> {
        self.session
            .close()
            .wait()
            .map_err(|e| NetError::zenoh("closing the session", e))
    }
}

impl Sender {
    pub fn send(&self, bytes: &[u8]) -> Result<(), NetError> {
        self.publisher
            .put(bytes.to_vec())
            .wait()
            .map_err(|e| NetError::zenoh(format!("put on {}", self.publisher.key_expr()), e))
    }
}

impl Sender {
    /// Whether a receiver on the other side is known to this one yet (a sample sent
    /// before would reach nobody).
    pub fn is_heard(&self) -> Result<bool, NetError> {
        self.publisher
            .matching_status()
            .wait()
            .map(|s| s.matching())
            .map_err(|e| NetError::zenoh(format!("receivers of {}", self.publisher.key_expr()), e))
    }
}

impl Requests {
    /// The next request, or `None` when none came within `timeout`.
    pub fn next(&self, timeout: Duration) -> Result<Option<Request>, NetError> {
        let query = self.queryable.recv_timeout(timeout).map_err(|e| {
            NetError::zenoh(format!("requests on {}", self.queryable.key_expr()), e)
        })?;
        Ok(query.map(|query| Request { query }))
    }
}

impl Request {
    /// What was asked.
    pub fn payload(&self) -> Vec<u8> {
        self.query
            .payload()
            .map(|p| p.to_bytes().into_owned())
            .unwrap_or_default()
    }

    /// Answers it (the asker may have given up meanwhile: then nobody hears).
    pub fn answer(self, bytes: &[u8]) -> Result<(), NetError> {
        let key = self.query.key_expr().clone();
        self.query
            .reply(key.clone(), bytes.to_vec())
            .wait()
            .map_err(|e| NetError::zenoh(format!("answer on {key}"), e))
    }
}

impl Watch {
    /// The next coming or going, or `None` when none happened within `timeout`.
    pub fn next(&self, timeout: Duration) -> Result<Option<Seen>, NetError> {
        let sample = self
            .subscriber
            .recv_timeout(timeout)
            .map_err(|e| NetError::zenoh(format!("watching {}", self.subscriber.key_expr()), e))?;
        Ok(sample.map(|s| match s.kind() {
            zenoh::sample::SampleKind::Put => Seen::Came,
            zenoh::sample::SampleKind::Delete => Seen::Went,
        }))
    }
}

impl Receiver {
    /// The next payload, or `None` when none came within `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<Vec<u8>>, NetError> {
        let sample = self.subscriber.recv_timeout(timeout).map_err(|e| {
            NetError::zenoh(format!("receiving on {}", self.subscriber.key_expr()), e)
        })?;
        Ok(sample.map(|s| s.payload().to_bytes().into_owned()))
    }
}

/// `text` as a JSON string literal.
fn json_string(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 2);
    out.push('"');
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
