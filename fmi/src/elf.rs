//! What an FMU's shared library is, read from its ELF header, and why a load failed, in
//! words a user can act on: a binary of another architecture in this platform's folder
//! (`dlopen` says only "cannot open shared object file"), or one made to be loaded into a
//! Python process (pythonfmu: `undefined symbol: _Py_NoneStruct`).

use std::io::Read;
use std::path::Path;

use crate::error::FmuError;

/// `e_machine` of x86-64.
const EM_X86_64: u16 = 62;
/// `e_type` of a shared object.
const ET_DYN: u16 = 3;

/// The architecture this crate loads binaries for.
pub(crate) const NEEDED: &str = "x86-64";

/// What the first bytes of a file say it is, when it is not a shared object for this
/// machine: `"a 64-bit ARM (aarch64) shared object"`. `None` when it is one (or when the
/// header cannot be read: the loader then says why).
pub(crate) fn foreign(path: &Path) -> Option<String> {
    let mut header = [0u8; 20];
    let mut file = std::fs::File::open(path).ok()?;
    let read = read_up_to(&mut file, &mut header).ok()?;
    describe(&header[..read])
}

fn read_up_to(file: &mut std::fs::File, buffer: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buffer.len() {
        match file.read(&mut buffer[filled..])? {
            0 => break,
            n => filled += n,
        }
    }
    Ok(filled)
}

/// The description of a header that is not an x86-64 shared object, see [`foreign`].
fn describe(header: &[u8]) -> Option<String> {
    if header.len() < 20 || &header[..4] != b"\x7fELF" {
        return Some("not an ELF file (not a Linux shared library)".into());
    }
    let wide = header[4] == 2;
    let little = header[5] != 2;
    let half = |at: usize| {
        let bytes = [header[at], header[at + 1]];
        if little {
            u16::from_le_bytes(bytes)
        } else {
            u16::from_be_bytes(bytes)
        }
    };
    let (kind, machine) = (half(16), half(18));
    let what = if kind == ET_DYN {
        "shared object"
    } else {
        match kind {
            1 => "relocatable object, not a shared object",
            2 => "executable, not a shared object",
            4 => "core dump, not a shared object",
            _ => "ELF file of an unknown type, not a shared object",
        }
    };
    if machine == EM_X86_64 && wide && little && kind == ET_DYN {
        return None;
    }
    let architecture = match machine {
        EM_X86_64 if wide => "x86-64".to_string(),
        EM_X86_64 => "x32 (x86-64 with 32-bit pointers)".to_string(),
        3 => "32-bit x86 (i386)".to_string(),
        183 => "64-bit ARM (aarch64)".to_string(),
        40 => "32-bit ARM".to_string(),
        243 if wide => "64-bit RISC-V".to_string(),
        243 => "32-bit RISC-V".to_string(),
        21 => "64-bit PowerPC".to_string(),
        20 => "32-bit PowerPC".to_string(),
        22 => "IBM System/390".to_string(),
        8 => "MIPS".to_string(),
        other => format!(
            "{} machine type {other}",
            if wide { "64-bit" } else { "32-bit" }
        ),
    };
    let article = if architecture.starts_with(['a', 'e', 'i', 'o', 'u', 'x', 'I']) {
        "an"
    } else {
        "a"
    };
    let order = if little { "" } else { " (big-endian)" };
    Some(format!("{article} {architecture}{order} {what}"))
}

/// Refuses a binary that is not an x86-64 shared object, saying what it is.
pub(crate) fn check(path: &Path) -> Result<(), FmuError> {
    match foreign(path) {
        None => Ok(()),
        Some(found) => Err(FmuError::ForeignBinary {
            library: path.to_path_buf(),
            found,
            needed: NEEDED,
        }),
    }
}

/// The Python C-API symbol a loader's message names as undefined, if it names one
/// (`undefined symbol: _Py_NoneStruct`): the library expects to be loaded into a Python
/// process, which provides them.
pub(crate) fn python_symbol(message: &str) -> Option<&str> {
    let (_, rest) = message.split_once("undefined symbol: ")?;
    let symbol = rest.split(|c: char| c.is_whitespace() || c == ',').next()?;
    let python = symbol.starts_with("_Py") || symbol.starts_with("Py");
    python.then_some(symbol)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(class: u8, data: u8, kind: u16, machine: u16) -> Vec<u8> {
        let mut h = vec![0u8; 20];
        h[..4].copy_from_slice(b"\x7fELF");
        h[4] = class;
        h[5] = data;
        let (k, m) = if data == 2 {
            (kind.to_be_bytes(), machine.to_be_bytes())
        } else {
            (kind.to_le_bytes(), machine.to_le_bytes())
        };
        h[16..18].copy_from_slice(&k);
        h[18..20].copy_from_slice(&m);
        h
    }

    #[test]
    fn headers_say_what_the_binary_is() {
        let said = |h: &[u8]| describe(h);
        assert_eq!(said(&header(2, 1, ET_DYN, EM_X86_64)), None);
        assert_eq!(
            said(&header(2, 1, ET_DYN, 183)).as_deref(),
            Some("a 64-bit ARM (aarch64) shared object")
        );
        assert_eq!(
            said(&header(1, 1, ET_DYN, 3)).as_deref(),
            Some("a 32-bit x86 (i386) shared object")
        );
        assert_eq!(
            said(&header(2, 1, 2, EM_X86_64)).as_deref(),
            Some("an x86-64 executable, not a shared object")
        );
        assert_eq!(
            said(&header(2, 2, ET_DYN, 22)).as_deref(),
            Some("an IBM System/390 (big-endian) shared object")
        );
        assert_eq!(
            said(b"MZ\x90\x00 a Windows DLL, not ELF").as_deref(),
            Some("not an ELF file (not a Linux shared library)")
        );
    }

    #[test]
    fn python_symbols_are_recognised() {
        let message = "/tmp/x/binaries/linux64/m.so: undefined symbol: _Py_NoneStruct";
        assert_eq!(python_symbol(message), Some("_Py_NoneStruct"));
        assert_eq!(
            python_symbol("m.so: undefined symbol: PyExc_TypeError"),
            Some("PyExc_TypeError")
        );
        assert_eq!(python_symbol("m.so: undefined symbol: cblas_dgemm"), None);
        assert_eq!(python_symbol("m.so: cannot open shared object file"), None);
    }
}
