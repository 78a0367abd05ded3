//! A certificate's validity dates, read from its PEM file, so that an expired run
//! certificate is named on this machine: over TLS the agent's refusal reaches the run
//! only as a connect timeout (zenoh does not pass the handshake's reason up).

use std::path::Path;
use std::time::SystemTime;

use time::OffsetDateTime;

use super::{instant, PkiError};

/// When a certificate is valid (UTC).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Validity {
    pub not_before: OffsetDateTime,
    pub not_after: OffsetDateTime,
}

/// The dates of the first certificate in the PEM file at `path`.
pub fn validity_of(path: &Path) -> Result<Validity, PkiError> {
    let bytes = std::fs::read(path).map_err(|source| PkiError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let unreadable = |why: String| PkiError::Unreadable {
        path: path.to_path_buf(),
        what: "a PEM certificate",
        why,
    };
    let (_, pem) =
        x509_parser::pem::parse_x509_pem(&bytes).map_err(|e| unreadable(e.to_string()))?;
    let certificate = pem.parse_x509().map_err(|e| unreadable(e.to_string()))?;
    let validity = certificate.validity();
    Ok(Validity {
        not_before: validity.not_before.to_datetime(),
        not_after: validity.not_after.to_datetime(),
    })
}

/// The certificate at `path` (`what` names it in the error, e.g. "the run's certificate")
/// is valid at `now`; else why not, and `remedy` says what to do about an expired one.
pub fn check_current(
    path: &Path,
    what: &'static str,
    remedy: &'static str,
    now: OffsetDateTime,
) -> Result<Validity, PkiError> {
    let validity = validity_of(path)?;
    if now > validity.not_after {
        return Err(PkiError::Expired {
            what,
            path: path.to_path_buf(),
            on: instant(validity.not_after),
            remedy,
        });
    }
    if now < validity.not_before {
        return Err(PkiError::NotYetValid {
            what,
            path: path.to_path_buf(),
            from: instant(validity.not_before),
            now: instant(now),
        });
    }
    Ok(validity)
}

/// This machine's clock, to the second (UTC).
pub fn now() -> Result<OffsetDateTime, PkiError> {
    let bad_clock = |why: String| PkiError::Generate {
        what: "the validity dates",
        why,
    };
    let secs = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_err(|e| bad_clock(format!("the clock is before 1970: {e}")))?
        .as_secs();
    OffsetDateTime::from_unix_timestamp(secs as i64).map_err(|e| bad_clock(e.to_string()))
}
