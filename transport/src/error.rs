//! What can go wrong in the transport itself, as opposed to inside a component: one
//! variant per operation, each naming the service it was done on.

use std::fmt;

/// A failure of the transport or of the protocol on it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TransportError {
    /// A service could not be created or opened.
    Service {
        service: String,
        detail: String,
    },
    /// A port (publisher, subscriber, notifier, listener) could not be made.
    Port {
        service: String,
        port: &'static str,
        detail: String,
    },
    /// No sample could be loaned for writing.
    Loan {
        service: String,
        detail: String,
    },
    Send {
        service: String,
        detail: String,
    },
    Receive {
        service: String,
        detail: String,
    },
    Notify {
        service: String,
        detail: String,
    },
    Wait {
        service: String,
        detail: String,
    },
    /// A peer broke the protocol: a sample of the wrong size, an unknown code, an answer
    /// out of turn.
    Protocol {
        service: String,
        detail: String,
    },
    /// A sample failed its end-to-end check (CRC or alive counter): it was corrupted,
    /// lost, repeated or written by someone else.
    Integrity {
        service: String,
        detail: String,
    },
    /// iceoryx2 failed inside its own bookkeeping of a service: the run's shared memory
    /// is not what it wrote (altered or removed by another process).
    Corrupted {
        service: String,
        detail: String,
    },
    /// A connection's map does not list the value its output sent.
    Unmapped {
        detail: String,
    },
    /// A name, prefix or launch file is malformed.
    Setup {
        detail: String,
    },
}

impl TransportError {
    /// The service the error happened on (empty for set-up errors).
    pub fn service(&self) -> &str {
        match self {
            TransportError::Service { service, .. }
            | TransportError::Port { service, .. }
            | TransportError::Loan { service, .. }
            | TransportError::Send { service, .. }
            | TransportError::Receive { service, .. }
            | TransportError::Notify { service, .. }
            | TransportError::Wait { service, .. }
            | TransportError::Protocol { service, .. }
            | TransportError::Integrity { service, .. }
            | TransportError::Corrupted { service, .. } => service,
            TransportError::Setup { .. } | TransportError::Unmapped { .. } => "",
        }
    }

    /// `map_err` adapters for iceoryx2's errors of one operation on `service`.
    pub(crate) fn loan<E: fmt::Debug>(service: &str) -> impl FnOnce(E) -> Self + '_ {
        move |e| TransportError::Loan {
            service: service.to_string(),
            detail: format!("{e:?}"),
        }
    }

    pub(crate) fn send<E: fmt::Debug>(service: &str) -> impl FnOnce(E) -> Self + '_ {
        move |e| TransportError::Send {
            service: service.to_string(),
            detail: format!("{e:?}"),
        }
    }

    pub(crate) fn receive<E: fmt::Debug>(service: &str) -> impl FnOnce(E) -> Self + '_ {
        move |e| TransportError::Receive {
            service: service.to_string(),
            detail: format!("{e:?}"),
        }
    }

    pub(crate) fn notify<E: fmt::Debug>(service: &str) -> impl FnOnce(E) -> Self + '_ {
        move |e| TransportError::Notify {
            service: service.to_string(),
            detail: format!("{e:?}"),
        }
    }

    pub(crate) fn setup(detail: impl Into<String>) -> Self {
        TransportError::Setup {
            detail: detail.into(),
        }
    }
}

impl fmt::Display for TransportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TransportError::Service { service, detail } => {
                write!(f, "service '{service}' cannot be set up: {detail}")
            }
            TransportError::Port {
                service,
                port,
                detail,
            } => write!(f, "no {port} on service '{service}': {detail}"),
            TransportError::Loan { service, detail } => {
                write!(f, "no sample to write on '{service}': {detail}")
            }
            TransportError::Send { service, detail } => {
                write!(f, "sending on '{service}' failed: {detail}")
            }
            TransportError::Receive { service, detail } => {
                write!(f, "receiving on '{service}' failed: {detail}")
            }
            TransportError::Notify { service, detail } => {
                write!(f, "notifying '{service}' failed: {detail}")
            }
            TransportError::Wait { service, detail } => {
                write!(f, "waiting on '{service}' failed: {detail}")
            }
            TransportError::Protocol { service, detail } => {
                write!(f, "protocol error on '{service}': {detail}")
            }
            TransportError::Integrity { service, detail } => {
                write!(f, "integrity check failed on '{service}': {detail}")
            }
            TransportError::Corrupted { service, detail } => write!(
                f,
                "the shared memory of the run was altered or removed (by another process of this user?): iceoryx2 failed on '{service}': {detail}"
            ),
            TransportError::Setup { detail } | TransportError::Unmapped { detail } => {
                f.write_str(detail)
            }
        }
    }
}

impl std::error::Error for TransportError {}

/// Says who holds a port slot when iceoryx2 reports that a service has no room for one
/// more: every port of a run is sized exactly, so a full service means that a process
/// outside the run took a slot.
pub(crate) fn port_detail(error: impl fmt::Debug) -> String {
    let text = format!("{error:?}");
    if text.starts_with("ExceedsMaxSupported") {
        format!("{text}: another process holds a port of this service (each port of a run is sized for its own components only)")
    } else {
        text
    }
}
