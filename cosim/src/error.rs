//! The error a component reports; the host adds the component's name. A file of its own
//! so that the lifecycle ([`crate::component`]) and the values it is given
//! ([`crate::values`]) can both use it.

/// A failure inside a component, reported with the component's name by the host.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComponentError {
    pub message: String,
}

impl ComponentError {
    pub fn new(message: impl Into<String>) -> Self {
        ComponentError {
            message: message.into(),
        }
    }
}

impl std::fmt::Display for ComponentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ComponentError {}
