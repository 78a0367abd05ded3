//! The `[hosts.<name>]` tables: the other machines a run's components may live on, each
//! an `orchestrator agent` reached at a zenoh locator, and how the run authenticates to it.

use std::path::PathBuf;

use crate::context::{join, Context};
use crate::document::{Entry, Origin, Table};
use crate::host_spec::{HostSpec, HostTls, Locator, LocatorProtocol};

const ENDPOINT: &str = "endpoint";
const CERTIFICATE: &str = "certificate";
const KEY: &str = "key";
const CA: &str = "ca";
const KEYS: [&str; 4] = [ENDPOINT, CERTIFICATE, KEY, CA];

/// Reads every `[hosts.<name>]` table; a mistake is reported and the host left out.
pub fn read(cx: &mut Context, entry: Option<&Entry>) -> Vec<(HostSpec, Origin)> {
    let Some(entry) = entry else {
        return Vec::new();
    };
    let Some(table) = cx.table(entry, "hosts") else {
        return Vec::new();
    };
    table
        .entries
        .iter()
        .filter_map(|e| read_host(cx, e))
        .collect()
}

fn read_host(cx: &mut Context, entry: &Entry) -> Option<(HostSpec, Origin)> {
    let path = join("hosts", &entry.key);
    let table = cx.table(entry, &path)?;
    let errors_before = cx.errors.len();
    if !valid_host_name(&entry.key) {
        let message = "a host name is a letter or '_' followed by letters, digits, '_' or '-', at most 32 characters";
        cx.error(entry.key_origin, &path, message);
    }
    cx.check_keys(table, &path, &KEYS);
    let Some(endpoint) = table.get(ENDPOINT) else {
        let message = "'endpoint' is missing: the agent's zenoh locator, e.g. endpoint = \"tls/192.0.2.7:7447\"";
        cx.error(entry.key_origin, &path, message);
        return None;
    };
    let key = join(&path, ENDPOINT);
    let text = cx.string(&endpoint.item, &key)?;
    let locator = match Locator::parse(text) {
        Ok(l) => l,
        Err(why) => {
            cx.error(endpoint.item.origin, &key, why.to_string());
            return None;
        }
    };
    let tls = read_tls(cx, table, entry, &path, locator.protocol)?;
    if cx.errors.len() != errors_before {
        return None;
    }
    let spec = HostSpec {
        name: entry.key.clone(),
        endpoint: locator,
        tls,
    };
    Some((spec, entry.key_origin))
}

/// The TLS files: all three for a `tls/` endpoint (mutual authentication needs the run's
/// own certificate and key, and the authority that signed the agent's), none for `tcp/`.
fn read_tls(
    cx: &mut Context,
    table: &Table,
    entry: &Entry,
    path: &str,
    protocol: LocatorProtocol,
) -> Option<Option<HostTls>> {
    let given: Vec<&Entry> = [CERTIFICATE, KEY, CA]
        .iter()
        .filter_map(|k| table.get(k))
        .collect();
    if protocol == LocatorProtocol::Tcp {
        for e in given {
            let message = format!(
                "'{}' is a TLS setting, but the endpoint is tcp/ (unauthenticated, unencrypted): write tls/… to use it",
                e.key
            );
            cx.error(e.key_origin, &join(path, &e.key), message);
        }
        return Some(None);
    }
    let file = |cx: &mut Context, name: &str, what: &str| -> Option<PathBuf> {
        let missing =
            format!("'{name}' is missing: a tls/ endpoint needs {what} (mutual authentication)");
        cx.required_file(table, entry, path, name, &missing)
            .map(|(p, _)| p)
    };
    let certificate = file(cx, CERTIFICATE, "the run's certificate (PEM)");
    let key = file(cx, KEY, "the run's private key (PEM)");
    let ca = file(
        cx,
        CA,
        "the certificate authority that signed the agent's certificate (PEM)",
    );
    Some(Some(HostTls {
        certificate: certificate?,
        key: key?,
        ca: ca?,
    }))
}

fn valid_host_name(name: &str) -> bool {
    let mut chars = name.chars();
    name.len() <= 32
        && chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// Why a text is not a locator a bench links over.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LocatorError {
    #[error("'{text}' is not a zenoh locator: expected tls/ADDRESS:PORT or tcp/ADDRESS:PORT")]
    NotALocator { text: String },
    #[error("'{text}': protocol '{protocol}' is not one the bench links over; expected tls or tcp{}", crate::suggest::did_you_mean(protocol, ["tls", "tcp"]))]
    Protocol { text: String, protocol: String },
    #[error("'{text}': locator metadata (?…) and configuration (#…) are not taken; the TLS files are keys of the host's table")]
    Extras { text: String },
    #[error("'{text}': the port is missing (ADDRESS:PORT)")]
    NoPort { text: String },
    #[error("'{text}': '{port}' is not a port (1…65535)")]
    Port { text: String, port: String },
    #[error("'{text}': '{host}' is not an IPv4 address, a bracketed IPv6 address or a host name")]
    Address { text: String, host: String },
}

impl Locator {
    /// `tcp/ADDRESS:PORT` or `tls/ADDRESS:PORT`, the address an IPv4 address, a bracketed
    /// IPv6 address or a DNS name.
    pub fn parse(text: &str) -> Result<Locator, LocatorError> {
        let owned = || text.to_string();
        let Some((protocol, address)) = text.split_once('/') else {
            return Err(LocatorError::NotALocator { text: owned() });
        };
        let protocol = match protocol {
            "tcp" => LocatorProtocol::Tcp,
            "tls" => LocatorProtocol::Tls,
            other => {
                return Err(LocatorError::Protocol {
                    text: owned(),
                    protocol: other.to_string(),
                })
            }
        };
        if address.contains(['?', '#']) {
            return Err(LocatorError::Extras { text: owned() });
        }
        let Some((host, port)) = address.rsplit_once(':') else {
            return Err(LocatorError::NoPort { text: owned() });
        };
        let port: u16 = match port.parse() {
            Ok(p) if p > 0 => p,
            _ => {
                return Err(LocatorError::Port {
                    text: owned(),
                    port: port.to_string(),
                })
            }
        };
        let address_ok = if let Some(inner) = host.strip_prefix('[') {
            inner
                .strip_suffix(']')
                .is_some_and(|ip| ip.parse::<std::net::Ipv6Addr>().is_ok())
        } else if host.chars().all(|c| c.is_ascii_digit() || c == '.') {
            host.parse::<std::net::Ipv4Addr>().is_ok()
        } else {
            valid_dns_name(host)
        };
        if !address_ok {
            return Err(LocatorError::Address {
                text: owned(),
                host: host.to_string(),
            });
        }
        Ok(Locator {
            protocol,
            address: host.to_string(),
            port,
        })
    }
}

fn valid_dns_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 253
        && name.split('.').all(|label| {
            !label.is_empty()
                && label.len() <= 63
                && !label.starts_with('-')
                && !label.ends_with('-')
                && label.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_locators_parse() {
        let cases = [
            (
                "tcp/192.0.2.7:7447",
                LocatorProtocol::Tcp,
                "192.0.2.7",
                7447,
            ),
            (
                "tls/[2001:db8::1]:7447",
                LocatorProtocol::Tls,
                "[2001:db8::1]",
                7447,
            ),
            (
                "tls/ecu-1.lab.example:1",
                LocatorProtocol::Tls,
                "ecu-1.lab.example",
                1,
            ),
        ];
        for (text, protocol, address, port) in cases {
            let l = Locator::parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(
                (l.protocol, l.address.as_str(), l.port),
                (protocol, address, port)
            );
            assert_eq!(l.to_string(), text);
        }
    }

    #[test]
    fn bad_locators_say_why() {
        let cases = [
            ("192.0.2.7:7447", "not a zenoh locator"),
            ("udp/192.0.2.7:7447", "protocol 'udp'"),
            ("tsl/192.0.2.7:7447", "did you mean 'tls'"),
            ("tcp/192.0.2.7", "port is missing"),
            ("tcp/192.0.2.7:0", "not a port"),
            ("tcp/192.0.2.7:70000", "not a port"),
            ("tcp/192.0.2.300:7447", "not an IPv4 address"),
            ("tcp/[2001:db8::zz]:7447", "not an IPv4 address"),
            ("tcp/ho st:7447", "not an IPv4 address"),
            ("tls/192.0.2.7:7447?prio=1", "metadata"),
        ];
        for (text, expected) in cases {
            let e = Locator::parse(text).expect_err(text);
            assert!(e.to_string().contains(expected), "{text}: {e}");
        }
    }

    #[test]
    fn host_names() {
        assert!(valid_host_name("ecu"));
        assert!(valid_host_name("rt-target_2"));
        assert!(!valid_host_name("2ecu"));
        assert!(!valid_host_name("ecu.lab"));
        assert!(!valid_host_name(""));
    }
}
