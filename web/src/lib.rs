//! The browser view of the bench: an HTTP server on its own threads that serves the
//! page (embedded in the binary), the live feed of a running run
//! (`orchestrator run --serve`) and the runs folder (`orchestrator serve`).

pub mod control;
pub mod live;
pub mod runs;
mod server;

pub use server::{Site, WebServer};

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum WebError {
    #[error("cannot listen on {addr}: {reason}")]
    Bind { addr: String, reason: String },
    #[error("cannot make the access token: {0}")]
    Token(std::io::Error),
    #[error(transparent)]
    RunsFolder(std::io::Error),
}

/// A request refused: its HTTP status and the text the page shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Reject {
    pub status: u16,
    pub message: String,
}

impl Reject {
    pub fn new(status: u16, message: impl Into<String>) -> Reject {
        Reject {
            status,
            message: message.into(),
        }
    }
    pub fn bad(message: impl Into<String>) -> Reject {
        Reject::new(400, message)
    }
    pub fn forbidden(message: impl Into<String>) -> Reject {
        Reject::new(403, message)
    }
    pub fn not_found(message: impl Into<String>) -> Reject {
        Reject::new(404, message)
    }
    pub fn server(message: impl Into<String>) -> Reject {
        Reject::new(500, message)
    }
}
