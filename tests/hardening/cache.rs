//! A cache file is data, not trust. Each case takes a sound cache entry, breaks its meaning
//! and then re-seals it with a correct SHA-256, so that only the decoder's own checks can
//! catch it; the run must say the entry was not used, rebuild, and give the same report as
//! with no cache at all. The layout edited here is the one `engine/src/map/cache.rs`
//! documents: magic, version, key length, key, payload length, payload, payload SHA-256; the
//! payload starts with the samples per cell, the region table, the configurations' rows.

use sha2::{Digest, Sha256};

use super::{run, stderr};

const SCENARIO: &str = "scenarios/drift-analytic.toml";

struct Layout {
    /// Where the payload starts and how long it is.
    body: usize,
    body_len: usize,
    /// Where the first configuration's rows start in the file.
    first_rows: usize,
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
}

fn layout(bytes: &[u8]) -> Layout {
    let key_len = u64_at(bytes, 12) as usize;
    let body_len_at = 20 + key_len;
    let body = body_len_at + 8;
    let body_len = u64_at(bytes, body_len_at) as usize;
    let regions = u64_at(bytes, body + 4) as usize;
    // samples (4), region count (8), regions (8 each), configuration count (8).
    let first_rows = body + 4 + 8 + 8 * regions + 8;
    Layout {
        body,
        body_len,
        first_rows,
    }
}

/// Recomputes the payload's checksum after an edit.
fn reseal(bytes: &mut [u8], l: &Layout) {
    let digest = Sha256::digest(&bytes[l.body..l.body + l.body_len]);
    let at = l.body + l.body_len;
    bytes[at..at + 32].copy_from_slice(&digest);
}

/// The first count of the first configuration's rows and its width in bytes.
fn first_count(bytes: &[u8], l: &Layout) -> (usize, usize) {
    let rows = u64_at(bytes, l.first_rows) as usize;
    let entries = u64_at(bytes, l.first_rows + 8) as usize;
    let width = bytes[l.first_rows + 16] as usize;
    let ptr = l.first_rows + 17;
    let index = ptr + 4 * (rows + 1);
    (index + 4 * entries, width)
}

struct Case {
    name: &'static str,
    /// Breaks a sound file; the checksum is fixed afterwards unless the case is about it.
    breaks: fn(&mut Vec<u8>, &Layout),
    reseal: bool,
}

const CASES: &[Case] = &[
    Case {
        name: "a row whose counts do not sum to the samples per cell",
        breaks: |b, l| {
            let (at, width) = first_count(b, l);
            // Counts are at least 1: lower one that is above 1, or raise a 1.
            if b[at] > 1 {
                b[at] -= 1;
            } else {
                b[at] += 1;
            }
            assert!(width == 2 || width == 4);
        },
        reseal: true,
    },
    Case {
        name: "a target index past the region table",
        breaks: |b, l| {
            let rows = u64_at(b, l.first_rows) as usize;
            let index = l.first_rows + 17 + 4 * (rows + 1);
            b[index..index + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        },
        reseal: true,
    },
    Case {
        name: "a region id outside the space",
        breaks: |b, l| {
            let first_region = l.body + 4 + 8;
            b[first_region..first_region + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        },
        reseal: true,
    },
    Case {
        name: "a region count larger than the file",
        breaks: |b, l| {
            b[l.body + 4..l.body + 12].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
        },
        reseal: true,
    },
    Case {
        name: "a row count larger than the file",
        breaks: |b, l| {
            b[l.first_rows..l.first_rows + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        },
        reseal: true,
    },
    Case {
        name: "a key length larger than the file",
        breaks: |b, _| b[12..20].copy_from_slice(&u64::MAX.to_le_bytes()),
        reseal: false,
    },
    Case {
        name: "a payload length larger than the file",
        breaks: |b, _| {
            let key_len = u64_at(b, 12) as usize;
            b[20 + key_len..28 + key_len].copy_from_slice(&u64::MAX.to_le_bytes());
        },
        reseal: false,
    },
];

fn report(cache: Option<&str>) -> (std::process::Output, String) {
    let mut args = vec!["run", SCENARIO, "--format", "csv"];
    match cache {
        Some(dir) => args.extend(["--cache-dir", dir]),
        None => args.push("--no-cache"),
    }
    let out = run(&args);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    (out, err)
}

#[test]
fn a_resealed_cache_entry_that_breaks_its_meaning_is_rebuilt() {
    let (fresh, _) = report(None);
    for case in CASES {
        let cache = tempfile::tempdir().unwrap();
        let dir = cache.path().to_str().unwrap();
        report(Some(dir));
        let entries = ccmt_testkit::files_under(cache.path());
        assert_eq!(entries.len(), 1, "{}", case.name);
        let mut bytes = std::fs::read(&entries[0]).unwrap();
        let l = layout(&bytes);
        (case.breaks)(&mut bytes, &l);
        if case.reseal {
            reseal(&mut bytes, &l);
        }
        std::fs::write(&entries[0], &bytes).unwrap();
        let (out, err) = report(Some(dir));
        assert!(
            err.contains("truncated or corrupted"),
            "{}: the entry is not used: {err}",
            case.name
        );
        assert_eq!(out.stdout, fresh.stdout, "{}: the report", case.name);
        // The rebuilt map replaced the broken entry: the next run reads it without a word.
        let (again, quiet) = report(Some(dir));
        assert!(!quiet.contains("corrupted"), "{}: {quiet}", case.name);
        assert_eq!(again.stdout, fresh.stdout);
    }
}

/// A cache entry far larger than any map of its key could be (a sparse file of 1 TiB) is
/// refused by its size, without being read.
#[test]
fn a_huge_cache_entry_is_refused_unread() {
    let cache = tempfile::tempdir().unwrap();
    let dir = cache.path().to_str().unwrap();
    let (fresh, _) = report(Some(dir));
    let entry = &ccmt_testkit::files_under(cache.path())[0];
    let file = std::fs::OpenOptions::new().write(true).open(entry).unwrap();
    file.set_len(1 << 40).unwrap();
    drop(file);
    let started = std::time::Instant::now();
    let (out, err) = report(Some(dir));
    assert!(err.contains("larger than"), "{err}");
    assert_eq!(out.stdout, fresh.stdout);
    assert!(started.elapsed() < std::time::Duration::from_secs(20));
}
