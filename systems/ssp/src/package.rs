//! Where an SSP's files are: a folder holding `SystemStructure.ssd` as it is, or an
//! `.ssp` archive unpacked once into a private cache folder keyed by the archive's
//! SHA-256 (shared by `check`, the run and every process of it; an archive changed in
//! place is unpacked again). An entry is filled into `fill-<pid>-<n>/` and renamed into
//! place, so it is complete or absent.

use std::fs;
use std::io::{self, Read};
use std::os::unix::fs::DirBuilderExt;
use std::path::{Component, Path, PathBuf};

use crate::error::SspError;

/// The main system structure file of a package.
pub const SYSTEM_STRUCTURE: &str = "SystemStructure.ssd";
/// Where the cache is, if not in the temporary folder.
pub const CACHE_ENV: &str = "SIMBENCH_SSP_CACHE";
/// The most an archive may unpack to, and how many entries it may have: far beyond real
/// packages, far below a zip bomb.
const MAX_UNPACKED_BYTES: u64 = 2 << 30;
const MAX_ENTRIES: usize = 10_000;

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
        Some(dir) => PathBuf::from(dir),
        None => std::env::temp_dir().join(format!(
            "simbench-ssp-cache-{}",
            nix::unistd::getuid().as_raw()
        )),
    }
}

/// The unpacked archive at `archive`, from the cache or unpacked into it.
fn unpacked(archive: &Path) -> Result<PathBuf, SspError> {
    let root = cache_root();
    match fs::DirBuilder::new().mode(0o700).create(&root) {
        Ok(()) => {}
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(SspError::io(&root, "make the cache folder", e)),
    }
    if let Some(why) = transport::prefix::not_private(&root) {
        return Err(SspError::CacheNotPrivate {
            path: root,
            why,
            hint: format!("remove it, or set {CACHE_ENV} to another folder"),
        });
    }
    let key = content_hash(archive)?;
    let entry = root.join(&key);
    if entry.join(SYSTEM_STRUCTURE).is_file() {
        return Ok(entry);
    }
    let fill = new_fill_folder(&root)?;
    let result = unpack_into(archive, &fill).and_then(|()| match fs::rename(&fill, &entry) {
        Ok(()) => Ok(()),
        // Another process filled it first: its copy is as good.
        Err(_) if entry.join(SYSTEM_STRUCTURE).is_file() => Ok(()),
        Err(e) => Err(SspError::io(&entry, "keep the unpacked package", e)),
    });
    if fill.exists() {
        let _ = fs::remove_dir_all(&fill);
    }
    result.map(|()| entry)
}

fn new_fill_folder(root: &Path) -> Result<PathBuf, SspError> {
    for n in 0..1000 {
        let fill = root.join(format!("fill-{}-{n}", std::process::id()));
        match fs::DirBuilder::new().mode(0o700).create(&fill) {
            Ok(()) => return Ok(fill),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(SspError::io(&fill, "make a folder to unpack into", e)),
        }
    }
    Err(SspError::io(
        root,
        "make a folder to unpack into",
        io::Error::other("1000 fill folders of this process exist"),
    ))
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
