//! The unpack cache: each FMU unpacked once, shared by validation (`check`, `describe`),
//! the run and every process of it, and by later runs, until it is evicted.
//!
//! * **Where**: `$SIMBENCH_FMU_CACHE`, else `<temp>/simbench-fmu-cache-<uid>`: a folder of
//!   this user's (made with mode 0700; used only if it is a folder, not a link, owned by
//!   this user, that no one else may enter). Its file system must allow executing.
//! * **Key**: the SHA-256 of the `.fmu` file's bytes, so an FMU changed in place is
//!   unpacked again and two copies of one FMU share an entry. Entry `<hash>/` holds the
//!   unpacked FMU (`fmu/`) and its size in bytes (`size`).
//! * **Fill**: into `fill-<pid>-<n>/`, then renamed to `<hash>/` (atomic: an entry is
//!   complete or absent; of two processes filling one entry at once, the first rename
//!   wins and the other uses it). Unpacking asks the stop flag (a signal) as
//!   [`fmi::UnpackOptions::interrupted`] says; a stopped fill is removed.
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

use std::fs::{self, File};
use std::io;
use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Once;
use std::time::SystemTime;

use unpack_cache::is_key;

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

const FILL: &str = "fill-";
const TRASH: &str = "trash-";
const TREE: &str = "fmu";
const SIZE: &str = "size";
/// Most entries a sweep looks at (of the cache, and of the temporary folder).
const MAX_SWEEP_ENTRIES: usize = 100_000;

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

fn io_error(path: &Path, action: &'static str) -> impl FnOnce(io::Error) -> CacheError {
    let path = path.to_path_buf();
    move |source| CacheError::Io {
        path,
        action,
        source,
    }
}

/// An entry in use: while it lives, the entry is not evicted.
#[derive(Debug)]
pub struct Lease {
    /// The entry's folder, opened and holding a shared lock.
    _lock: File,
    /// The unpacked FMU.
    pub directory: PathBuf,
}

impl Lease {
    /// A lease on the entry at `entry`, if it is there (and stays there once locked: an
    /// eviction may move it away between the opening and the lock).
    pub fn take(entry: &Path) -> Result<Option<Lease>, CacheError> {
        let folder = match File::open(entry) {
            Ok(folder) => folder,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io_error(entry, "open an entry")(e)),
        };
        folder
            .lock_shared()
            .map_err(io_error(entry, "lock an entry"))?;
        let locked = folder
            .metadata()
            .map_err(io_error(entry, "read an entry"))?;
        let same = fs::symlink_metadata(entry)
            .is_ok_and(|now| now.dev() == locked.dev() && now.ino() == locked.ino());
        if !same {
            return Ok(None);
        }
        // Its time says when it was used last, for the eviction.
        let _ = folder.set_modified(SystemTime::now());
        Ok(Some(Lease {
            _lock: folder,
            directory: entry.join(TREE),
        }))
    }

    /// A lease on the entry whose unpacked FMU is `directory` (a component process's, of
    /// the folder its orchestrator named).
    pub fn of_directory(directory: &Path) -> Result<Option<Lease>, CacheError> {
        match directory.parent() {
            Some(entry) if directory.file_name() == Some(TREE.as_ref()) => Lease::take(entry),
            _ => Ok(None),
        }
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
    root: PathBuf,
    max_bytes: u64,
}

/// Why [`Cache::unpack`] failed: the cache, or the FMU.
#[derive(Debug, thiserror::Error)]
pub enum UnpackError {
    #[error("{0}")]
    Cache(#[from] CacheError),
    #[error("{0}")]
    Fmu(#[from] fmi::FmuError),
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
        match fs::DirBuilder::new().mode(0o700).create(root) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(io_error(root, "make the cache folder")(e)),
        }
        check_private(root)?;
        // Absolute, because an FMU is given its resource folder as an absolute path.
        let root = std::path::absolute(root).map_err(io_error(root, "find the cache folder"))?;
        Ok(Cache { root, max_bytes })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The FMU at `archive`, from the cache or unpacked into it with `options`.
    pub fn unpack(
        &self,
        archive: &Path,
        options: &fmi::UnpackOptions,
    ) -> Result<Cached, UnpackError> {
        let stop = || options.interrupted.is_some_and(|asked| asked());
        let key = content_hash(archive, &stop)?;
        let entry = self.root.join(&key);
        // A second try only when the entry vanished (evicted) or another process filled
        // it first; a third would be a machine evicting faster than it fills.
        for _ in 0..3 {
            if let Some(lease) = Lease::take(&entry)? {
                let fmu = fmi::Fmu::open_unpacked(&lease.directory, archive)?;
                return Ok(Cached {
                    fmu,
                    lease,
                    filled: false,
                });
            }
            if let Some(cached) = self.fill(archive, options, &entry)? {
                self.evict(&entry);
                return Ok(cached);
            }
        }
        Err(CacheError::Io {
            path: entry,
            action: "keep the entry (it was removed as soon as it was made)",
            source: io::Error::other("evicted by other processes"),
        }
        .into())
    }

    /// Unpacks into a fill folder and renames it to `entry`; `None` when another process
    /// made `entry` first.
    fn fill(
        &self,
        archive: &Path,
        options: &fmi::UnpackOptions,
        entry: &Path,
    ) -> Result<Option<Cached>, UnpackError> {
        let fill = self.new_folder(FILL)?;
        let guard = RemoveOnDrop(Some(fill.clone()));
        let tree = fill.join(TREE);
        fs::DirBuilder::new()
            .mode(0o700)
            .create(&tree)
            .map_err(io_error(&tree, "make a folder to unpack into"))?;
        drop(fmi::Fmu::unpack_into(archive, options, &tree)?);
        let size = tree_size(&tree, 0);
        let size_file = fill.join(SIZE);
        fs::write(&size_file, size.to_string()).map_err(io_error(&size_file, "write"))?;
        // Locked before it is an entry, so that no eviction takes it before it is used.
        let folder = File::open(&fill).map_err(io_error(&fill, "open"))?;
        folder.lock_shared().map_err(io_error(&fill, "lock"))?;
        match fs::rename(&fill, entry) {
            Ok(()) => {
                guard.disarm();
                let lease = Lease {
                    _lock: folder,
                    directory: entry.join(TREE),
                };
                let fmu = fmi::Fmu::open_unpacked(&lease.directory, archive)?;
                Ok(Some(Cached {
                    fmu,
                    lease,
                    filled: true,
                }))
            }
            // Another process's fill became the entry first: ours goes.
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::DirectoryNotEmpty | io::ErrorKind::AlreadyExists
                ) =>
            {
                Ok(None)
            }
            Err(e) => Err(io_error(entry, "make an entry")(e).into()),
        }
    }

    /// A new folder `<root>/<start><pid>-<n>` of this process.
    fn new_folder(&self, start: &str) -> Result<PathBuf, CacheError> {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        loop {
            let n = NEXT.fetch_add(1, Ordering::Relaxed);
            let path = self.root.join(format!("{start}{}-{n}", std::process::id()));
            match fs::DirBuilder::new().mode(0o700).create(&path) {
                Ok(()) => return Ok(path),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(io_error(&path, "make a folder")(e)),
            }
        }
    }

    /// Evicts the entries used longest ago, none in use and not `keep`, until the others
    /// fit in the bound.
    fn evict(&self, keep: &Path) {
        let Ok(listing) = fs::read_dir(&self.root) else {
            return;
        };
        let mut entries: Vec<(SystemTime, u64, PathBuf)> = listing
            .flatten()
            .filter(|e| e.file_name().to_str().is_some_and(is_key))
            .filter_map(|e| {
                let used = e.metadata().ok()?.modified().ok()?;
                let size = fs::read_to_string(e.path().join(SIZE))
                    .ok()
                    .and_then(|s| s.trim().parse().ok())
                    .unwrap_or(0);
                Some((used, size, e.path()))
            })
            .collect();
        let mut total: u64 = entries.iter().map(|(_, size, _)| size).sum();
        entries.sort();
        for (_, size, path) in entries {
            if total <= self.max_bytes {
                break;
            }
            if path == keep {
                continue;
            }
            let Ok(folder) = File::open(&path) else {
                continue;
            };
            // In use (a shared lock held): it stays.
            if folder.try_lock().is_err() {
                continue;
            }
            if self.discard(&path) {
                total = total.saturating_sub(size);
            }
        }
    }

    /// Moves `path` to a trash folder of this process (quick) and removes it in the
    /// background; whether it was moved.
    fn discard(&self, path: &Path) -> bool {
        let Ok(trash) = self.new_folder(TRASH) else {
            return false;
        };
        // Into the new (empty) trash folder's place: rename replaces an empty folder.
        let moved = fs::rename(path, &trash).is_ok();
        remove_in_background(trash);
        moved
    }

    /// Removes what processes that are gone left in the cache (fills a killed run did not
    /// finish, trash it did not empty) and the unpack folders of earlier versions in the
    /// temporary folder, this user's only: renamed now, removed in the background.
    pub fn sweep(&self, is_alive: &dyn Fn(u32) -> bool) {
        if let Ok(listing) = fs::read_dir(&self.root) {
            for entry in listing.flatten().take(MAX_SWEEP_ENTRIES) {
                let name = entry.file_name();
                let Some(name) = name.to_str() else {
                    continue;
                };
                let owner = owner_pid(name, FILL).or_else(|| owner_pid(name, TRASH));
                if owner.is_some_and(|pid| !is_alive(pid)) {
                    self.discard(&entry.path());
                }
            }
        }
        self.sweep_legacy(is_alive);
    }

    /// `<temp>/simbench-fmu-<pid>` of this user's, its orchestrator gone.
    fn sweep_legacy(&self, is_alive: &dyn Fn(u32) -> bool) {
        let Ok(listing) = fs::read_dir(std::env::temp_dir()) else {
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
            let mine = fs::symlink_metadata(entry.path())
                .is_ok_and(|m| m.file_type().is_dir() && m.uid() == uid);
            if mine && !is_alive(pid) {
                self.discard(&entry.path());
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

fn process_exists(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

/// The pid in `<start><pid>-<n>`.
fn owner_pid(name: &str, start: &str) -> Option<u32> {
    let (pid, n) = name.strip_prefix(start)?.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(pid) && digits(n))
        .then(|| pid.parse().ok())
        .flatten()
}

/// A folder this user may trust (see [`transport::prefix::not_private`]).
fn check_private(root: &Path) -> Result<(), CacheError> {
    match transport::prefix::not_private(root) {
        None => Ok(()),
        Some(why) => Err(CacheError::NotPrivate {
            path: root.to_path_buf(),
            why,
        }),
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

/// The bytes of the files below `dir` (an unpacked FMU: folders and files, no links).
fn tree_size(dir: &Path, depth: usize) -> u64 {
    let Ok(listing) = fs::read_dir(dir) else {
        return 0;
    };
    listing
        .flatten()
        .map(|e| match e.file_type() {
            Ok(t) if t.is_dir() && depth < 64 => tree_size(&e.path(), depth + 1),
            Ok(t) if t.is_file() => e.metadata().map_or(0, |m| m.len()),
            _ => 0,
        })
        .sum()
}

fn remove_in_background(path: PathBuf) {
    let spawned = std::thread::Builder::new()
        .name("fmu-cache-sweep".into())
        .spawn({
            let path = path.clone();
            move || {
                let _ = fs::remove_dir_all(&path);
            }
        });
    if spawned.is_err() {
        let _ = fs::remove_dir_all(&path);
    }
}

/// A fill folder removed on an early return (a refused FMU, a signal).
struct RemoveOnDrop(Option<PathBuf>);

impl RemoveOnDrop {
    fn disarm(mut self) {
        self.0 = None;
    }
}

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        if let Some(path) = self.0.take() {
            let _ = fs::remove_dir_all(path);
        }
    }
}

#[cfg(test)]
mod tests;
