//! A program on another host (`host = "NAME"`) is described there: the scenario is loaded
//! with what `COMMAND --describe` prints on the agent's machine, where the program runs,
//! so that its variables are checked, and its handshake's fingerprint computed, from the
//! very bytes a local run would use had the program been here.

use std::time::{Duration, Instant};

use net::remote::{self, Describe, DescribeReply, Refusal};
use net::{Link, NetError};
use scenario::HostSpec;

use crate::describe::DESCRIBE_TIMEOUT;

/// Longest the agent may take to be reached.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);
/// Beyond the program's own bound, how long its description may take to come back.
const REPLY_SLACK: Duration = Duration::from_secs(5);

/// Why a program could not be described on its host.
#[derive(Debug, thiserror::Error)]
pub enum RemoteDescribeError {
    #[error("on host '{host}' ({endpoint}): its agent did not answer within {} s: {source}", CONNECT_TIMEOUT.as_secs())]
    Unreachable {
        host: String,
        endpoint: String,
        source: NetError,
    },
    #[error("on host '{host}' ({endpoint}): its agent did not describe it within {} s", (DESCRIBE_TIMEOUT + REPLY_SLACK).as_secs())]
    NoReply { host: String, endpoint: String },
    #[error("on host '{host}' ({endpoint}): {source}")]
    Link {
        host: String,
        endpoint: String,
        source: NetError,
    },
    /// The agent's own refusal: not on its allowlist, a malformed request.
    #[error("host '{host}' refuses component '{component}': {detail}")]
    Refused {
        host: String,
        component: String,
        detail: String,
    },
    /// `COMMAND --describe` failed there.
    #[error("on host '{host}' ({endpoint}): {detail}")]
    Failed {
        host: String,
        endpoint: String,
        detail: String,
    },
}

/// What `command --describe` prints on host `host`'s agent, for component `component`.
pub fn describe_on(
    host: &HostSpec,
    component: &str,
    command: &[String],
) -> Result<Vec<u8>, RemoteDescribeError> {
    let endpoint = host.endpoint.to_string();
    let link_error = |source: NetError| RemoteDescribeError::Link {
        host: host.name.clone(),
        endpoint: endpoint.clone(),
        source,
    };
    let link =
        Link::open(&hosting::remote::link_config(host, CONNECT_TIMEOUT)).map_err(|source| {
            RemoteDescribeError::Unreachable {
                host: host.name.clone(),
                endpoint: endpoint.clone(),
                source,
            }
        })?;
    let request = Describe {
        protocol: remote::REMOTE_PROTOCOL,
        host: host.name.clone(),
        component: component.to_string(),
        command: command.to_vec(),
    }
    .encode();
    let deadline = Instant::now() + DESCRIBE_TIMEOUT + REPLY_SLACK;
    // Until the agent's queryable is known here, a request finds nobody and is made again.
    let reply = loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            let _ = link.close();
            return Err(RemoteDescribeError::NoReply {
                host: host.name.clone(),
                endpoint,
            });
        }
        match link.request(remote::DESCRIBE_KEY, &request, left) {
            Ok(Some(bytes)) => break bytes,
            Ok(None) => std::thread::sleep(Duration::from_millis(50)),
            Err(e) => return Err(link_error(e)),
        }
    };
    let _ = link.close();
    match DescribeReply::decode(&reply).map_err(link_error)? {
        DescribeReply::Described(printed) => Ok(printed),
        DescribeReply::Refused {
            reason: Refusal::Failed,
            detail,
        } => Err(RemoteDescribeError::Failed {
            host: host.name.clone(),
            endpoint,
            detail,
        }),
        DescribeReply::Refused { detail, .. } => Err(RemoteDescribeError::Refused {
            host: host.name.clone(),
            component: component.to_string(),
            detail,
        }),
    }
}
