//! What the unpack caches share (the FMU cache of `kind-fmu`, the SSP cache of
//! `system-ssp`): an entry is keyed by the SHA-256 of the archive's bytes, so an archive
//! changed in place is unpacked again and two copies of one share an entry; the entries
//! live in a [`Store`] that leases them while in use and evicts the least recently used.

pub mod store;

pub use store::{process_exists, Lease, Store, StoreError};

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

use sha2::{Digest, Sha256};

/// Why an archive's key is not known; each cache names the archive in its own error.
#[derive(Debug, thiserror::Error)]
pub enum HashError {
    #[error("cannot open it: {0}")]
    Open(io::Error),
    #[error("cannot read it: {0}")]
    Read(io::Error),
    /// `stop` said so (a signal).
    #[error("reading it was interrupted")]
    Interrupted,
}

/// The SHA-256 of the file's bytes in lowercase hex (an entry's name), read a megabyte
/// at a time, stopping when `stop` says so.
pub fn content_hash(path: &Path, stop: &dyn Fn() -> bool) -> Result<String, HashError> {
    let mut file = File::open(path).map_err(HashError::Open)?;
    let mut hasher = Sha256::new();
    let mut buffer = vec![0u8; 1 << 20];
    loop {
        if stop() {
            return Err(HashError::Interrupted);
        }
        let n = match file.read(&mut buffer) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(HashError::Read(e)),
        };
        hasher.update(&buffer[..n]);
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// Whether `name` is an entry's: 64 lowercase hex digits.
pub fn is_key(name: &str) -> bool {
    name.len() == 64 && name.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_is_the_sha256_of_the_bytes() {
        let dir = std::env::temp_dir().join(format!("unpack-cache-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a");
        std::fs::write(&file, b"abc").unwrap();
        let key = content_hash(&file, &|| false).unwrap();
        assert_eq!(
            key,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert!(is_key(&key));
        assert!(matches!(
            content_hash(&file, &|| true),
            Err(HashError::Interrupted)
        ));
        assert!(matches!(
            content_hash(&dir.join("missing"), &|| false),
            Err(HashError::Open(_))
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
