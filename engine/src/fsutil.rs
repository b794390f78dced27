//! Writing files so that nothing is lost: a temporary file in the same directory, synced, then
//! renamed over the target. A reader sees the old file or the new one, never half of either,
//! and a write that fails or is abandoned leaves nothing behind.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporary files being written now, and whether the process has given them up: a
/// process that must end at once (an interrupt that its computation did not notice in time)
/// removes them with `abandon_all` and no file is renamed into place after that.
static PENDING: Mutex<Pending> = Mutex::new(Pending {
    files: Vec::new(),
    abandoned: false,
});

struct Pending {
    files: Vec<PathBuf>,
    abandoned: bool,
}

fn pending() -> std::sync::MutexGuard<'static, Pending> {
    PENDING
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes every temporary file being written and refuses every later commit, for a process
/// about to end without unwinding. The lock is kept, so a commit in flight on another thread
/// either finished before this call or never renames.
pub fn abandon_all() {
    let mut guard = pending();
    guard.abandoned = true;
    for file in guard.files.drain(..) {
        let _ = std::fs::remove_file(file);
    }
    std::mem::forget(guard);
}

/// A file being written; it takes the target's name only at `commit`. A target that is a
/// device or a FIFO (`/dev/stdout`, `/dev/null`, a named pipe) is written into directly, since
/// renaming over it would replace the device node instead of writing to it; a target that is
/// a symbolic link has the file it points to replaced, and the link is kept.
pub struct AtomicFile {
    /// Taken by `commit`.
    sink: Option<Sink>,
}

enum Sink {
    /// A temporary file beside the target, renamed over it at `commit`.
    Temporary {
        path: PathBuf,
        file: BufWriter<tempfile::NamedTempFile>,
    },
    /// A device or FIFO, written as it goes.
    Direct(BufWriter<std::fs::File>),
}

impl AtomicFile {
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Self::create_as(path, true)
    }

    /// A file that always replaces what `path` names, whatever it is (a FIFO or a link
    /// where a file of the program's own belongs, as in its cache, is replaced, never opened).
    pub fn create_replacing(path: &Path) -> std::io::Result<Self> {
        Self::create_as(path, false)
    }

    fn create_as(path: &Path, through_devices_and_links: bool) -> std::io::Result<Self> {
        let destination = if through_devices_and_links {
            destination(path)?
        } else {
            Destination::Replace(path.to_path_buf())
        };
        let path = match destination {
            Destination::Replace(path) => path,
            Destination::Direct => {
                // Appending: a terminal or a pipe ignores it, and a shell's `>>` file behind
                // /dev/stdout keeps what was there.
                let file = std::fs::OpenOptions::new().append(true).open(path)?;
                return Ok(Self {
                    sink: Some(Sink::Direct(BufWriter::new(file))),
                });
            }
        };
        let mut builder = tempfile::Builder::new();
        builder.prefix(".ccmt-").suffix(".tmp");
        // A new file gets the permissions any new file would (0666 less the umask), not the
        // temporary file's 0600; a replaced file keeps its own.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&path).map_or(0o666, |m| m.permissions().mode() & 0o7777);
            builder.permissions(std::fs::Permissions::from_mode(mode));
        }
        let mut registry = pending();
        if registry.abandoned {
            return Err(abandoned());
        }
        let file = builder.tempfile_in(directory(&path))?;
        registry.files.push(file.path().to_path_buf());
        drop(registry);
        Ok(Self {
            sink: Some(Sink::Temporary {
                path,
                file: BufWriter::new(file),
            }),
        })
    }

    /// Flushes, syncs and renames the file into place (a device is only flushed).
    pub fn commit(mut self) -> std::io::Result<()> {
        let (path, file) = match self.sink.take().expect("committed once") {
            Sink::Direct(mut file) => return file.flush(),
            Sink::Temporary { path, file } => (path, file),
        };
        let file = file.into_inner().map_err(|e| e.into_error())?;
        file.as_file().sync_all()?;
        let mut registry = pending();
        let temporary = file.path().to_path_buf();
        registry.files.retain(|f| *f != temporary);
        if registry.abandoned {
            return Err(abandoned());
        }
        file.persist(&path).map_err(|e| e.error)?;
        drop(registry);
        // The rename itself is durable once the directory is synced.
        if let Ok(d) = std::fs::File::open(directory(&path)) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

fn abandoned() -> std::io::Error {
    std::io::Error::other("the process is ending; nothing more is written")
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // An abandoned write: the temporary file removes itself; forget it here.
        if let Some(Sink::Temporary { file, .. }) = &self.sink {
            let temporary = file.get_ref().path().to_path_buf();
            pending().files.retain(|f| *f != temporary);
        }
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.sink.as_mut().expect("not yet committed") {
            Sink::Temporary { file, .. } => file.write(buf),
            Sink::Direct(file) => file.write(buf),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.sink.as_mut().expect("not yet committed") {
            Sink::Temporary { file, .. } => file.flush(),
            Sink::Direct(file) => file.flush(),
        }
    }
}

/// How a path is written.
enum Destination {
    /// Into a temporary file renamed over this path: the end of the path's chain of links.
    Replace(PathBuf),
    /// Into the path itself: a device, a FIFO, or a file another process holds open
    /// (`/dev/stdout` and `/proc/self/fd/N` name an open file, not a place in a directory).
    Direct,
}

fn destination(path: &Path) -> std::io::Result<Destination> {
    if let Ok(meta) = std::fs::metadata(path)
        && !meta.is_file()
        && !meta.is_dir()
    {
        return Ok(Destination::Direct);
    }
    let mut current = path.to_path_buf();
    // The limit Linux puts on a chain of links.
    for _ in 0..40 {
        if current.starts_with("/proc") || current.starts_with("/dev/fd") {
            return Ok(Destination::Direct);
        }
        match std::fs::symlink_metadata(&current) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let target = std::fs::read_link(&current)?;
                current = if target.is_absolute() {
                    target
                } else {
                    directory(&current).join(target)
                };
            }
            // A dangling link ends at the path it names, which the write creates.
            _ => return Ok(Destination::Replace(current)),
        }
    }
    Err(std::io::Error::other(format!(
        "{}: too many levels of symbolic links",
        path.display()
    )))
}

fn directory(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes a whole file atomically, replacing whatever the path names.
pub fn replace_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = AtomicFile::create_replacing(path)?;
    file.write_all(bytes)?;
    file.commit()
}

/// Writes a whole file atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit()
}

/// Writes a file atomically with whatever `fill` writes into it; on an error nothing is left.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    fill(&mut file)?;
    file.commit()
}
