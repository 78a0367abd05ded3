//! One TLS handshake with an agent before zenoh connects, to tell a refusal from silence:
//! zenoh retries a failed handshake until its connect timeout and reports only that time
//! ran out, so a run with a certificate the agent does not trust (or an agent the run's
//! authority did not sign) would wait the whole start-up timeout to learn nothing. The
//! handshake here is the one zenoh's TLS link makes (rustls, the same authority, the same
//! certificate and the agent's name checked), and what it learns is decisive only when
//! one side refused the other; anything else (nobody listening yet, a slow answer) is left
//! to zenoh's connect and its retries.

use std::io::{ErrorKind, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rustls::pki_types::pem::PemObject;
use rustls::pki_types::{CertificateDer, PrivateKeyDer, ServerName};

use crate::LinkTls;

/// What one handshake with an agent found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Handshake {
    /// Both sides accepted each other.
    Accepted,
    /// The agent refused this side's certificate (its alert).
    RefusedByAgent(String),
    /// This side refused the agent's certificate: not of the run's authority, or not made
    /// for the address connected to.
    AgentNotTrusted(String),
    /// Nothing decisive: nobody answered, or not in time (zenoh's connect goes on).
    Inconclusive(String),
}

/// The TLS files cannot be read: the caller's error, found before any connection.
#[derive(Debug, thiserror::Error)]
#[error("TLS file {path}: {why}")]
pub struct ProbeFileError {
    pub path: std::path::PathBuf,
    pub why: String,
}

/// Shakes hands once with the agent at `address` (`HOST:PORT` of a `tls/` locator), as
/// zenoh will, within `timeout`.
pub fn handshake(
    address: &str,
    tls: &LinkTls,
    timeout: Duration,
) -> Result<Handshake, ProbeFileError> {
    let config = client_config(tls)?;
    let host = host_of(address);
    let Ok(name) = ServerName::try_from(host.to_string()) else {
        return Ok(Handshake::Inconclusive(format!(
            "'{host}' is not a name TLS checks"
        )));
    };
    let Some(socket) = address
        .to_socket_addrs()
        .ok()
        .and_then(|mut addresses| addresses.next())
    else {
        return Ok(Handshake::Inconclusive(format!(
            "'{address}' does not resolve"
        )));
    };
    Ok(shake(socket, name, config, timeout))
}

fn shake(
    socket: SocketAddr,
    name: ServerName<'static>,
    config: Arc<rustls::ClientConfig>,
    timeout: Duration,
) -> Handshake {
    let deadline = Instant::now() + timeout;
    let mut stream = match TcpStream::connect_timeout(&socket, timeout) {
        Ok(s) => s,
        Err(e) => return Handshake::Inconclusive(format!("connecting: {e}")),
    };
    let mut connection = match rustls::ClientConnection::new(config, name) {
        Ok(c) => c,
        Err(e) => return Handshake::Inconclusive(format!("TLS: {e}")),
    };
    let bounded = |stream: &TcpStream| {
        let left = deadline.saturating_duration_since(Instant::now());
        !left.is_zero() && stream.set_read_timeout(Some(left)).is_ok()
    };
    while connection.is_handshaking() {
        if !bounded(&stream) {
            return Handshake::Inconclusive("no handshake in time".into());
        }
        if let Err(e) = connection.complete_io(&mut stream) {
            let tls = e.get_ref().and_then(|i| i.downcast_ref::<rustls::Error>());
            return match tls {
                Some(tls) => judged(tls),
                None => Handshake::Inconclusive(e.to_string()),
            };
        }
    }
    // Under TLS 1.3 the agent checks this side's certificate once this side is done, and
    // answers with an alert or a session ticket.
    while connection.tls13_tickets_received() == 0 {
        if !bounded(&stream) {
            return Handshake::Inconclusive("no word from the agent after the handshake".into());
        }
        match connection.read_tls(&mut stream) {
            Ok(0) => return Handshake::Inconclusive("the agent closed the connection".into()),
            Ok(_) => {
                if let Err(e) = connection.process_new_packets() {
                    return judged(&e);
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return Handshake::Inconclusive(
                    "no word from the agent after the handshake".into(),
                );
            }
            Err(e) => return Handshake::Inconclusive(format!("reading: {e}")),
        }
    }
    connection.send_close_notify();
    let _ = connection.write_tls(&mut stream);
    let _ = stream.flush();
    Handshake::Accepted
}

/// What a failed handshake means.
fn judged(e: &rustls::Error) -> Handshake {
    match e {
        rustls::Error::AlertReceived(alert) => {
            Handshake::RefusedByAgent(format!("it answered with the alert {alert:?}"))
        }
        rustls::Error::InvalidCertificate(why) => Handshake::AgentNotTrusted(format!("{why:?}")),
        other => Handshake::Inconclusive(format!("TLS: {other}")),
    }
}

/// `HOST` of `HOST:PORT` (`[v6]:PORT` too).
fn host_of(address: &str) -> &str {
    let host = address.rsplit_once(':').map_or(address, |(h, _)| h);
    host.trim_start_matches('[').trim_end_matches(']')
}

/// The crypto of zenoh's TLS link: ring (deprecated in rustls for its want of
/// post-quantum key exchange, and still what zenoh installs), TLS 1.3 only as there.
#[allow(deprecated)]
fn provider() -> Arc<rustls::crypto::CryptoProvider> {
    Arc::new(rustls::crypto::ring::default_provider())
}

fn client_config(tls: &LinkTls) -> Result<Arc<rustls::ClientConfig>, ProbeFileError> {
    let unreadable = |path: &Path, why: String| ProbeFileError {
        path: path.to_path_buf(),
        why,
    };
    let mut roots = rustls::RootCertStore::empty();
    for ca in
        CertificateDer::pem_file_iter(&tls.ca).map_err(|e| unreadable(&tls.ca, e.to_string()))?
    {
        let ca = ca.map_err(|e| unreadable(&tls.ca, e.to_string()))?;
        roots
            .add(ca)
            .map_err(|e| unreadable(&tls.ca, e.to_string()))?;
    }
    let chain = CertificateDer::pem_file_iter(&tls.certificate)
        .map_err(|e| unreadable(&tls.certificate, e.to_string()))?
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| unreadable(&tls.certificate, e.to_string()))?;
    let key =
        PrivateKeyDer::from_pem_file(&tls.key).map_err(|e| unreadable(&tls.key, e.to_string()))?;
    let config = rustls::ClientConfig::builder_with_provider(provider())
        .with_protocol_versions(&[&rustls::version::TLS13])
        .map_err(|e| unreadable(&tls.ca, e.to_string()))?
        .with_root_certificates(roots)
        .with_client_auth_cert(chain, key)
        .map_err(|e| unreadable(&tls.certificate, e.to_string()))?;
    Ok(Arc::new(config))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_of_an_address() {
        assert_eq!(host_of("192.0.2.7:7447"), "192.0.2.7");
        assert_eq!(host_of("[2001:db8::1]:7447"), "2001:db8::1");
        assert_eq!(host_of("agent1.lab:7447"), "agent1.lab");
    }

    #[test]
    fn nobody_listening_is_not_a_refusal() {
        // A port of this machine nobody listens on (bound, then let go).
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map(|a| a.port())
            .expect("a free port");
        let config = Arc::new(
            rustls::ClientConfig::builder_with_provider(provider())
                .with_protocol_versions(&[&rustls::version::TLS13])
                .expect("versions")
                .with_root_certificates(rustls::RootCertStore::empty())
                .with_no_client_auth(),
        );
        let socket: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
        let name = ServerName::try_from("127.0.0.1".to_string()).unwrap();
        assert!(matches!(
            shake(socket, name, config, Duration::from_secs(2)),
            Handshake::Inconclusive(_)
        ));
    }
}
