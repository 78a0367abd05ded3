//! Looking up an FMI function in a loaded library, by the name the standard gives it:
//! what each version's function table ([`crate::fmi2`], [`crate::fmi3`]) is loaded with.

use std::path::Path;

use libloading::Library;

use crate::error::FmuError;

/// Which interfaces' functions a binary must export (those its description declares).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Interfaces {
    pub co_simulation: bool,
    pub model_exchange: bool,
}

/// The function `name` of `library`, if it exports it.
///
/// # Safety
/// `T` must be the function's real type.
pub(crate) unsafe fn optional<T: Copy>(library: &Library, name: &str) -> Option<T> {
    // SAFETY: the caller guarantees the type; the value is a plain function pointer that
    // stays valid as long as the library is loaded, which `Binary` ensures.
    unsafe { library.get::<T>(name.as_bytes()).ok().map(|symbol| *symbol) }
}

/// The function `name` of `library`, which the standard requires it to export.
///
/// # Safety
/// `T` must be the function's real type.
pub(crate) unsafe fn required<T: Copy>(
    library: &Library,
    path: &Path,
    name: &'static str,
) -> Result<T, FmuError> {
    // SAFETY: as for `optional`, whose contract the caller takes on.
    unsafe { optional(library, name) }.ok_or(FmuError::MissingFunction {
        library: path.to_path_buf(),
        function: name,
    })
}
