//! Where an SSP's files are: a folder holding `SystemStructure.ssd` as it is, or an
//! `.ssp` archive unpacked once into a private cache keyed by the archive's SHA-256
//! (shared by `check`, the run and every process of it; an archive changed in place is
//! unpacked again), kept as the FMU cache is ([`unpack_cache::store`]): filled
//! atomically, leased while in use — here for the life of the process that opened it,
//! since the run's components read the package's files — and the least recently used
//! evicted beyond [`MAX_CACHE_BYTES`].

use std::fs;
use std::io::{self, Read};
use std::os::unix::fs::DirBuilderExt;
use std::path::{Component, Path, PathBuf};
use std::sync::{Mutex, Once};

use unpack_cache::{process_exists, Lease, Store, StoreError};

use crate::error::SspError;

/// The main system structure file of a package.
pub const SYSTEM_STRUCTURE: &str = "SystemStructure.ssd";
/// Where the cache is, if not in the temporary folder.
pub const CACHE_ENV: &str = "SIMBENCH_SSP_CACHE";
/// The most an archive may unpack to, and how many entries it may have: far beyond real
/// packages, far below a zip bomb.
const MAX_UNPACKED_BYTES: u64 = 2 << 30;
const MAX_ENTRIES: usize = 10_000;
/// The most bytes of unpacked packages the cache keeps once what is in use is counted out.
pub const MAX_CACHE_BYTES: u64 = 2 << 30;
/// The start of the default cache folder's name, `simbench-ssp-packages-<uid>`: not the
/// `simbench-ssp-cache-<uid>` of earlier versions, whose entries hold the package at
/// their top (so that either version runs beside the other; that folder is left alone).
pub const DEFAULT_NAME_START: &str = "simbench-ssp-packages-";
/// The folder of an entry that holds the unpacked package.
const TREE: &str = "ssp";

/// The leases on the packages this process opened: kept until it ends, so that no other
/// process's eviction takes a package while this one's run reads from it.
static HELD: Mutex<Vec<Lease>> = Mutex::new(Vec::new());

/// An opened package.
#[derive(Debug, Clone)]
pub struct Package {
    /// The folder its URIs are resolved against (the unpacked archive).
    pub root: PathBuf,
    /// The system structure file read (`SystemStructure.ssd`, or the `.ssd` named).
    pub ssd: PathBuf,
}

/// Whether `path` names an SSP: an `.ssp` or `.ssd` file, or a folder holding
/// `SystemStructure.ssd`.
pub fn is_ssp(path: &Path) -> bool {
    let extension = path.extension().and_then(|e| e.to_str());
    matches!(extension, Some("ssp" | "ssd")) || path.join(SYSTEM_STRUCTURE).is_file()
}

pub fn open(path: &Path) -> Result<Package, SspError> {
    let metadata = fs::metadata(path).map_err(|e| SspError::io(path, "open", e))?;
    if metadata.is_dir() {
        let ssd = path.join(SYSTEM_STRUCTURE);
        if !ssd.is_file() {
            return Err(SspError::NoSystemStructure {
                package: path.to_path_buf(),
            });
        }
        return Ok(Package {
            root: path.to_path_buf(),
            ssd,
        });
    }
    if path.extension().and_then(|e| e.to_str()) == Some("ssd") {
        let root = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        return Ok(Package {
            root,
            ssd: path.to_path_buf(),
        });
    }
    let root = unpacked(path)?;
    let ssd = root.join(SYSTEM_STRUCTURE);
    if !ssd.is_file() {
        return Err(SspError::NoSystemStructure {
            package: path.to_path_buf(),
        });
    }
    Ok(Package { root, ssd })
}

/// `uri` of the package (`resources/x.fmu`) as a path under its root; only relative
/// URIs inside the package are followed.
pub fn resolve(root: &Path, uri: &str) -> Option<PathBuf> {
    let relative = uri.strip_prefix("./").unwrap_or(uri);
    let path = Path::new(relative);
    let inside = path
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    (inside && !relative.contains(':')).then(|| root.join(path))
}

fn cache_root() -> PathBuf {
    match std::env::var_os(CACHE_ENV) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => std::env::temp_dir().join(format!(
            "{DEFAULT_NAME_START}{}",
            nix::unistd::getuid().as_raw()
        )),
    }
}

impl From<StoreError> for SspError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::NotPrivate { path, why } => SspError::CacheNotPrivate {
                path,
                why,
                hint: format!("remove it, or set {CACHE_ENV} to another folder"),
            },
            StoreError::Io {
                path,
                action,
                source,
            } => SspError::io(&path, action, source),
            other => SspError::io(
                Path::new(""),
                "use the SSP cache",
                io::Error::other(other.to_string()),
            ),
        }
    }
}

/// The unpacked archive at `archive`, from the cache or unpacked into it, leased for
/// the life of this process.
fn unpacked(archive: &Path) -> Result<PathBuf, SspError> {
    let lease = lease_in(&cache_root(), MAX_CACHE_BYTES, archive)?;
    let directory = lease.directory.clone();
    HELD.lock().unwrap_or_else(|e| e.into_inner()).push(lease);
    Ok(directory)
}

/// A lease on the unpacked `archive` in the cache at `root`, bounded to `max_bytes`.
fn lease_in(root: &Path, max_bytes: u64, archive: &Path) -> Result<Lease, SspError> {
    let store = Store::at(root, max_bytes, TREE)?;
    static SWEPT: Once = Once::new();
    SWEPT.call_once(|| store.sweep(&process_exists));
    let key = content_hash(archive)?;
    Ok(store
        .lease_or_fill(&key, |tree: &Path| unpack_into(archive, tree))?
        .0)
}

fn content_hash(archive: &Path) -> Result<String, SspError> {
    unpack_cache::content_hash(archive, &|| false).map_err(|e| match e {
        unpack_cache::HashError::Open(e) => SspError::io(archive, "open", e),
        unpack_cache::HashError::Read(e) => SspError::io(archive, "read", e),
        // Nothing asks it to stop.
        unpack_cache::HashError::Interrupted => {
            SspError::io(archive, "read", io::Error::from(io::ErrorKind::Interrupted))
        }
    })
}

fn unpack_into(archive: &Path, folder: &Path) -> Result<(), SspError> {
    let not_zip = |why: String| SspError::NotAnArchive {
        package: archive.to_path_buf(),
        why,
    };
    let file = fs::File::open(archive).map_err(|e| SspError::io(archive, "open", e))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| not_zip(e.to_string()))?;
    if zip.len() > MAX_ENTRIES {
        return Err(not_zip(format!(
            "it has {} entries, more than {MAX_ENTRIES}",
            zip.len()
        )));
    }
    let mut written = 0u64;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| not_zip(e.to_string()))?;
        let Some(name) = entry.enclosed_name() else {
            return Err(not_zip(format!(
                "entry '{}' points outside the package",
                String::from_utf8_lossy(entry.name_raw())
            )));
        };
        let target = folder.join(name);
        if entry.is_dir() {
            fs::DirBuilder::new()
                .mode(0o700)
                .recursive(true)
                .create(&target)
                .map_err(|e| SspError::io(&target, "make", e))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::DirBuilder::new()
                .mode(0o700)
                .recursive(true)
                .create(parent)
                .map_err(|e| SspError::io(parent, "make", e))?;
        }
        let mut out = fs::File::create(&target).map_err(|e| SspError::io(&target, "write", e))?;
        // Counted as written, not as declared: a forged size does not pass.
        let budget = MAX_UNPACKED_BYTES - written;
        let n = io::copy(&mut (&mut entry).take(budget + 1), &mut out)
            .map_err(|e| SspError::io(&target, "write", e))?;
        written += n;
        if n > budget {
            return Err(not_zip(format!(
                "it unpacks to more than {MAX_UNPACKED_BYTES} bytes"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-file `.ssp` at `path` holding `text` as its SSD.
    fn archive(path: &Path, text: &str) {
        use std::io::Write as _;
        let mut zip = zip::ZipWriter::new(fs::File::create(path).unwrap());
        zip.start_file(SYSTEM_STRUCTURE, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(text.as_bytes()).unwrap();
        zip.finish().unwrap();
    }

    fn entries(root: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(root)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| unpack_cache::is_key(n))
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_package_is_unpacked_once_and_the_oldest_not_in_use_is_evicted() {
        let dir = std::env::temp_dir().join(format!("ssp-cache-test-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let (a, b, c) = (dir.join("a.ssp"), dir.join("b.ssp"), dir.join("c.ssp"));
        archive(&a, "<a/>");
        archive(&b, "<b/>");
        archive(&c, "<c/>");
        let root = dir.join("cache");
        // A bound below one package: only what is in use stays.
        let first = lease_in(&root, 1, &a).unwrap();
        let ssd = first.directory.join(SYSTEM_STRUCTURE);
        assert_eq!(fs::read_to_string(&ssd).unwrap(), "<a/>");
        let again = lease_in(&root, 1, &a).unwrap();
        assert_eq!(again.directory, first.directory);
        let second = lease_in(&root, 1, &b).unwrap();
        assert!(ssd.is_file(), "a package in use is never evicted");
        assert_eq!(entries(&root).len(), 2);
        drop((first, again));
        let third = lease_in(&root, 1, &c).unwrap();
        assert!(!ssd.exists(), "the package no longer in use is evicted");
        assert!(second.directory.join(SYSTEM_STRUCTURE).is_file());
        assert!(third.directory.join(SYSTEM_STRUCTURE).is_file());
        assert_eq!(entries(&root).len(), 2);
        drop((second, third));
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn only_uris_inside_the_package_resolve() {
        let root = Path::new("/p");
        assert_eq!(
            resolve(root, "resources/a.fmu"),
            Some(PathBuf::from("/p/resources/a.fmu"))
        );
        assert_eq!(resolve(root, "./a.ssv"), Some(PathBuf::from("/p/a.ssv")));
        assert_eq!(resolve(root, "../a.fmu"), None);
        assert_eq!(resolve(root, "/etc/passwd"), None);
        assert_eq!(resolve(root, "file:///etc/passwd"), None);
    }
}
