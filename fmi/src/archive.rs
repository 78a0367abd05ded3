//! Unpacking an FMU: the zip archive into a private temporary folder, the model
//! description read and checked, the binary for this platform found.
//!
//! The archive is untrusted input, so it is checked before anything is written: every
//! entry's path must stay inside the folder (no absolute paths, no `..`, no symbolic
//! links), and the entry count and the bytes written are bounded. The model description
//! is read straight from the archive and the binary looked for in its listing, so an FMU
//! of the wrong version or kind, or without a binary for this platform, is refused before
//! it is unpacked, and long before anything is loaded.

use std::collections::BTreeSet;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufReader, Read};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use tempfile::TempDir;
use zip::ZipArchive;

use crate::binary::Binary;
use crate::description::{utf8, FmiVersion, ModelDescription};
use crate::error::FmuError;

/// Limits and place of unpacking.
#[derive(Debug, Clone)]
pub struct UnpackOptions {
    /// The most bytes the archive may unpack to (counted as written, not as declared).
    pub max_total_size: u64,
    /// The most entries (files and folders) the archive may have.
    pub max_entries: usize,
    /// Where the temporary folder is made; the system's temporary folder if `None`. Its
    /// file system must allow executing (`dlopen` fails on a `noexec` mount).
    pub parent_directory: Option<PathBuf>,
    /// Asked between entries and every megabyte: when it says so, unpacking stops with
    /// [`FmuError::Interrupted`] (a large FMU takes seconds, and a user's Ctrl-C must not
    /// wait for it).
    pub interrupted: Option<fn() -> bool>,
}

impl Default for UnpackOptions {
    /// 2 GiB and 10 000 entries: far beyond real FMUs, far below a zip bomb.
    fn default() -> Self {
        UnpackOptions {
            max_total_size: 2 << 30,
            max_entries: 10_000,
            parent_directory: None,
            interrupted: None,
        }
    }
}

/// An unpacked FMU. Cheap to clone (the clones share the folder and the loaded binary);
/// the folder is removed when the last clone and the last [`crate::Instance`] are gone.
/// [`Fmu::instantiate`] is defined with the instance.
#[derive(Clone)]
pub struct Fmu {
    inner: Arc<Unpacked>,
}

struct Unpacked {
    archive: PathBuf,
    description: ModelDescription,
    binary_path: PathBuf,
    /// Loaded at the first instantiation, then shared by every instance.
    binary: Mutex<Option<Arc<Binary>>>,
    // Last, so that it is removed after the binary is unloaded.
    directory: Folder,
}

/// Where an FMU is unpacked: a folder of its own, removed with it, or one unpacked by
/// another process (the orchestrator) that owns it.
enum Folder {
    Owned(TempDir),
    Borrowed(PathBuf),
}

impl Folder {
    fn path(&self) -> &Path {
        match self {
            Folder::Owned(dir) => dir.path(),
            Folder::Borrowed(path) => path,
        }
    }
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("archive", &self.inner.archive)
            .field("directory", &self.inner.directory.path())
            .field("model", &self.inner.description.model_name)
            .field("fmi_version", &self.inner.description.fmi_version)
            .finish()
    }
}

impl Fmu {
    /// Unpacks the FMU at `path` with the default limits.
    pub fn unpack(path: impl AsRef<Path>) -> Result<Fmu, FmuError> {
        Fmu::unpack_with(path, &UnpackOptions::default())
    }

    /// Unpacks the FMU at `path` into a new temporary folder (mode 0700).
    pub fn unpack_with(path: impl AsRef<Path>, options: &UnpackOptions) -> Result<Fmu, FmuError> {
        let archive_path = path.as_ref().to_path_buf();
        let checked = read_checked(&archive_path, options)?;
        let directory = make_private_directory(options)?;
        let (description, binary) =
            write_entries(checked, &archive_path, options, directory.path())?;
        Ok(Fmu::made(
            archive_path,
            description,
            &binary,
            Folder::Owned(directory),
        ))
    }

    /// Unpacks the FMU at `path` into `directory`, an empty folder of the caller's (an
    /// unpack cache's), which stays the caller's: it is not removed with the handle.
    /// Its parent's file system must allow executing, as for [`UnpackOptions`].
    pub fn unpack_into(
        path: impl AsRef<Path>,
        options: &UnpackOptions,
        directory: &Path,
    ) -> Result<Fmu, FmuError> {
        let archive_path = path.as_ref().to_path_buf();
        let checked = read_checked(&archive_path, options)?;
        let (description, binary) = write_entries(checked, &archive_path, options, directory)?;
        Ok(Fmu::made(
            archive_path,
            description,
            &binary,
            Folder::Borrowed(directory.to_path_buf()),
        ))
    }

    fn made(
        archive: PathBuf,
        description: ModelDescription,
        binary: &Path,
        directory: Folder,
    ) -> Fmu {
        Fmu {
            inner: Arc::new(Unpacked {
                archive,
                description,
                binary_path: directory.path().join(binary),
                binary: Mutex::new(None),
                directory,
            }),
        }
    }

    /// Opens an FMU that [`Fmu::unpack`] unpacked (in another process) into `directory`,
    /// which stays its owner's: it is not removed when this handle is dropped. `archive`
    /// names the `.fmu` in messages.
    pub fn open_unpacked(directory: &Path, archive: &Path) -> Result<Fmu, FmuError> {
        let file = directory.join("modelDescription.xml");
        let xml = fs::read(&file).map_err(|source| FmuError::Io {
            path: file.clone(),
            action: "read the model description of the unpacked FMU",
            source,
        })?;
        let description = ModelDescription::from_xml(utf8(&xml, &file)?, &file)?;
        let relative = Path::new("binaries")
            .join(platform_folder(description.fmi_version)?)
            .join(format!("{}.so", description.model_identifier()));
        let binary_path = directory.join(&relative);
        if !binary_path.is_file() {
            return Err(FmuError::MissingBinary {
                archive: archive.to_path_buf(),
                expected: relative,
                available_platforms: Vec::new(),
            });
        }
        crate::elf::check(&binary_path)?;
        Ok(Fmu {
            inner: Arc::new(Unpacked {
                archive: archive.to_path_buf(),
                description,
                binary_path,
                binary: Mutex::new(None),
                directory: Folder::Borrowed(directory.to_path_buf()),
            }),
        })
    }

    pub fn description(&self) -> &ModelDescription {
        &self.inner.description
    }

    /// The `.fmu` file this was unpacked from.
    pub fn archive(&self) -> &Path {
        &self.inner.archive
    }

    /// The folder the FMU is unpacked in.
    pub fn directory(&self) -> &Path {
        self.inner.directory.path()
    }

    /// The FMU's `resources` folder (which need not exist).
    pub fn resources_directory(&self) -> PathBuf {
        self.inner.directory.path().join("resources")
    }

    /// The shared library for this platform.
    pub fn binary_path(&self) -> &Path {
        &self.inner.binary_path
    }

    /// The loaded binary, loading it at the first call.
    pub(crate) fn binary(&self) -> Result<Arc<Binary>, FmuError> {
        let mut loaded = self
            .inner
            .binary
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(binary) = &*loaded {
            return Ok(Arc::clone(binary));
        }
        let binary = Arc::new(Binary::load(
            &self.inner.binary_path,
            &self.inner.description,
        )?);
        *loaded = Some(Arc::clone(&binary));
        Ok(binary)
    }
}

/// The archive opened and listed, every entry checked, its model description read and
/// its binary for this platform found: what can be refused before anything is written.
fn read_checked(archive_path: &Path, options: &UnpackOptions) -> Result<Checked, FmuError> {
    let (mut zip, entries) = open_listed(archive_path, options)?;
    let description_file = archive_path.join("modelDescription.xml");
    let description_entry = entries
        .iter()
        .find(|entry| !entry.is_directory && entry.path == Path::new("modelDescription.xml"))
        .ok_or_else(|| FmuError::MissingModelDescription {
            archive: archive_path.to_path_buf(),
        })?;
    let mut xml = Vec::new();
    copy_entry(
        &mut zip,
        description_entry,
        archive_path,
        &mut xml,
        options.max_total_size,
    )?;
    let description =
        ModelDescription::from_xml(utf8(&xml, &description_file)?, &description_file)?;
    let binary = binary_entry(&entries, &description, archive_path)?;
    Ok(Checked {
        zip,
        entries,
        description,
        binary,
    })
}

/// An archive [`read_checked`] accepted, ready to be written out.
struct Checked {
    zip: ZipArchive<BufReader<File>>,
    entries: Vec<Entry>,
    description: ModelDescription,
    /// The binary's path inside the archive.
    binary: PathBuf,
}

fn open_listed(
    archive_path: &Path,
    options: &UnpackOptions,
) -> Result<(ZipArchive<BufReader<File>>, Vec<Entry>), FmuError> {
    let file = File::open(archive_path).map_err(|source| FmuError::Io {
        path: archive_path.to_path_buf(),
        action: "open the FMU",
        source,
    })?;
    let mut zip = ZipArchive::new(BufReader::new(file)).map_err(|error| FmuError::Zip {
        archive: archive_path.to_path_buf(),
        message: error.to_string(),
    })?;
    let entries = list_entries(&mut zip, archive_path, options)?;
    Ok((zip, entries))
}

/// Writes every entry below `directory`, asking `options.interrupted` between entries
/// and every megabyte; then checks that the binary is one this machine can load.
/// Returns the description and the binary's path inside the folder.
fn write_entries(
    checked: Checked,
    archive_path: &Path,
    options: &UnpackOptions,
    directory: &Path,
) -> Result<(ModelDescription, PathBuf), FmuError> {
    let archive_path = archive_path.to_path_buf();
    let Checked {
        mut zip,
        entries,
        description,
        binary,
    } = checked;
    let mut remaining = options.max_total_size;
    let stop = || options.interrupted.is_some_and(|asked| asked());
    for entry in &entries {
        if stop() {
            return Err(FmuError::Interrupted {
                archive: archive_path.clone(),
            });
        }
        let target = directory.join(&entry.path);
        if entry.is_directory {
            create_directories(&target)?;
            continue;
        }
        if let Some(parent) = target.parent() {
            create_directories(parent)?;
        }
        // `create_new`: a second entry of the same name is refused, never merged.
        let mut output = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(|source| FmuError::Io {
                path: target.clone(),
                action: "create a file of the unpacked FMU",
                source,
            })?;
        let mut checked = Interruptible {
            output: &mut output,
            stop: &stop,
            since_check: 0,
        };
        let written = copy_entry(&mut zip, entry, &archive_path, &mut checked, remaining).map_err(
            |e| match e {
                FmuError::Zip { .. } if stop() => FmuError::Interrupted {
                    archive: archive_path.clone(),
                },
                e => e,
            },
        )?;
        remaining -= written;
    }
    // Named inside the archive (`X.fmu/binaries/…`), as its model description is.
    crate::elf::check(&directory.join(&binary)).map_err(|e| match e {
        FmuError::ForeignBinary { found, needed, .. } => FmuError::ForeignBinary {
            library: archive_path.join(&binary),
            found,
            needed,
        },
        e => e,
    })?;
    Ok((description, binary))
}

/// An entry of the archive, checked: where it goes and what it is.
struct Entry {
    index: usize,
    name: String,
    path: PathBuf,
    is_directory: bool,
}

/// Every entry with a safe path, refusing the archive if one has none, or if the entries
/// are too many or declare more bytes than allowed.
fn list_entries<R: Read + io::Seek>(
    zip: &mut ZipArchive<R>,
    archive: &Path,
    options: &UnpackOptions,
) -> Result<Vec<Entry>, FmuError> {
    if zip.len() > options.max_entries {
        return Err(FmuError::TooManyEntries {
            archive: archive.to_path_buf(),
            entries: zip.len(),
            limit: options.max_entries,
        });
    }
    let mut entries = Vec::with_capacity(zip.len());
    let mut declared_size: u64 = 0;
    for index in 0..zip.len() {
        let entry = zip.by_index_raw(index).map_err(|error| FmuError::Zip {
            archive: archive.to_path_buf(),
            message: format!("entry {index}: {error}"),
        })?;
        let name = entry
            .name()
            .map_err(|error| FmuError::Zip {
                archive: archive.to_path_buf(),
                message: format!("entry {index}: {error}"),
            })?
            .into_owned();
        let unsafe_entry = |reason| FmuError::UnsafeEntry {
            archive: archive.to_path_buf(),
            entry: name.clone(),
            reason,
        };
        if entry.is_symlink() {
            return Err(unsafe_entry("symbolic links are not unpacked"));
        }
        let path = relative_path(&name).map_err(unsafe_entry)?;
        declared_size = declared_size.saturating_add(entry.size());
        if declared_size > options.max_total_size {
            return Err(FmuError::TooLarge {
                archive: archive.to_path_buf(),
                limit: options.max_total_size,
            });
        }
        let is_directory = entry.is_dir();
        if path.as_os_str().is_empty() {
            if is_directory {
                continue; // "./": the root itself
            }
            return Err(unsafe_entry("the entry has no file name"));
        }
        entries.push(Entry {
            index,
            name,
            path,
            is_directory,
        });
    }
    Ok(entries)
}

/// The path an entry name stands for inside the folder, or why it has none.
///
/// Zip names use `/`; some Windows tools write `\`, which is read as `/` too.
fn relative_path(name: &str) -> Result<PathBuf, &'static str> {
    let name = name.replace('\\', "/");
    if name.starts_with('/') {
        return Err("absolute paths are not allowed");
    }
    if let [drive, b':', ..] = name.as_bytes() {
        if drive.is_ascii_alphabetic() {
            return Err("absolute paths are not allowed");
        }
    }
    let mut path = PathBuf::new();
    for component in name.split('/') {
        match component {
            "" | "." => {}
            ".." => return Err("paths with '..' are not allowed"),
            _ if component.contains('\0') => return Err("NUL in a file name"),
            _ => path.push(component),
        }
    }
    Ok(path)
}

/// A writer that fails once `stop` says so, asked every megabyte written.
struct Interruptible<'a, W: io::Write> {
    output: &'a mut W,
    stop: &'a dyn Fn() -> bool,
    since_check: usize,
}

impl<W: io::Write> io::Write for Interruptible<'_, W> {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.since_check += bytes.len();
        if self.since_check >= 1 << 20 {
            self.since_check = 0;
            if (self.stop)() {
                // Not `ErrorKind::Interrupted`: `io::copy` retries those, and the whole
                // entry would be written before the stop is seen.
                return Err(io::Error::other("asked to stop"));
            }
        }
        self.output.write(bytes)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.output.flush()
    }
}

/// Decompresses one entry into `output`, refusing more than `limit` bytes (the sizes an
/// archive declares can lie). Returns the bytes written.
fn copy_entry<R: Read + io::Seek>(
    zip: &mut ZipArchive<R>,
    entry: &Entry,
    archive: &Path,
    output: &mut impl io::Write,
    limit: u64,
) -> Result<u64, FmuError> {
    let zip_error = |message: String| FmuError::Zip {
        archive: archive.to_path_buf(),
        message: format!("entry '{}': {message}", entry.name),
    };
    let file = zip
        .by_index(entry.index)
        .map_err(|error| zip_error(error.to_string()))?;
    let mut bounded = file.take(limit.saturating_add(1));
    let written = io::copy(&mut bounded, output).map_err(|error| zip_error(error.to_string()))?;
    if written > limit {
        return Err(FmuError::TooLarge {
            archive: archive.to_path_buf(),
            limit,
        });
    }
    Ok(written)
}

fn make_private_directory(options: &UnpackOptions) -> Result<TempDir, FmuError> {
    let mut builder = tempfile::Builder::new();
    builder.prefix("fmu-");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o700));
    }
    let parent = options
        .parent_directory
        .clone()
        .unwrap_or_else(std::env::temp_dir);
    // Absolute, because the FMU is given its resource folder as an absolute path.
    let parent = std::path::absolute(&parent).map_err(|source| FmuError::Io {
        path: parent,
        action: "find the folder to unpack into",
        source,
    })?;
    builder.tempdir_in(&parent).map_err(|source| FmuError::Io {
        path: parent,
        action: "create the folder to unpack into",
        source,
    })
}

fn create_directories(path: &Path) -> Result<(), FmuError> {
    fs::create_dir_all(path).map_err(|source| FmuError::Io {
        path: path.to_path_buf(),
        action: "create a folder of the unpacked FMU",
        source,
    })
}

/// The folder name of this platform under `binaries/`, by FMI version.
fn platform_folder(version: FmiVersion) -> Result<&'static str, FmuError> {
    if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        Ok(match version {
            FmiVersion::Fmi2 => "linux64",
            FmiVersion::Fmi3 => "x86_64-linux",
        })
    } else {
        Err(FmuError::UnsupportedPlatform {
            platform: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
        })
    }
}

/// The binary's path inside the archive, found in its listing (so a missing one is
/// refused before unpacking), or an error naming the expected path and the platforms
/// the archive has.
fn binary_entry(
    entries: &[Entry],
    description: &ModelDescription,
    archive: &Path,
) -> Result<PathBuf, FmuError> {
    let relative = Path::new("binaries")
        .join(platform_folder(description.fmi_version)?)
        .join(format!("{}.so", description.model_identifier()));
    if entries
        .iter()
        .any(|entry| !entry.is_directory && entry.path == relative)
    {
        return Ok(relative);
    }
    let available_platforms: BTreeSet<String> = entries
        .iter()
        .filter_map(|entry| {
            let mut components = entry.path.components();
            if components.next()?.as_os_str() != "binaries" {
                return None;
            }
            let platform = components.next()?.as_os_str();
            // A platform is a folder: a directory entry, or one with files inside.
            (entry.is_directory || components.next().is_some())
                .then(|| platform.to_string_lossy().into_owned())
        })
        .collect();
    Err(FmuError::MissingBinary {
        archive: archive.to_path_buf(),
        expected: relative,
        available_platforms: available_platforms.into_iter().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::relative_path;
    use std::path::PathBuf;

    #[test]
    fn entry_names_stay_inside_the_folder() {
        assert_eq!(
            relative_path("binaries/linux64/a.so"),
            Ok(PathBuf::from("binaries/linux64/a.so"))
        );
        assert_eq!(
            relative_path("./resources/"),
            Ok(PathBuf::from("resources"))
        );
        assert_eq!(
            relative_path("binaries\\win64\\a.dll"),
            Ok(PathBuf::from("binaries/win64/a.dll"))
        );
        assert!(relative_path("../evil").is_err());
        assert!(relative_path("resources/../../evil").is_err());
        assert!(relative_path("/etc/passwd").is_err());
        assert!(relative_path("\\evil").is_err());
        assert!(relative_path("C:/evil").is_err());
    }
}
