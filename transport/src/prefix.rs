//! Runs are isolated from each other and from other users by two things of their own:
//!
//! * an iceoryx2 **file prefix**, `simbench_<pid>_<nonce>_` (the nonce random): the
//!   shared-memory segments iceoryx2 keeps flat in `/dev/shm` carry it, so the same
//!   service names in two concurrent runs never meet and the next run can sweep what a
//!   killed one left;
//! * a **private root folder**, `/dev/shm/simbench-<pid>-<n>` (mode 0700, owned by the
//!   user, never a link), iceoryx2's root path for the run: its service, node and event
//!   files live there, on tmpfs. Not iceoryx2's shared default `/tmp/iceoryx2`, which any
//!   local user can plant, and which sits on a disk: iceoryx2 writes each of those files
//!   with an `fsync`, dozens per run, and behind a busy disk they waited for minutes.
//!
//! The sweep looks at `/dev/shm`, a folder any local user can write to, so it never
//! follows a symbolic link, removes only what this user owns, visits a bounded number of
//! entries, and stops when asked.

use std::io::Read;
use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path, PathBuf};

use iceoryx2::config::Config;
use iceoryx2::prelude::*;

use crate::error::TransportError;

/// The start every run prefix shares.
pub const PREFIX_START: &str = "simbench_";
/// The start of every run's root folder name: `simbench-<pid>-<n>`.
pub const ROOT_START: &str = "simbench-";
/// Where the shared memory and the runs' root folders are: tmpfs.
pub const SHM_DIR: &str = "/dev/shm";

/// Most entries one sweep looks at.
const MAX_SWEEP_ENTRIES: usize = 100_000;
/// Most root folder names a run tries before it gives up (taken by other runs, or planted
/// by another user).
const MAX_ROOT_TRIES: u32 = 1000;

/// What isolates one run: its iceoryx2 file prefix and its private root folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunPrefix {
    prefix: String,
    root: PathBuf,
}

impl RunPrefix {
    /// A fresh run mastered by process `pid`: a random prefix, and a root folder made for
    /// it (private from the first moment: `mkdir` with mode 0700, then checked).
    pub fn create(pid: u32) -> Result<Self, TransportError> {
        let prefix = format!("{PREFIX_START}{pid}_{:012x}_", random_nonce());
        for n in 0..MAX_ROOT_TRIES {
            let root = Path::new(SHM_DIR).join(format!("{ROOT_START}{pid}-{n}"));
            match std::fs::DirBuilder::new().mode(0o700).create(&root) {
                Ok(()) => {
                    check_private(&root)?;
                    return Ok(RunPrefix { prefix, root });
                }
                // Another run of this process, or a name someone else took: the next.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => {
                    return Err(TransportError::setup(format!(
                        "cannot make the run's iceoryx2 root folder {}: {e}",
                        root.display()
                    )))
                }
            }
        }
        Err(TransportError::setup(format!(
            "cannot make the run's iceoryx2 root folder: {SHM_DIR}/{ROOT_START}{pid}-0 … -{} all exist",
            MAX_ROOT_TRIES - 1
        )))
    }

    /// Joins the run a launch file names: the prefix must be one, and the root folder a
    /// private folder of this user's (not a link, mode 0700).
    pub fn join(prefix: &str, root: &Path) -> Result<Self, TransportError> {
        let run = Self::parse(prefix)?;
        if !root.is_absolute() {
            return Err(TransportError::setup(format!(
                "the run's root '{}' is not an absolute path",
                root.display()
            )));
        }
        check_private(root)?;
        Ok(RunPrefix {
            root: root.to_path_buf(),
            ..run
        })
    }

    /// Accepts a prefix handed over in a launch file (its root is iceoryx2's default until
    /// [`Self::join`] gives it one).
    pub fn parse(text: &str) -> Result<Self, TransportError> {
        let valid = text.starts_with(PREFIX_START)
            && text.ends_with('_')
            && text.len() <= 64
            && text.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
        if valid {
            Ok(RunPrefix {
                prefix: text.to_string(),
                root: PathBuf::from(Config::default().global.root_path().as_str()),
            })
        } else {
            Err(TransportError::setup(format!(
                "'{text}' is not a run prefix"
            )))
        }
    }

    pub fn as_str(&self) -> &str {
        &self.prefix
    }

    /// The run's private iceoryx2 root folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The pid of the orchestrator that owns the run.
    pub fn owner_pid(&self) -> Option<u32> {
        pid_of(&self.prefix[PREFIX_START.len()..], '_')
    }

    /// The iceoryx2 config of the run: every setting default but the file prefix, the
    /// root path, and iceoryx2's own search for dead nodes whenever a node is made or
    /// dropped or a service opened. That search reads every node of the root, each time
    /// (with the components joining one by one, a quadratic cost); in a root of its own
    /// a run's only dead nodes are its own, which the master cleans up when the run
    /// ends, and the root goes with the run.
    pub fn config(&self) -> Result<Config, TransportError> {
        let mut config = Config::default();
        config.global.node.cleanup_dead_nodes_on_creation = false;
        config.global.node.cleanup_dead_nodes_on_destruction = false;
        config.global.service.cleanup_dead_nodes_on_open = false;
        config.global.prefix = FileName::new(self.prefix.as_bytes())
            .map_err(|e| TransportError::setup(format!("run prefix '{}': {e:?}", self.prefix)))?;
        let root = self.root.to_str().ok_or_else(|| {
            TransportError::setup(format!("run root '{}' is not UTF-8", self.root.display()))
        })?;
        // iceoryx2 wants a folder path that ends with its separator.
        let root = format!("{}/", root.trim_end_matches('/'));
        let path = iceoryx2::prelude::Path::new(root.as_bytes())
            .map_err(|e| TransportError::setup(format!("run root '{root}': {e:?}")))?;
        config.global.set_root_path(&path);
        Ok(config)
    }

    /// A node of the run, with iceoryx2's signal handling off: termination is the
    /// master's business.
    pub fn node<S: iceoryx2::service::Service>(
        &self,
        name: &str,
    ) -> Result<Node<S>, TransportError> {
        let node_name = NodeName::new(name)
            .map_err(|e| TransportError::setup(format!("node name '{name}': {e:?}")))?;
        NodeBuilder::new()
            .name(&node_name)
            .config(&self.config()?)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<S>()
            .map_err(|e| TransportError::Service {
                service: format!("node '{name}'"),
                detail: format!("{e:?}"),
            })
    }
}

/// A folder this user may trust as a run's root: a directory (not a link to one), owned
/// by this user, that no one else may enter.
fn check_private(root: &Path) -> Result<(), TransportError> {
    match not_private(root) {
        None => Ok(()),
        Some(why) => Err(TransportError::setup(format!(
            "the run's iceoryx2 root {} is not a private folder of this user's: {why}",
            root.display()
        ))),
    }
}

/// Why `folder` is not one this user may trust — a directory (not a link to one) owned
/// by this user that no one else may enter — if it is not.
pub fn not_private(folder: &Path) -> Option<String> {
    use std::os::unix::fs::MetadataExt;
    let metadata = match std::fs::symlink_metadata(folder) {
        Ok(m) => m,
        Err(e) => return Some(e.to_string()),
    };
    let uid = nix::unistd::getuid().as_raw();
    if metadata.file_type().is_symlink() {
        return Some("it is a symbolic link".into());
    }
    if !metadata.is_dir() {
        return Some("it is not a folder".into());
    }
    if metadata.uid() != uid {
        return Some(format!("it belongs to uid {}, not {uid}", metadata.uid()));
    }
    if metadata.mode() & 0o077 != 0 {
        return Some(format!(
            "its mode is {:o}, not 700",
            metadata.mode() & 0o777
        ));
    }
    None
}

/// 48 random bits (the prefix must not be guessable: another user who knew it could take
/// the run's names in `/dev/shm` first).
fn random_nonce() -> u64 {
    let mut bytes = [0u8; 8];
    let random = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut bytes));
    let nonce = match random {
        Ok(()) => u64::from_le_bytes(bytes),
        // No /dev/urandom: the clock, which is at least unique.
        Err(_) => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64),
    };
    nonce & 0xffff_ffff_ffff
}

/// The pid at the start of `rest`, up to `separator`.
fn pid_of(rest: &str, separator: char) -> Option<u32> {
    rest.split(separator).next()?.parse().ok()
}

/// The run prefix a shared-memory file name carries, if it is one of the bench's.
fn file_prefix(name: &str) -> Option<String> {
    let rest = name.strip_prefix(PREFIX_START)?;
    let mut parts = rest.splitn(3, '_');
    let pid = parts.next()?;
    let nonce = parts.next()?;
    parts.next()?;
    let valid = !pid.is_empty()
        && pid.bytes().all(|b| b.is_ascii_digit())
        && !nonce.is_empty()
        && nonce.bytes().all(|b| b.is_ascii_hexdigit());
    valid.then(|| format!("{PREFIX_START}{pid}_{nonce}_"))
}

/// The owner pid a run's root folder name carries (`simbench-<pid>-<n>`).
fn root_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(ROOT_START)?;
    let (pid, n) = rest.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(pid) && digits(n))
        .then(|| pid.parse().ok())
        .flatten()
}

/// What of the bench's this user has in `/dev/shm`.
#[derive(Debug, Default)]
struct Found {
    /// Shared-memory files (regular files), by run prefix.
    files: Vec<(String, PathBuf)>,
    /// Runs' root folders, with their owner pid.
    roots: Vec<(u32, PathBuf)>,
}

/// Everything of the bench this user owns in `/dev/shm`, top level only (iceoryx2 keeps
/// its segments flat there; a run's root is one folder): never follows a link, bounded in
/// entries, ends early when `stop()` says so.
fn bench_entries(stop: &dyn Fn() -> bool) -> Found {
    let uid = nix::unistd::getuid().as_raw();
    let mut found = Found::default();
    let Ok(entries) = std::fs::read_dir(SHM_DIR) else {
        return found;
    };
    for entry in entries.flatten().take(MAX_SWEEP_ENTRIES) {
        if stop() {
            break;
        }
        let name = entry.file_name();
        let Some(name) = name.to_str() else {
            continue;
        };
        // The entry's own type: a symbolic link is a link, never what it points to.
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        let mine = || std::fs::symlink_metadata(entry.path()).is_ok_and(|m| m.uid() == uid);
        if kind.is_file() {
            if let Some(prefix) = file_prefix(name) {
                if mine() {
                    found.files.push((prefix, entry.path()));
                }
            }
        } else if kind.is_dir() {
            if let Some(pid) = root_owner(name) {
                if mine() {
                    found.roots.push((pid, entry.path()));
                }
            }
        }
    }
    found
}

/// The run prefixes of every shared-memory file of the bench this user has on the
/// machine.
pub fn leftover_prefixes() -> Vec<String> {
    let mut prefixes: Vec<String> = bench_entries(&|| false)
        .files
        .into_iter()
        .map(|(p, _)| p)
        .collect();
    prefixes.sort();
    prefixes.dedup();
    prefixes
}

/// Every iceoryx2 file of one run: its shared memory, and what is in its root folder.
pub fn files_of_run(run: &RunPrefix) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = bench_entries(&|| false)
        .files
        .into_iter()
        .filter(|(p, _)| p == run.as_str())
        .map(|(_, path)| path)
        .collect();
    collect_files(run.root(), 0, &mut files);
    files
}

/// The files below `dir` (iceoryx2 keeps them at most two levels down), no link followed.
fn collect_files(dir: &Path, depth: usize, files: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        if kind.is_dir() && depth < 3 {
            collect_files(&entry.path(), depth + 1, files);
        } else if !kind.is_dir() {
            files.push(entry.path());
        }
    }
}

/// Removes what runs whose orchestrator has died left (a run killed with SIGKILL cannot
/// clean up after itself): their shared memory and their root folders. Returns the
/// prefixes and folders swept. Stops early, leaving the rest for the next run, when
/// `stop()` says so (a signal arrived).
pub fn sweep_dead_runs(is_alive: impl Fn(u32) -> bool, stop: &dyn Fn() -> bool) -> Vec<String> {
    let found = bench_entries(stop);
    let mut by_prefix: std::collections::BTreeMap<String, Vec<PathBuf>> = Default::default();
    for (prefix, path) in found.files {
        by_prefix.entry(prefix).or_default().push(path);
    }
    let mut swept = Vec::new();
    for (prefix, files) in by_prefix {
        if stop() {
            return swept;
        }
        let Ok(run) = RunPrefix::parse(&prefix) else {
            continue;
        };
        if run.owner_pid().is_none_or(&is_alive) {
            continue;
        }
        for path in files {
            let _ = std::fs::remove_file(path);
        }
        swept.push(prefix);
    }
    for (pid, root) in found.roots {
        if stop() {
            break;
        }
        if !is_alive(pid) {
            // `remove_dir_all` does not follow the links it meets inside.
            let _ = std::fs::remove_dir_all(&root);
            swept.push(root.display().to_string());
        }
    }
    swept
}

/// Takes the group and other permissions off every shared-memory file of the run. The
/// bench's own service types make none that others may open (their node counter is a
/// file in the root), but a component on iceoryx2's plain `ipc::Service` (the Python
/// binding) makes its node counter in `/dev/shm` writable by everyone, on purpose (so
/// that any user may clean up): a run needs no one but its own user. Returns how many
/// files were changed.
pub fn make_run_files_private(run: &RunPrefix) -> usize {
    use std::os::unix::fs::PermissionsExt;
    let mut changed = 0;
    for path in files_of_run(run) {
        let Ok(metadata) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let mode = metadata.permissions().mode();
        if metadata.is_file() && mode & 0o077 != 0 {
            let private = std::fs::Permissions::from_mode(mode & 0o700);
            if std::fs::set_permissions(&path, private).is_ok() {
                changed += 1;
            }
        }
    }
    changed
}

/// Removes every file a finished run left — iceoryx2's per-prefix management segment,
/// which outlives its nodes by design, among them — and its root folder. Only call it
/// when no process of the run is left.
pub fn remove_run_files(run: &RunPrefix) {
    for (prefix, path) in bench_entries(&|| false).files {
        if prefix == run.as_str() {
            let _ = std::fs::remove_file(path);
        }
    }
    // Only a root this run made (a parsed prefix has iceoryx2's shared default).
    if run
        .root()
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| root_owner(n).is_some())
    {
        let _ = std::fs::remove_dir_all(run.root());
    }
}

/// Quiets iceoryx2's own logging to errors (it warns about a missing config file, which
/// the bench does not use: every setting is made in code).
pub fn quiet_iceoryx_logging() {
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_parse_and_name_their_owner() {
        let p = RunPrefix::parse("simbench_1234_abc_").unwrap();
        assert_eq!(p.as_str(), "simbench_1234_abc_");
        assert_eq!(p.owner_pid(), Some(1234));
        assert!(RunPrefix::parse("simbench_1/../x_").is_err());
        assert!(RunPrefix::parse("other_1_2_").is_err());
    }

    #[test]
    fn only_bench_names_are_taken_for_the_bench_s() {
        assert_eq!(
            file_prefix("simbench_12_ff_iox2_abc.service").as_deref(),
            Some("simbench_12_ff_")
        );
        assert_eq!(file_prefix("simbench_12_zz_x"), None);
        assert_eq!(file_prefix("simbench_x_ff_x"), None);
        assert_eq!(file_prefix("iox2_simbench_12_ff_x"), None);
        assert_eq!(root_owner("simbench-12-0"), Some(12));
        assert_eq!(root_owner("simbench-12-"), None);
        assert_eq!(root_owner("simbench-x-1"), None);
        assert_eq!(root_owner("simbench_12_0"), None);
    }

    #[test]
    fn a_run_gets_a_private_root_and_a_fresh_prefix_each_time() {
        let a = RunPrefix::create(std::process::id()).unwrap();
        let b = RunPrefix::create(std::process::id()).unwrap();
        assert_ne!(a.as_str(), b.as_str());
        assert_ne!(a.root(), b.root());
        let mode = std::fs::metadata(a.root()).unwrap().mode() & 0o777;
        assert_eq!(mode, 0o700);
        assert_eq!(RunPrefix::join(a.as_str(), a.root()).unwrap(), a);
        // A folder others may enter, or a link to the root, is refused.
        let open = Path::new(SHM_DIR).join(format!("prefix-test-open-{}", std::process::id()));
        std::fs::DirBuilder::new()
            .mode(0o755)
            .create(&open)
            .unwrap();
        std::fs::set_permissions(&open, std::os::unix::fs::PermissionsExt::from_mode(0o755))
            .unwrap();
        assert!(RunPrefix::join(a.as_str(), &open).is_err());
        let link = Path::new(SHM_DIR).join(format!("prefix-test-link-{}", std::process::id()));
        std::os::unix::fs::symlink(a.root(), &link).unwrap();
        let refused = RunPrefix::join(a.as_str(), &link).unwrap_err().to_string();
        assert!(refused.contains("symbolic link"), "{refused}");
        assert!(RunPrefix::join(a.as_str(), Path::new("relative")).is_err());
        let _ = std::fs::remove_file(&link);
        let _ = std::fs::remove_dir(&open);
        remove_run_files(&a);
        remove_run_files(&b);
        assert!(!a.root().exists() && !b.root().exists());
    }

    #[test]
    fn the_sweep_removes_dead_runs_roots_and_follows_no_link() {
        // A dead pid (beyond pid_max) and a link named like a dead run's root.
        let dead = Path::new(SHM_DIR).join("simbench-4999999-0");
        let _ = std::fs::remove_dir_all(&dead);
        std::fs::create_dir_all(dead.join("services")).unwrap();
        std::fs::write(dead.join("services/x"), b"").unwrap();
        let target = std::env::temp_dir().join(format!("sweep-target-{}", std::process::id()));
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join("keep"), b"").unwrap();
        let link = Path::new(SHM_DIR).join("simbench-4999998-0");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let swept = sweep_dead_runs(|pid| pid < 4_000_000, &|| false);
        assert!(swept.contains(&dead.display().to_string()), "{swept:?}");
        assert!(!dead.exists());
        assert!(target.join("keep").exists(), "the link was followed");
        assert!(
            std::fs::symlink_metadata(&link).is_ok(),
            "the link was removed"
        );
        let _ = std::fs::remove_file(&link);
        let _ = std::fs::remove_dir_all(&target);
        // Nothing is looked at when asked to stop.
        assert!(sweep_dead_runs(|_| false, &|| true).is_empty());
    }
}
