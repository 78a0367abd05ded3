//! An FMU's shared library, loaded once per unpacked FMU and shared by its instances.
//!
//! Sharing matters for two rules of the standard that are about the binary, not one
//! instance: `fmi2Fatal` / `fmi3Fatal` corrupts *every* instance (so one instance's Fatal
//! stops them all), and `canBeInstantiatedOnlyOncePerProcess` limits the live instances.

use std::mem::ManuallyDrop;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use libloading::Library;

use crate::description::{FmiVersion, ModelDescription};
use crate::error::FmuError;
use crate::symbols::Interfaces;
use crate::{fmi2, fmi3};

/// The C functions of a binary, by FMI version.
pub(crate) enum Api {
    Fmi2(fmi2::Api),
    Fmi3(fmi3::Api),
}

pub(crate) struct Binary {
    pub path: PathBuf,
    pub api: Api,
    /// Set when any instance got Fatal: no FMI function may be called any more.
    fatal: AtomicBool,
    live_instances: AtomicUsize,
    /// Unloaded on drop unless an instance got Fatal (see `Drop`).
    library: ManuallyDrop<Library>,
}

impl Binary {
    /// Loads the library at `path` and looks up the functions of the description's FMI
    /// version and interfaces.
    pub(crate) fn load(path: &Path, description: &ModelDescription) -> Result<Binary, FmuError> {
        let library = open(path)?;
        let interfaces = Interfaces {
            co_simulation: description.co_simulation.is_some(),
            model_exchange: description.model_exchange.is_some(),
        };
        // SAFETY: the binary is the one the model description names for this FMI version,
        // so its functions have the standard's types.
        let api = unsafe {
            match description.fmi_version {
                FmiVersion::Fmi2 => Api::Fmi2(fmi2::Api::load(&library, path, interfaces)?),
                FmiVersion::Fmi3 => Api::Fmi3(fmi3::Api::load(&library, path, interfaces)?),
            }
        };
        Ok(Binary {
            path: path.to_path_buf(),
            api,
            fatal: AtomicBool::new(false),
            live_instances: AtomicUsize::new(0),
            library: ManuallyDrop::new(library),
        })
    }

    pub(crate) fn is_fatal(&self) -> bool {
        self.fatal.load(Ordering::SeqCst)
    }

    pub(crate) fn mark_fatal(&self) {
        self.fatal.store(true, Ordering::SeqCst);
    }
}

impl Drop for Binary {
    fn drop(&mut self) {
        if !self.is_fatal() {
            // SAFETY: the library is dropped once, here, after every instance (each holds
            // an `Arc<Binary>`) and so after every call into it. The function pointers in
            // `api` are never used after this.
            unsafe { ManuallyDrop::drop(&mut self.library) };
        }
        // After Fatal the library stays mapped: its state is corrupted, and unloading runs
        // its destructors and unmaps code that a thread it started may still execute.
    }
}

/// A live instance's place in its binary's count; released on drop.
pub(crate) struct InstanceSlot {
    binary: Arc<Binary>,
}

impl InstanceSlot {
    /// Takes a slot, refused if the binary allows one instance per process and has one.
    pub(crate) fn take(
        binary: &Arc<Binary>,
        only_once_per_process: bool,
        model: &str,
    ) -> Result<InstanceSlot, FmuError> {
        let before = binary.live_instances.fetch_add(1, Ordering::SeqCst);
        let slot = InstanceSlot {
            binary: Arc::clone(binary),
        };
        if only_once_per_process && before > 0 {
            return Err(FmuError::AlreadyInstantiated {
                model: model.to_string(),
            });
        }
        Ok(slot)
    }

    pub(crate) fn binary(&self) -> &Arc<Binary> {
        &self.binary
    }
}

impl Drop for InstanceSlot {
    fn drop(&mut self) {
        self.binary.live_instances.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Opens with `RTLD_NOW`, so that a missing dependency fails here with a message rather
/// than killing the process at the first call that needs it.
#[cfg(unix)]
fn open(path: &Path) -> Result<Library, FmuError> {
    use libloading::os::unix;
    // SAFETY: loading runs the library's initialisers; running the FMU's code is what
    // importing an FMU means, and the caller chose the FMU.
    let library = unsafe { unix::Library::open(Some(path), unix::RTLD_NOW | unix::RTLD_LOCAL) };
    library.map(Library::from).map_err(|error| {
        let message = error.to_string();
        if let Some(symbol) = crate::elf::python_symbol(&message) {
            return FmuError::NeedsPython {
                library: path.to_path_buf(),
                symbol: symbol.to_string(),
            };
        }
        // `dlopen` says "cannot open shared object file" of a file of another machine.
        match crate::elf::foreign(path) {
            Some(found) => FmuError::ForeignBinary {
                library: path.to_path_buf(),
                found,
                needed: crate::elf::NEEDED,
            },
            None => FmuError::LoadLibrary {
                library: path.to_path_buf(),
                message,
            },
        }
    })
}

#[cfg(not(unix))]
fn open(_path: &Path) -> Result<Library, FmuError> {
    Err(FmuError::UnsupportedPlatform {
        platform: std::env::consts::OS.to_string(),
    })
}
