//! The framing of the map cache's files (`cache`, `footprint_cache`): `MAGIC`, the format
//! version, the full key text (compared, not just hashed), the payload's length, the payload,
//! and the payload's SHA-256. `unseal` checks all of it before it hands out the payload;
//! what the payload holds is each file's own.

use sha2::{Digest, Sha256};

use super::csr::Reader;

/// What kind of file, and which layout of it.
#[derive(Debug, Clone, Copy)]
pub struct Format {
    pub magic: &'static [u8; 8],
    pub version: u32,
}

/// Why a file's framing was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unsealed {
    /// It does not start with the format's magic bytes.
    NotOurs,
    /// Another format version (the one the file gives).
    OtherVersion(u32),
    TruncatedHeader,
    TruncatedKey,
    /// The key it was written under is another.
    OtherKey,
    TruncatedPayload,
    TruncatedChecksum,
    TrailingBytes,
    ChecksumMismatch,
}

/// The file for `body` under `key`.
pub fn seal(format: Format, key: &str, body: &[u8]) -> Vec<u8> {
    let mut file = Vec::with_capacity(body.len() + key.len() + 64);
    file.extend(format.magic);
    file.extend(format.version.to_le_bytes());
    file.extend((key.len() as u64).to_le_bytes());
    file.extend(key.as_bytes());
    file.extend((body.len() as u64).to_le_bytes());
    file.extend(body);
    file.extend(Sha256::digest(body));
    file
}

/// The payload of a file written by `seal` with the same format and key.
pub fn unseal<'a>(format: Format, key: &str, bytes: &'a [u8]) -> Result<&'a [u8], Unsealed> {
    let mut r = Reader::new(bytes);
    if r.take(8) != Some(format.magic.as_slice()) {
        return Err(Unsealed::NotOurs);
    }
    let version = r.u32().ok_or(Unsealed::TruncatedHeader)?;
    if version != format.version {
        return Err(Unsealed::OtherVersion(version));
    }
    let length = |r: &mut Reader<'_>| {
        r.u64()
            .and_then(|n| usize::try_from(n).ok())
            .ok_or(Unsealed::TruncatedHeader)
    };
    let key_len = length(&mut r)?;
    let stored_key = r.take(key_len).ok_or(Unsealed::TruncatedKey)?;
    if stored_key != key.as_bytes() {
        return Err(Unsealed::OtherKey);
    }
    let body_len = length(&mut r)?;
    let body = r.take(body_len).ok_or(Unsealed::TruncatedPayload)?;
    let digest = r.take(32).ok_or(Unsealed::TruncatedChecksum)?;
    if !r.is_empty() {
        return Err(Unsealed::TrailingBytes);
    }
    if Sha256::digest(body).as_slice() != digest {
        return Err(Unsealed::ChecksumMismatch);
    }
    Ok(body)
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: Format = Format {
        magic: b"CCMTTEST",
        version: 3,
    };

    #[test]
    fn a_sealed_file_opens_only_as_written() {
        let body = b"the payload".to_vec();
        let file = seal(F, "key text", &body);
        assert_eq!(unseal(F, "key text", &file), Ok(body.as_slice()));
        assert_eq!(unseal(F, "other key", &file), Err(Unsealed::OtherKey));
        let other = Format {
            magic: b"CCMTELSE",
            ..F
        };
        assert_eq!(unseal(other, "key text", &file), Err(Unsealed::NotOurs));
        let newer = Format { version: 4, ..F };
        assert_eq!(
            unseal(newer, "key text", &file),
            Err(Unsealed::OtherVersion(3))
        );
        let mut longer = file.clone();
        longer.push(0);
        assert_eq!(unseal(F, "key text", &longer), Err(Unsealed::TrailingBytes));
        // Every flipped bit is refused, and every cut.
        for i in 0..file.len() {
            for bit in 0..8 {
                let mut bad = file.clone();
                bad[i] ^= 1 << bit;
                assert!(unseal(F, "key text", &bad).is_err(), "byte {i} bit {bit}");
            }
            assert!(unseal(F, "key text", &file[..i]).is_err(), "cut at {i}");
        }
        let mut flipped = file.clone();
        let payload_at = 8 + 4 + 8 + "key text".len() + 8;
        flipped[payload_at] ^= 1;
        assert_eq!(
            unseal(F, "key text", &flipped),
            Err(Unsealed::ChecksumMismatch)
        );
    }
}
