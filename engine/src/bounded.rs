//! Reading an input file with a bound: only a regular file is opened, and never more than the
//! limit is read, whatever the file claims its length to be. A device (`/dev/zero`), a FIFO, a
//! socket or a directory is refused before it is opened, so that reading never blocks on a pipe
//! with no writer and never runs until memory is gone.

use std::io::Read;
use std::path::Path;

/// Why an input file was not read.
#[derive(Debug, thiserror::Error)]
pub enum BoundedReadError {
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    #[error("is {0}, not a regular file; give a regular file")]
    NotRegular(&'static str),
    #[error("the file is larger than {limit} bytes, the most this input may hold")]
    TooLarge { limit: u64 },
}

/// What kind of file a path is, in words, for a refusal.
fn kind_in_words(file_type: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_char_device() {
            return "a character device";
        }
        if file_type.is_block_device() {
            return "a block device";
        }
        if file_type.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    if file_type.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Refuses what is not a regular file (following symbolic links).
pub fn check_regular(path: &Path) -> Result<std::fs::Metadata, BoundedReadError> {
    let meta = std::fs::metadata(path)?;
    if meta.is_file() {
        Ok(meta)
    } else {
        Err(BoundedReadError::NotRegular(kind_in_words(
            meta.file_type(),
        )))
    }
}

/// Opens a regular file for reading. The type is checked before opening (opening a FIFO
/// would wait for a writer) and again on the open handle (the path may have been replaced in
/// between); the open itself never blocks.
fn open_regular(path: &Path) -> Result<std::fs::File, BoundedReadError> {
    check_regular(path)?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(BoundedReadError::NotRegular(kind_in_words(
            meta.file_type(),
        )));
    }
    Ok(file)
}

/// The bytes of a regular file of at most `limit` bytes.
pub fn read_bytes(path: &Path, limit: u64) -> Result<Vec<u8>, BoundedReadError> {
    let file = open_regular(path)?;
    let claimed = file.metadata()?.len();
    if claimed > limit {
        return Err(BoundedReadError::TooLarge { limit });
    }
    let mut bytes = Vec::with_capacity(claimed as usize);
    // One byte past the limit tells a file that grew while it was read from one that fits.
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(BoundedReadError::TooLarge { limit });
    }
    Ok(bytes)
}

/// The text of a regular UTF-8 file of at most `limit` bytes.
pub fn read_text(path: &Path, limit: u64) -> Result<String, BoundedReadError> {
    let bytes = read_bytes(path, limit)?;
    String::from_utf8(bytes).map_err(|e| {
        BoundedReadError::Io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_at_the_limit_is_read_and_one_byte_more_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        std::fs::write(&path, b"12345").unwrap();
        assert_eq!(read_bytes(&path, 5).unwrap(), b"12345");
        assert!(matches!(
            read_bytes(&path, 4),
            Err(BoundedReadError::TooLarge { limit: 4 })
        ));
    }

    #[cfg(unix)]
    #[test]
    fn devices_and_directories_are_refused_by_kind() {
        let zero = read_bytes(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(zero.to_string().contains("character device"), "{zero}");
        let dir = tempfile::tempdir().unwrap();
        let err = read_bytes(dir.path(), 1 << 20).unwrap_err();
        assert!(err.to_string().contains("directory"), "{err}");
    }
}
