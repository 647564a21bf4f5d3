//! Why a plot could not be made.

/// Why a plot could not be made. Every message names the output file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The input is inconsistent (lengths, ranges, image size).
    #[error("{path}: cannot plot: {reason}")]
    Invalid {
        /// the target file
        path: String,
        /// what is wrong
        reason: String,
    },
    /// The embedded font could not be registered.
    #[error("{path}: cannot plot: the embedded font (assets/DejaVuSans.ttf) is not a valid font")]
    Font {
        /// the target file
        path: String,
    },
    /// plotters failed while drawing.
    #[error("{path}: drawing failed: {message}")]
    Draw {
        /// the target file
        path: String,
        /// plotters' message
        message: String,
    },
    /// The file could not be written (nothing is left behind).
    #[error("{path}: cannot write output: {source}")]
    Write {
        /// the target file
        path: String,
        /// the OS error
        source: std::io::Error,
    },
}
