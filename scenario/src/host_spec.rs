//! Another machine of a run, as its `[hosts.NAME]` table gives it: where its agent
//! listens and the run's side of mutual TLS. Plain data of its own (no other module of
//! the crate), so that what reads a config and what describes a kind can both name it.

/// `[hosts.NAME]`: another machine, where an `orchestrator agent` listens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostSpec {
    pub name: String,
    /// Where its agent listens.
    pub endpoint: Locator,
    /// The run's side of mutual TLS; `Some` exactly for a `tls/` endpoint.
    pub tls: Option<HostTls>,
}

/// The files of the run's side of mutual TLS with an agent (PEM, absolute or relative to
/// the working directory, as resolved against the config file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostTls {
    /// The run's certificate, shown to the agent.
    pub certificate: std::path::PathBuf,
    /// Its private key.
    pub key: std::path::PathBuf,
    /// The authority whose signature the agent's certificate must carry.
    pub ca: std::path::PathBuf,
}

/// A zenoh locator the bench links over: `tls/ADDRESS:PORT` or `tcp/ADDRESS:PORT`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Locator {
    pub protocol: LocatorProtocol,
    /// An IPv4 address, a bracketed IPv6 address (`[2001:db8::1]`) or a host name.
    pub address: String,
    pub port: u16,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LocatorProtocol {
    /// Plain TCP: neither authenticated nor encrypted (a closed lab network only).
    Tcp,
    /// TLS with mutual certificate authentication.
    Tls,
}

impl std::fmt::Display for Locator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let protocol = match self.protocol {
            LocatorProtocol::Tcp => "tcp",
            LocatorProtocol::Tls => "tls",
        };
        write!(f, "{protocol}/{}:{}", self.address, self.port)
    }
}
