//! What the writing machinery does, and why: a failed or interrupted write
//! never leaves a truncated file, and an interrupted command leaves no file
//! at all.
//!
//! Every write goes through [`write_atomic_with`]: the encoder streams into a
//! temporary file in the target's directory (no second copy of the image in
//! memory), then `fsync`, `rename` over the target. A reader of the target
//! sees the old file or the new one, never a part of one. The temporary files
//! in flight and the outputs written are recorded, so an interrupted command
//! can remove them all ([`abandon_outputs`]).

use crate::io::error::OutputError;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Cursor, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What the streaming encoders write to: a file (or, for a device, a buffer).
pub trait WriteSeek: Write + Seek {}
impl<T: Write + Seek> WriteSeek for T {}

/// Serialises writes in this process, so one temporary name per target and
/// process ([`temp_path_for`]) is enough.
static WRITE_LOCK: Mutex<()> = Mutex::new(());

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The temporary file a write to `path` goes through:
/// `<dir>/.<name>.<pid>.tmp`, in the same directory so the final `rename`
/// stays on one file system. After an interrupted write (a kill between
/// creating and renaming) this hidden file may be left; the target is not.
pub fn temp_path_for(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "output".into());
    parent_dir(path).join(format!(".{name}.{}.tmp", std::process::id()))
}

/// Where a write to `path` really goes.
enum Target {
    /// A regular file (existing or not): write a temporary file and rename
    /// it over this path (the symlink's target when `path` is a symlink).
    Atomic(PathBuf),
    /// Something that is not a regular file (a device such as `/dev/full`, a
    /// pipe): written to directly, since it cannot be replaced by a rename.
    Direct,
}

fn classify(path: &Path) -> Result<Target, OutputError> {
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(OutputError::IsDirectory { path: path.to_path_buf() }),
        Ok(m) if is_char_device(&m) => Ok(Target::Direct),
        // A FIFO would block the write (and the process) until a reader
        // comes; a socket or block device is no place for an image.
        Ok(m) if !m.is_file() => Err(OutputError::NotRegular { path: path.to_path_buf() }),
        Ok(_) => {
            let is_link = fs::symlink_metadata(path).map(|m| m.file_type().is_symlink()).unwrap_or(false);
            if is_link {
                let real =
                    fs::canonicalize(path).map_err(|e| OutputError::Write { path: path.to_path_buf(), source: e })?;
                Ok(Target::Atomic(real))
            } else {
                Ok(Target::Atomic(path.to_path_buf()))
            }
        }
        Err(_) => {
            let dir = parent_dir(path);
            match fs::metadata(&dir) {
                Ok(m) if m.is_dir() => Ok(Target::Atomic(path.to_path_buf())),
                Ok(_) => Err(OutputError::NotADirectory { path: path.to_path_buf(), dir }),
                Err(e) if e.kind() == io::ErrorKind::NotFound => {
                    // A file somewhere up the chain gives ENOTDIR-like NotFound
                    // on some systems; name the first ancestor that is a file.
                    let mut a = dir.parent();
                    while let Some(p) = a {
                        if p.as_os_str().is_empty() {
                            break;
                        }
                        if let Ok(m) = fs::metadata(p) {
                            if !m.is_dir() {
                                return Err(OutputError::NotADirectory {
                                    path: path.to_path_buf(),
                                    dir: p.to_path_buf(),
                                });
                            }
                            break;
                        }
                        a = p.parent();
                    }
                    Err(OutputError::NoDirectory { path: path.to_path_buf(), dir })
                }
                Err(e) if e.raw_os_error() == Some(20) => {
                    // ENOTDIR: a component of the directory is a file.
                    Err(OutputError::NotADirectory { path: path.to_path_buf(), dir })
                }
                Err(e) => Err(OutputError::NotWritable { path: path.to_path_buf(), dir, source: e }),
            }
        }
    }
}

#[cfg(unix)]
fn is_char_device(m: &fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    m.file_type().is_char_device()
}

#[cfg(not(unix))]
fn is_char_device(_: &fs::Metadata) -> bool {
    false
}

// ---------------------------------------------------------------------------
// What this process wrote, for interrupts
// ---------------------------------------------------------------------------

/// The temporary files being written and the outputs finished by this
/// process. An interrupted command removes them all ([`abandon_outputs`]),
/// so Ctrl-C leaves no output, whichever stage it lands in.
struct Written {
    temps: Vec<PathBuf>,
    outputs: Vec<PathBuf>,
    /// Set by [`abandon_outputs`]: no write may finish any more.
    abandoned: bool,
    /// Set by [`seal_outputs`]: the command is done; keep what it wrote.
    sealed: bool,
}

static WRITTEN: Mutex<Written> =
    Mutex::new(Written { temps: Vec::new(), outputs: Vec::new(), abandoned: false, sealed: false });

fn written() -> std::sync::MutexGuard<'static, Written> {
    WRITTEN.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file in flight and every output this process
/// wrote, and makes any write still running fail instead of finishing.
/// Returns false (and removes nothing) when [`seal_outputs`] came first.
/// For an interrupt handler: call it, then exit.
pub fn abandon_outputs() -> bool {
    let mut w = written();
    if w.sealed {
        return false;
    }
    w.abandoned = true;
    for p in w.temps.iter().chain(w.outputs.iter()) {
        let _ = fs::remove_file(p);
    }
    true
}

/// The command has finished: a later [`abandon_outputs`] leaves its outputs.
/// Returns false when an interrupt abandoned them first.
pub fn seal_outputs() -> bool {
    let mut w = written();
    w.sealed = !w.abandoned;
    w.sealed
}

/// Records `temp` before it is created, so an interrupt from here on removes it.
fn track_temp(temp: &Path) -> Result<(), ()> {
    let mut w = written();
    if w.abandoned {
        return Err(());
    }
    w.temps.push(temp.to_path_buf());
    Ok(())
}

fn untrack_temp(temp: &Path) {
    written().temps.retain(|p| p != temp);
}

/// Renames `temp` over `real` and records `real` as written, in one step
/// under the record's lock, so an interrupt sees the one or the other.
fn commit(temp: &Path, real: &Path) -> io::Result<()> {
    let mut w = written();
    if w.abandoned {
        return Err(io::Error::new(io::ErrorKind::Interrupted, "interrupted"));
    }
    fs::rename(temp, real)?;
    w.temps.retain(|p| p != temp);
    w.outputs.push(real.to_path_buf());
    Ok(())
}

/// Checks, before rendering, that `path` can be written: its directory
/// exists, and a file can be created and removed there (a probe file next to
/// the target). A path that exists and is not a regular file (a device) is
/// only checked to open for writing when it is a character device. The error
/// says what is wrong and how to fix it. Does not check the extension; see
/// [`check_output`](crate::io::check_output).
pub fn check_writable(path: &Path) -> Result<(), OutputError> {
    match classify(path)? {
        Target::Direct => {
            #[cfg(unix)]
            {
                use std::os::unix::fs::FileTypeExt;
                let is_char = fs::metadata(path).map(|m| m.file_type().is_char_device()).unwrap_or(false);
                if is_char {
                    OpenOptions::new()
                        .write(true)
                        .open(path)
                        .map_err(|e| OutputError::Write { path: path.to_path_buf(), source: e })?;
                }
            }
            Ok(())
        }
        Target::Atomic(real) => {
            let dir = parent_dir(&real);
            let name = real.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let probe = dir.join(format!(".{name}.{}.check.tmp", std::process::id()));
            track_temp(&probe).map_err(|_| OutputError::Interrupted { path: path.to_path_buf() })?;
            let r = match OpenOptions::new().write(true).create(true).truncate(true).open(&probe) {
                Ok(f) => {
                    drop(f);
                    let _ = fs::remove_file(&probe);
                    Ok(())
                }
                Err(e) => Err(OutputError::NotWritable { path: path.to_path_buf(), dir, source: e }),
            };
            untrack_temp(&probe);
            r
        }
    }
}

/// Writes `bytes` to `path` so that a failure leaves the previous file (or
/// none), never a truncated one: the bytes go to [`temp_path_for`]`(path)`,
/// which is `fsync`ed and renamed over `path` (an existing file's permission
/// bits are kept). On any error the temporary file is removed. A `path` that
/// is a character device (`/dev/full`, `/dev/null`) is written directly and
/// its error reported; any other non-regular file (a FIFO) is refused.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic_with(path, |w| {
        w.write_all(bytes).map_err(|e| OutputError::Write { path: path.to_path_buf(), source: e })
    })
}

/// [`write_bytes_atomic`] for a writer that streams its bytes: `fill`
/// writes the file's content to the temporary file through a buffer (to a
/// buffer in memory, then the device, for a character device).
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn WriteSeek) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let _guard = WRITE_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let werr = |e: io::Error| OutputError::Write { path: path.to_path_buf(), source: e };
    let real = match classify(path)? {
        Target::Direct => {
            // A device cannot seek back (EXR does): fill a buffer first.
            let mut buf = Cursor::new(Vec::new());
            fill(&mut buf)?;
            let mut f = OpenOptions::new().write(true).open(path).map_err(werr)?;
            f.write_all(buf.get_ref()).map_err(werr)?;
            return f.flush().map_err(werr);
        }
        Target::Atomic(real) => real,
    };
    let temp = temp_path_for(&real);
    track_temp(&temp).map_err(|_| OutputError::Interrupted { path: path.to_path_buf() })?;
    let result = write_temp(path, &real, &temp, fill);
    if result.is_err() {
        let _ = fs::remove_file(&temp);
        untrack_temp(&temp);
    }
    result?;
    // Make the rename durable; not every file system allows this.
    if let Ok(d) = File::open(parent_dir(&real)) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The body of [`write_atomic_with`]: create `temp`, fill it, sync it, and
/// rename it over `real`.
fn write_temp(
    path: &Path,
    real: &Path,
    temp: &Path,
    fill: impl FnOnce(&mut dyn WriteSeek) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let werr = |e: io::Error| OutputError::Write { path: path.to_path_buf(), source: e };
    let f = match OpenOptions::new().write(true).create(true).truncate(true).open(temp) {
        Ok(f) => f,
        Err(e) => {
            return Err(match e.kind() {
                io::ErrorKind::PermissionDenied => {
                    OutputError::NotWritable { path: path.to_path_buf(), dir: parent_dir(real), source: e }
                }
                _ => OutputError::TempFile { path: path.to_path_buf(), temp: temp.to_path_buf(), source: e },
            })
        }
    };
    let mut w = BufWriter::with_capacity(1 << 16, f);
    fill(&mut w)?;
    let f = w.into_inner().map_err(|e| werr(e.into_error()))?;
    f.sync_all().map_err(werr)?;
    if let Ok(m) = fs::metadata(real) {
        let _ = f.set_permissions(m.permissions());
    }
    drop(f);
    commit(temp, real).map_err(|e| match e.kind() {
        io::ErrorKind::Interrupted => OutputError::Interrupted { path: path.to_path_buf() },
        _ => werr(e),
    })
}
