//! The store both unpack caches keep their entries in: a private folder of entries
//! `<key>/` (the unpacked tree under `<key>/<tree>/` and its size in bytes in
//! `<key>/size`), filled atomically, leased while in use, evicted least recently used
//! beyond a bound, and swept of what killed processes left.
//!
//! * **Fill**: into `fill-<pid>-<n>/`, then renamed to `<key>/` (atomic: an entry is
//!   complete or absent; of two processes filling one entry at once, the first rename
//!   wins and the other uses it). A fill that fails is removed.
//! * **In use**: whoever uses an entry holds a shared `flock` on its folder for as long
//!   ([`Lease`]); an entry is evicted only under an exclusive one, never while in use.
//! * **Bound**: after a fill, the entries used longest ago (their folder's time, set at
//!   every use) are evicted until the rest fit (the entries in use stay, so a run of
//!   several large archives may exceed it while it runs).
//! * **Sweep**: the `fill-` and `trash-` folders of processes that are gone (a killed
//!   run's) are renamed to a `trash-` folder of this process — quick — and removed by a
//!   background thread; one that does not finish before the process ends is taken over
//!   by the next.

use std::fs::{self, File};
use std::io;
use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::SystemTime;

use crate::is_key;

pub const FILL: &str = "fill-";
pub const TRASH: &str = "trash-";
const SIZE: &str = "size";
/// Most entries a sweep looks at (of the store, and of the temporary folder).
pub const MAX_SWEEP_ENTRIES: usize = 100_000;

/// What went wrong with the store itself; each cache says which cache it is.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    /// The folder exists but is not a private folder of this user's.
    #[error("{} is not a private folder of this user's: {why}", path.display())]
    NotPrivate { path: PathBuf, why: String },
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        source: io::Error,
    },
}

fn io_error(path: &Path, action: &'static str) -> impl FnOnce(io::Error) -> StoreError {
    let path = path.to_path_buf();
    move |source| StoreError::Io {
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
    /// The unpacked tree.
    pub directory: PathBuf,
}

impl Lease {
    /// A lease on the entry at `entry` (its tree `tree`), if it is there (and stays there
    /// once locked: an eviction may move it away between the opening and the lock).
    pub fn take(entry: &Path, tree: &str) -> Result<Option<Lease>, StoreError> {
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
            directory: entry.join(tree),
        }))
    }
}

/// A store of unpacked archives, see the module's documentation.
#[derive(Debug, Clone)]
pub struct Store {
    root: PathBuf,
    max_bytes: u64,
    /// The name of the folder an entry's tree is in (`fmu`, `ssp`).
    tree: &'static str,
}

impl Store {
    /// The store in `root` (made if missing with mode 0700, its parent must exist; a
    /// folder of this user's that no one else may enter), bounded to `max_bytes`; not
    /// swept.
    pub fn at(root: &Path, max_bytes: u64, tree: &'static str) -> Result<Store, StoreError> {
        match fs::DirBuilder::new().mode(0o700).create(root) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(io_error(root, "make the cache folder")(e)),
        }
        if let Some(why) = transport::prefix::not_private(root) {
            return Err(StoreError::NotPrivate {
                path: root.to_path_buf(),
                why,
            });
        }
        // Absolute, because an FMU is given its resource folder as an absolute path.
        let root = std::path::absolute(root).map_err(io_error(root, "find the cache folder"))?;
        Ok(Store {
            root,
            max_bytes,
            tree,
        })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn tree(&self) -> &'static str {
        self.tree
    }

    /// The entry `key`, leased: the one there, or one that `fill` unpacks into the folder
    /// it is given; whether this call filled it. A fill evicts what no longer fits.
    pub fn lease_or_fill<E: From<StoreError>>(
        &self,
        key: &str,
        mut fill: impl FnMut(&Path) -> Result<(), E>,
    ) -> Result<(Lease, bool), E> {
        let entry = self.root.join(key);
        // A second try only when the entry vanished (evicted) or another process filled
        // it first; a third would be a machine evicting faster than it fills.
        for _ in 0..3 {
            if let Some(lease) = Lease::take(&entry, self.tree)? {
                return Ok((lease, false));
            }
            if let Some(lease) = self.fill(&entry, &mut fill)? {
                self.evict(&entry);
                return Ok((lease, true));
            }
        }
        Err(StoreError::Io {
            path: entry,
            action: "keep the entry (it was removed as soon as it was made)",
            source: io::Error::other("evicted by other processes"),
        }
        .into())
    }

    /// Unpacks into a fill folder and renames it to `entry`; `None` when another process
    /// made `entry` first.
    fn fill<E: From<StoreError>>(
        &self,
        entry: &Path,
        fill: &mut impl FnMut(&Path) -> Result<(), E>,
    ) -> Result<Option<Lease>, E> {
        let folder_path = self.new_folder(FILL)?;
        let guard = RemoveOnDrop(Some(folder_path.clone()));
        let tree = folder_path.join(self.tree);
        fs::DirBuilder::new()
            .mode(0o700)
            .create(&tree)
            .map_err(io_error(&tree, "make a folder to unpack into"))?;
        fill(&tree)?;
        let size = tree_size(&tree, 0);
        let size_file = folder_path.join(SIZE);
        fs::write(&size_file, size.to_string()).map_err(io_error(&size_file, "write"))?;
        // Locked before it is an entry, so that no eviction takes it before it is used.
        let folder = File::open(&folder_path).map_err(io_error(&folder_path, "open"))?;
        folder
            .lock_shared()
            .map_err(io_error(&folder_path, "lock"))?;
        match fs::rename(&folder_path, entry) {
            Ok(()) => {
                guard.disarm();
                Ok(Some(Lease {
                    _lock: folder,
                    directory: entry.join(self.tree),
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
    fn new_folder(&self, start: &str) -> Result<PathBuf, StoreError> {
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
    pub fn discard(&self, path: &Path) -> bool {
        let Ok(trash) = self.new_folder(TRASH) else {
            return false;
        };
        // Into the new (empty) trash folder's place: rename replaces an empty folder.
        let moved = fs::rename(path, &trash).is_ok();
        remove_in_background(trash);
        moved
    }

    /// Removes what processes that are gone left in the store (fills a killed run did not
    /// finish, trash it did not empty): renamed now, removed in the background.
    pub fn sweep(&self, is_alive: &dyn Fn(u32) -> bool) {
        let Ok(listing) = fs::read_dir(&self.root) else {
            return;
        };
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
}

/// Whether the process `pid` exists.
pub fn process_exists(pid: u32) -> bool {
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

/// The bytes of the files below `dir` (an unpacked archive: folders and files, no links).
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
        .name("unpack-cache-sweep".into())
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

/// A fill folder removed on an early return (a refused archive, a signal).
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
