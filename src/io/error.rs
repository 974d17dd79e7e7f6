//! The one error type of image output and reading: one line that names the
//! file (the target, never a temporary file) and the problem.

use std::io;
use std::path::{Path, PathBuf};

/// The one error type of output. Its `Display` is one line that names the
/// file and the problem, e.g.
/// `error writing out/x.png: No space left on device (os error 28)`.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("error writing {}: unknown image format {ext:?} (use a .png, .pfm or .exr file name)", path.display())]
    UnknownFormat { path: PathBuf, ext: String },
    #[error("error writing {}: directory {} does not exist (create it first, e.g. `mkdir -p {}`, or choose another output path)", path.display(), dir.display(), dir.display())]
    NoDirectory { path: PathBuf, dir: PathBuf },
    #[error("error writing {}: {} is not a directory", path.display(), dir.display())]
    NotADirectory { path: PathBuf, dir: PathBuf },
    #[error("error writing {}: it is a directory (give a file name, e.g. {})", path.display(), path.join("image.png").display())]
    IsDirectory { path: PathBuf },
    #[error("error writing {}: it is not a regular file (a FIFO, socket or block device cannot be written safely); give a file name", path.display())]
    NotRegular { path: PathBuf },
    #[error("error writing {}: interrupted", path.display())]
    Interrupted { path: PathBuf },
    #[error("error writing {}: cannot create files in directory {}: {source} (check its permissions and free space, or choose another output path)", path.display(), dir.display())]
    NotWritable { path: PathBuf, dir: PathBuf, source: io::Error },
    #[error("error writing {}: cannot create temporary file {}: {source}", path.display(), temp.display())]
    TempFile { path: PathBuf, temp: PathBuf, source: io::Error },
    #[error("error writing {}: {source}", path.display())]
    Write { path: PathBuf, source: io::Error },
    #[error("error writing {}: {message}", path.display())]
    Encode { path: PathBuf, message: String },
    #[error("error reading {}: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    #[error("error reading {}: {message}", path.display())]
    Decode { path: PathBuf, message: String },
}

impl OutputError {
    /// The file the error is about (the target, not a temporary file).
    pub fn path(&self) -> &Path {
        use OutputError::*;
        match self {
            UnknownFormat { path, .. }
            | NoDirectory { path, .. }
            | NotADirectory { path, .. }
            | IsDirectory { path }
            | NotRegular { path }
            | Interrupted { path }
            | NotWritable { path, .. }
            | TempFile { path, .. }
            | Write { path, .. }
            | Encode { path, .. }
            | Read { path, .. }
            | Decode { path, .. } => path,
        }
    }
}

pub(crate) fn encode_err(path: &Path, message: impl Into<String>) -> OutputError {
    OutputError::Encode { path: path.to_path_buf(), message: message.into() }
}
pub(crate) fn decode_err(path: &Path, message: impl Into<String>) -> OutputError {
    OutputError::Decode { path: path.to_path_buf(), message: message.into() }
}
