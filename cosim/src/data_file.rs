//! The data files a config names (recordings, tire tables): what a path is, told without
//! opening it; bounded, non-blocking reads of text; and how much of a file's contents a
//! message may show — a few printable characters at most, so that a config naming a
//! secret (`file = "/etc/shadow"`) gets an error that says what is wrong without quoting
//! it.

use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Read};
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// The most characters of a file's contents a message quotes (see [`excerpt`]).
pub const MAX_QUOTED_CHARS: usize = 20;

/// What a path that is not a regular file is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileType {
    Directory,
    /// A named pipe: opening it for reading blocks until a writer comes.
    Fifo,
    Socket,
    /// `/dev/zero`, a terminal: reading it may never end.
    CharDevice,
    BlockDevice,
    /// Anything else the OS may have.
    Other,
}

impl FileType {
    /// `None` for a regular file.
    fn of(file_type: fs::FileType) -> Option<FileType> {
        if file_type.is_file() {
            None
        } else if file_type.is_dir() {
            Some(FileType::Directory)
        } else if file_type.is_fifo() {
            Some(FileType::Fifo)
        } else if file_type.is_socket() {
            Some(FileType::Socket)
        } else if file_type.is_char_device() {
            Some(FileType::CharDevice)
        } else if file_type.is_block_device() {
            Some(FileType::BlockDevice)
        } else {
            Some(FileType::Other)
        }
    }

    /// "a directory", "a FIFO (named pipe)", … for messages.
    pub fn describe(self) -> &'static str {
        match self {
            FileType::Directory => "a directory",
            FileType::Fifo => "a FIFO (named pipe)",
            FileType::Socket => "a socket",
            FileType::CharDevice => "a character device",
            FileType::BlockDevice => "a block device",
            FileType::Other => "a special file",
        }
    }
}

/// Why a data file cannot be used. The path is the config's own; the file's contents are
/// never part of the message.
#[derive(Debug)]
#[non_exhaustive]
pub enum DataFileError {
    /// Nothing at the path.
    Missing { path: PathBuf },
    /// A symbolic link whose target does not exist.
    BrokenLink { path: PathBuf },
    /// A directory, a FIFO, a device, a socket: not read.
    NotRegular { path: PathBuf, file_type: FileType },
    /// The OS refused to tell what it is or to read it (permissions, I/O).
    Unreadable { path: PathBuf, source: io::Error },
    /// More bytes than the reader allows.
    TooLarge { path: PathBuf, limit: u64 },
    /// It holds NUL bytes: not text.
    Binary { path: PathBuf },
    /// Text, but not UTF-8.
    NotUtf8 { path: PathBuf },
}

impl DataFileError {
    pub fn path(&self) -> &Path {
        match self {
            DataFileError::Missing { path }
            | DataFileError::BrokenLink { path }
            | DataFileError::NotRegular { path, .. }
            | DataFileError::Unreadable { path, .. }
            | DataFileError::TooLarge { path, .. }
            | DataFileError::Binary { path }
            | DataFileError::NotUtf8 { path } => path,
        }
    }
}

impl DataFileError {
    /// What is wrong, without the path: "is a FIFO (named pipe), not a regular file".
    pub fn reason(&self) -> String {
        match self {
            DataFileError::Missing { .. } => "does not exist".into(),
            DataFileError::BrokenLink { .. } => {
                "is a symbolic link to something that does not exist".into()
            }
            DataFileError::NotRegular { file_type, .. } => {
                format!("is {}, not a regular file", file_type.describe())
            }
            DataFileError::Unreadable { source, .. } => format!("cannot be read: {source}"),
            DataFileError::TooLarge { limit, .. } => {
                format!("is too large: at most {limit} bytes are read")
            }
            DataFileError::Binary { .. } => "is binary (it holds NUL bytes), not text".into(),
            DataFileError::NotUtf8 { .. } => "is not UTF-8 text".into(),
        }
    }
}

impl fmt::Display for DataFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "file '{}' {}", self.path().display(), self.reason())
    }
}

impl std::error::Error for DataFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            DataFileError::Unreadable { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Checks that `path` is (or links to) a regular file, without opening it: a FIFO would
/// block the opener, a device never end. Returns its length as the OS reports it (0 for
/// the files of `/proc`, whose contents are made as they are read).
pub fn check(path: &Path) -> Result<u64, DataFileError> {
    let owned = || path.to_path_buf();
    let metadata = match fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            // `metadata` follows links: a link to nothing is told apart from nothing.
            return Err(match fs::symlink_metadata(path) {
                Ok(link) if link.file_type().is_symlink() => {
                    DataFileError::BrokenLink { path: owned() }
                }
                _ => DataFileError::Missing { path: owned() },
            });
        }
        Err(source) => {
            return Err(DataFileError::Unreadable {
                path: owned(),
                source,
            })
        }
    };
    match FileType::of(metadata.file_type()) {
        None => Ok(metadata.len()),
        Some(file_type) => Err(DataFileError::NotRegular {
            path: owned(),
            file_type,
        }),
    }
}

/// Opens the regular file `path` for reading, with its length as the OS reports it. The
/// file is opened non-blocking and checked again once open, so that a FIFO put in its
/// place after [`check`] cannot block.
pub fn open(path: &Path) -> Result<(File, u64), DataFileError> {
    let owned = || path.to_path_buf();
    let unreadable = |source| DataFileError::Unreadable {
        path: owned(),
        source,
    };
    check(path)?;
    let file = OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(path)
        .map_err(unreadable)?;
    let opened = file.metadata().map_err(unreadable)?;
    match FileType::of(opened.file_type()) {
        None => Ok((file, opened.len())),
        Some(file_type) => Err(DataFileError::NotRegular {
            path: owned(),
            file_type,
        }),
    }
}

/// Reads the regular file `path` (see [`open`]) as UTF-8 text of at most `limit` bytes:
/// at most `limit + 1` bytes are read, whatever the OS said its length was.
pub fn read_text(path: &Path, limit: u64) -> Result<String, DataFileError> {
    let owned = || path.to_path_buf();
    let unreadable = |source| DataFileError::Unreadable {
        path: owned(),
        source,
    };
    let (file, length) = open(path)?;
    if length > limit {
        return Err(DataFileError::TooLarge {
            path: owned(),
            limit,
        });
    }
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(unreadable)?;
    if bytes.len() as u64 > limit {
        return Err(DataFileError::TooLarge {
            path: owned(),
            limit,
        });
    }
    if bytes.contains(&0) {
        return Err(DataFileError::Binary { path: owned() });
    }
    String::from_utf8(bytes).map_err(|_| DataFileError::NotUtf8 { path: owned() })
}

/// How a message shows `text` taken from a file: quoted when it is at most
/// [`MAX_QUOTED_CHARS`] printable ASCII characters, else a placeholder that shows none of
/// them (`<57 characters>`).
pub fn excerpt(text: &str) -> String {
    let printable = text.bytes().all(|b| (b' '..=b'~').contains(&b));
    if printable && text.len() <= MAX_QUOTED_CHARS {
        format!("'{text}'")
    } else if printable {
        format!("<{} characters>", text.len())
    } else {
        format!("<{} characters, not all printable>", text.chars().count())
    }
}

/// Whether `line` reads as a CSV header of names: comma-separated cells, each a name
/// (letters, digits, `_ . - ( )` and inner spaces, starting with a letter or `_`),
/// optionally followed by ` [unit]` (printable ASCII without brackets or commas). A file
/// whose first line is not such a header is not a CSV file of the bench's (a password
/// file, say), and nothing of it is shown.
pub fn is_header_of_names(line: &str) -> bool {
    let name = |cell: &str| {
        let mut chars = cell.chars();
        chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || "_.-() ".contains(c))
    };
    let unit = |text: &str| {
        !text.is_empty()
            && text
                .bytes()
                .all(|b| (b' '..=b'~').contains(&b) && !b"[],".contains(&b))
    };
    let line = line.strip_suffix('\r').unwrap_or(line);
    !line.trim().is_empty()
        && line.split(',').all(|cell| {
            let cell = cell.trim();
            match cell.rsplit_once(" [") {
                Some((n, rest)) => {
                    name(n.trim_end()) && rest.strip_suffix(']').is_some_and(|u| unit(u.trim()))
                }
                None => name(cell),
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("data-file-{name}-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn file_types_are_told_without_opening() {
        let dir = scratch("types");
        assert!(matches!(
            check(&dir),
            Err(DataFileError::NotRegular {
                file_type: FileType::Directory,
                ..
            })
        ));
        let fifo = dir.join("fifo");
        let made = std::process::Command::new("mkfifo")
            .args(["-m", "600"])
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        // Opening it would block: this returns at once.
        let e = read_text(&fifo, 100).unwrap_err();
        assert!(e.to_string().contains("is a FIFO (named pipe)"), "{e}");
        let e = read_text(Path::new("/dev/zero"), 100).unwrap_err();
        assert!(e.to_string().contains("is a character device"), "{e}");
        let e = check(&dir.join("none")).unwrap_err();
        assert!(matches!(e, DataFileError::Missing { .. }), "{e}");
        std::os::unix::fs::symlink(dir.join("none"), dir.join("link")).unwrap();
        let e = check(&dir.join("link")).unwrap_err();
        assert!(matches!(e, DataFileError::BrokenLink { .. }), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn reads_are_bounded_and_text_only() {
        let dir = scratch("reads");
        let file = dir.join("a.csv");
        fs::write(&file, "x,y\n1,2\n").unwrap();
        assert_eq!(read_text(&file, 8).unwrap(), "x,y\n1,2\n");
        assert!(matches!(
            read_text(&file, 7),
            Err(DataFileError::TooLarge { limit: 7, .. })
        ));
        fs::write(&file, b"KEY=secret\0PATH=/bin\0").unwrap();
        let e = read_text(&file, 100).unwrap_err();
        assert!(matches!(e, DataFileError::Binary { .. }), "{e}");
        assert!(!e.to_string().contains("secret"), "{e}");
        fs::write(&file, b"caf\xe9\n").unwrap();
        assert!(matches!(
            read_text(&file, 100),
            Err(DataFileError::NotUtf8 { .. })
        ));
        // A /proc file says it is empty; it is read, bounded all the same.
        assert!(read_text(Path::new("/proc/self/status"), 1 << 20).is_ok());
        assert!(matches!(
            read_text(Path::new("/proc/self/status"), 10),
            Err(DataFileError::TooLarge { .. })
        ));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn excerpts_quote_only_a_few_printable_characters() {
        assert_eq!(excerpt("x"), "'x'");
        assert_eq!(excerpt(""), "''");
        assert_eq!(excerpt("12345678901234567890"), "'12345678901234567890'");
        assert_eq!(excerpt("123456789012345678901"), "<21 characters>");
        assert_eq!(excerpt("a\u{1b}[2J"), "<5 characters, not all printable>");
        assert_eq!(excerpt("pässwörd"), "<8 characters, not all printable>");
    }

    #[test]
    fn headers_of_names() {
        for ok in [
            "time [s],plant.beta [rad],plant.M_z [N*m]",
            "alpha_deg,fz_2000,fz_4000",
            "time [s],a [m],b",
            "time [s],ball.der(h) [m/s]\r",
            "x",
        ] {
            assert!(is_header_of_names(ok), "{ok}");
        }
        for bad in [
            "",
            "root:*:19000:0:99999:7:::",
            "root:$6$salt$hash:19000",
            "KEY=value",
            "time [s],,a",
            "1,2,3",
            "time [],a",
            "time [s,a]",
            "# comment",
            "{\"json\": 1}",
        ] {
            assert!(!is_header_of_names(bad), "{bad}");
        }
    }
}
