//! The unpack cache: each FMU unpacked once, shared by validation (`check`, `describe`),
//! the run and every process of it, and by later runs, until it is evicted.
//!
//! * **Where**: `$SIMBENCH_FMU_CACHE`, else `<temp>/simbench-fmu-cache-<uid>`: a folder of
//!   this user's (made with mode 0700; used only if it is a folder, not a link, owned by
//!   this user, that no one else may enter). Its file system must allow executing.
//! * **Key**: the SHA-256 of the `.fmu` file's bytes, so an FMU changed in place is
//!   unpacked again and two copies of one FMU share an entry. Entry `<hash>/` holds the
//!   unpacked FMU (`fmu/`) and its size in bytes (`size`).
//! * **Fill, lease, eviction, sweep**: as [`unpack_cache::store`] keeps its entries
//!   (an SSP package's cache is kept the same way). Unpacking asks the stop flag (a
//!   signal) as [`fmi::UnpackOptions::interrupted`] says; a stopped fill is removed.
//! * **In use**: whoever uses an entry holds a shared `flock` on its folder for as long
//!   ([`Lease`]); an entry is evicted only under an exclusive one, never while in use.
//! * **Bound**: [`MAX_BYTES`]; after a fill, the entries used longest ago (their folder's
//!   time, set at every use) are evicted until the rest fit (the entries in use stay, so a
//!   run of several large FMUs may exceed it while it runs).
//! * **Sweep**: once per process, at the first use: the `fill-` and `trash-` folders of
//!   processes that are gone (a killed run's) and the per-run unpack folders of earlier
//!   versions (`<temp>/simbench-fmu-<pid>`, this user's only) are renamed to a `trash-`
//!   folder of this process — quick — and removed by a background thread; one that does
//!   not finish before the process ends is taken over by the next.

use std::io;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::sync::Once;

use unpack_cache::store::MAX_SWEEP_ENTRIES;
use unpack_cache::{process_exists, Store, StoreError};

#[cfg(test)]
use std::fs;
#[cfg(test)]
use unpack_cache::{
    is_key,
    store::{FILL, TRASH},
};

/// Where the cache is, if not in the temporary folder.
pub const CACHE_ENV: &str = "SIMBENCH_FMU_CACHE";
/// The most bytes of unpacked FMUs the cache keeps once what is in use is counted out:
/// 2 GiB, as much as one FMU may unpack to.
pub const MAX_BYTES: u64 = 2 << 30;
/// The start of the default cache folder's name, `simbench-fmu-cache-<uid>`.
pub const DEFAULT_NAME_START: &str = "simbench-fmu-cache-";
/// The folder prefix of the per-run unpack folders of earlier versions,
/// `<temp>/simbench-fmu-<pid>`, swept when their orchestrator is gone.
pub const LEGACY_PREFIX: &str = "simbench-fmu-";

const TREE: &str = "fmu";

/// What went wrong with the cache itself (the FMU's own faults are [`fmi::FmuError`]s).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CacheError {
    /// The cache folder exists but is not a private folder of this user's.
    #[error(
        "the FMU cache {} is not a private folder of this user's: {why} \
         (remove it, or set {CACHE_ENV} to another folder)",
        path.display()
    )]
    NotPrivate { path: PathBuf, why: String },
    #[error("the FMU cache: {}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        source: io::Error,
    },
    /// Reading the FMU to know its hash was asked to stop (a signal).
    #[error("{}: reading the FMU was interrupted", archive.display())]
    Interrupted { archive: PathBuf },
}

impl From<StoreError> for CacheError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::NotPrivate { path, why } => CacheError::NotPrivate { path, why },
            StoreError::Io {
                path,
                action,
                source,
            } => CacheError::Io {
                path,
                action,
                source,
            },
            other => CacheError::Io {
                path: PathBuf::new(),
                action: "use the cache",
                source: io::Error::other(other.to_string()),
            },
        }
    }
}

/// An entry in use: while it lives, the entry is not evicted.
pub type Lease = unpack_cache::Lease;

/// A lease on the entry whose unpacked FMU is `directory` (a component process's, of the
/// folder its orchestrator named).
pub fn lease_of_directory(directory: &Path) -> Result<Option<Lease>, CacheError> {
    match directory.parent() {
        Some(entry) if directory.file_name() == Some(TREE.as_ref()) => {
            Ok(Lease::take(entry, TREE)?)
        }
        _ => Ok(None),
    }
}

/// An FMU from the cache, with the lease that keeps its folder.
#[derive(Debug)]
pub struct Cached {
    pub fmu: fmi::Fmu,
    pub lease: Lease,
    /// Whether this call unpacked it (else it was in the cache).
    pub filled: bool,
}

/// The cache of unpacked FMUs, see the module's documentation.
#[derive(Debug, Clone)]
pub struct Cache {
    store: Store,
}

/// Why [`Cache::unpack`] failed: the cache, or the FMU.
#[derive(Debug, thiserror::Error)]
pub enum UnpackError {
    #[error("{0}")]
    Cache(#[from] CacheError),
    #[error("{0}")]
    Fmu(#[from] fmi::FmuError),
}

impl From<StoreError> for UnpackError {
    fn from(e: StoreError) -> Self {
        UnpackError::Cache(e.into())
    }
}

impl Cache {
    /// This user's cache, where [`CACHE_ENV`] says or in the temporary folder; swept once
    /// per process.
    pub fn open() -> Result<Cache, CacheError> {
        let cache = Cache::at(&default_root(), MAX_BYTES)?;
        static SWEPT: Once = Once::new();
        SWEPT.call_once(|| cache.sweep(&process_exists));
        Ok(cache)
    }

    /// The cache in `root` (made if missing, its parent must exist), bounded to
    /// `max_bytes`; not swept.
    pub fn at(root: &Path, max_bytes: u64) -> Result<Cache, CacheError> {
        Ok(Cache {
            store: Store::at(root, max_bytes, TREE)?,
        })
    }

    pub fn root(&self) -> &Path {
        self.store.root()
    }

    /// The FMU at `archive`, from the cache or unpacked into it with `options`.
    pub fn unpack(
        &self,
        archive: &Path,
        options: &fmi::UnpackOptions,
    ) -> Result<Cached, UnpackError> {
        let stop = || options.interrupted.is_some_and(|asked| asked());
        let key = content_hash(archive, &stop)?;
        let (lease, filled) = self.store.lease_or_fill(&key, |tree| {
            drop(fmi::Fmu::unpack_into(archive, options, tree)?);
            Ok::<(), UnpackError>(())
        })?;
        let fmu = fmi::Fmu::open_unpacked(&lease.directory, archive)?;
        Ok(Cached { fmu, lease, filled })
    }

    /// Removes what processes that are gone left in the cache (fills a killed run did not
    /// finish, trash it did not empty) and the unpack folders of earlier versions in the
    /// temporary folder, this user's only: renamed now, removed in the background.
    pub fn sweep(&self, is_alive: &dyn Fn(u32) -> bool) {
        self.store.sweep(is_alive);
        self.sweep_legacy(is_alive);
    }

    /// `<temp>/simbench-fmu-<pid>` of this user's, its orchestrator gone.
    fn sweep_legacy(&self, is_alive: &dyn Fn(u32) -> bool) {
        let Ok(listing) = std::fs::read_dir(std::env::temp_dir()) else {
            return;
        };
        let uid = nix::unistd::getuid().as_raw();
        for entry in listing.flatten().take(MAX_SWEEP_ENTRIES) {
            let name = entry.file_name();
            let Some(pid) = name
                .to_str()
                .and_then(|n| n.strip_prefix(LEGACY_PREFIX))
                .and_then(|p| p.parse::<u32>().ok())
            else {
                continue;
            };
            // The entry itself, never what a link points to; this user's only.
            let mine = std::fs::symlink_metadata(entry.path())
                .is_ok_and(|m| m.file_type().is_dir() && m.uid() == uid);
            if mine && !is_alive(pid) {
                self.store.discard(&entry.path());
            }
        }
    }
}

/// The default cache folder: [`CACHE_ENV`], else `<temp>/simbench-fmu-cache-<uid>`.
pub fn default_root() -> PathBuf {
    match std::env::var_os(CACHE_ENV) {
        Some(path) if !path.is_empty() => PathBuf::from(path),
        _ => std::env::temp_dir().join(format!(
            "{DEFAULT_NAME_START}{}",
            nix::unistd::getuid().as_raw()
        )),
    }
}

/// The archive's key, its errors as the cache's and the FMU's.
fn content_hash(path: &Path, stop: &dyn Fn() -> bool) -> Result<String, UnpackError> {
    let fmu_error = |action, source| fmi::FmuError::Io {
        path: path.to_path_buf(),
        action,
        source,
    };
    unpack_cache::content_hash(path, stop).map_err(|e| match e {
        unpack_cache::HashError::Open(e) => fmu_error("open the FMU", e).into(),
        unpack_cache::HashError::Read(e) => fmu_error("read the FMU", e).into(),
        unpack_cache::HashError::Interrupted => CacheError::Interrupted {
            archive: path.to_path_buf(),
        }
        .into(),
    })
}

#[cfg(test)]
mod tests;
