//! The bench across machines: its samples over [zenoh](https://zenoh.io).
//!
//! A component on another host is run there by an `orchestrator agent`; between the two machines its samples travel as zenoh payloads holding exactly the bytes they have in
//! shared memory (`docs/PROTOCOL.md`), header, alive counter and CRC included, so that the
//! far side checks them as a local reader does.
//!
//! * [`wire`]: a sample as bytes and back, refused when its CRC or length is wrong;
//! * [`link`]: a zenoh session over TCP or mutual TLS, with publishers and subscribers
//!   of those bytes, and presences that tell when the other side or the link is gone;
//!   zenoh's types stay inside this crate;
//! * [`remote`]: the messages between a run and an agent;
//! * [`floor`]: zenoh's own round-trip time over a link, the floor a remote hand-off is
//!   measured against;
//! * [`pki`]: the certificate authority and the agent's and a run's certificates that
//!   `orchestrator agent --init` makes for mutual TLS;
//! * [`probe`]: one TLS handshake with an agent before zenoh connects, which tells a
//!   refused certificate from silence.

mod error;
pub mod floor;
pub mod link;
pub mod pki;
pub mod probe;
pub mod remote;
pub mod wire;

pub use error::NetError;
pub use link::{
    Link, LinkConfig, LinkTls, Presence, Receiver, Request, Requests, Seen, Sender, Watch,
};
pub use pki::PkiError;
