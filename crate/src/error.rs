//! The core layer's one error type.
//!
//! Everything below the CLI and the wasm boundary returns [`Error`]. Each variant says what was
//! wrong and where (frame index, joint index, byte offset), so a user can fix their input. The
//! web layer turns it into a JS `Error` with the same message; the CLI prints it and exits 1.

use thiserror::Error;

/// Errors of the core: input parsing and validation, fitting, templates.
#[derive(Debug, Error)]
pub enum Error {
    /// The text is not valid JSON or does not have the documented shape.
    #[error("malformed {what} JSON: {source}")]
    Json {
        /// Which document ("per-frame joints", "HandFlow").
        what: &'static str,
        /// The parser's own message, with line and column.
        #[source]
        source: serde_json::Error,
    },
    /// A value in the input is out of its documented range.
    #[error("invalid input at {location}: {reason}")]
    InvalidInput {
        /// Where: "frame 3, hand 0, joint 7", "fps", ...
        location: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Not enough frames with a hand to fit a flow.
    #[error("too few frames: {found} frame(s) with a hand, at least {needed} needed to fit a flow")]
    TooFewFrames {
        /// Frames that had a usable hand.
        found: usize,
        /// Frames required.
        needed: usize,
    },
    /// A HandFlow document of another format version.
    #[error("unsupported HandFlow version {found} (this build reads version {supported})")]
    UnsupportedVersion {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// The template asset is truncated, corrupt or inconsistent.
    #[error("invalid hand template asset: {0}")]
    Template(String),
    /// Degenerate geometry (zero-length bone, collapsed palm) that admits no bone frame.
    #[error("degenerate skeleton: {0}")]
    Degenerate(String),
    /// The least-squares system could not be solved (no confident samples and no ridge).
    #[error("Fourier fit failed: {0}")]
    Fit(String),
    /// An argument to an API call is out of range (track index, option value).
    #[error("invalid argument: {0}")]
    Argument(String),
    /// A glTF export cannot be written (too large, a bone that is not a similarity).
    #[error("glTF export failed: {0}")]
    Export(String),
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn input(location: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidInput { location: location.into(), reason: reason.into() }
    }
}
