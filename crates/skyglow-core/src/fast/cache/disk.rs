//! The kernel cache's files, shared by every process that uses the same directory.
//!
//! - A writer writes a whole file under a unique temporary name in the same directory and renames
//!   it into place, so that a reader sees the old file or the new one, never a part. Two writers
//!   of one key write the same rings (a ring depends only on its key), so the last rename loses
//!   nothing the other had not merged ([`super::rings`] merges what is on disk before writing).
//! - A reader checks the file's format line, its key in full and a checksum of the rest, so a
//!   file cut short (a full disk, a power cut) or of another key is a miss, never a wrong ring.
//! - A reader touches the file's modification time, and a writer prunes the directory to its size
//!   bound by removing the least recently used files first (and temporary files a killed process
//!   left behind).
//! - A directory that cannot be written (read-only, full, not a directory) turns the disk cache
//!   off there for the rest of the process with one warning on stderr: the kernels stay in memory.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, SystemTime};

/// The folder of the cache directory that holds the cache's files.
const FOLDER: &str = "kernels";

/// How a temporary file of the cache starts: a writer's file before its rename.
const PARTIAL_PREFIX: &str = ".partial-";

/// A temporary file older than this was left by a process that was killed while writing.
const STALE_PARTIAL: Duration = Duration::from_secs(3600);

/// The file extensions of the cache's records.
pub(super) const RINGS_EXTENSION: &str = "rings";
pub(super) const FIELD_EXTENSION: &str = "field";

/// The folders a write failed in: the disk cache is off there for this process (the warning
/// said so).
fn failed_folders() -> &'static Mutex<HashSet<PathBuf>> {
    static FAILED: OnceLock<Mutex<HashSet<PathBuf>>> = OnceLock::new();
    FAILED.get_or_init(Default::default)
}

fn folder_of(path: &Path) -> PathBuf {
    path.parent().unwrap_or(Path::new(".")).to_path_buf()
}

/// The cache file of `key` with `extension` in `dir`: named by a hash of the key, which the file
/// also holds in full.
pub(super) fn record_file(dir: &Path, key: &str, extension: &str) -> PathBuf {
    dir.join(FOLDER)
        .join(format!("{:016x}.{extension}", super::hash(key.as_bytes())))
}

/// The cache's files under `dir` (only those: the directory may be shared), temporary files of
/// writers included.
pub(super) fn cache_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir.join(FOLDER))
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| is_record(p) || is_partial(p))
                .collect()
        })
        .unwrap_or_default()
}

fn is_record(path: &Path) -> bool {
    path.extension()
        .is_some_and(|x| x == RINGS_EXTENSION || x == FIELD_EXTENSION)
}

fn is_partial(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with(PARTIAL_PREFIX))
}

/// Write a cache file whole or not at all (`magic`, `key` in full, `payload`, then a checksum of
/// all of it), then prune the directory to `max_bytes`. A failure turns disk writes off for the
/// process with one warning; nothing is returned because a cache that cannot be written costs the
/// next run a rebuild, nothing more.
pub(super) fn write_record(path: &Path, magic: &[u8], key: &str, payload: &[u8], max_bytes: u64) {
    if writes_are_off(path) {
        return;
    }
    match try_write(path, &encode(magic, key, payload)) {
        Ok(()) => prune(&folder_of(path), max_bytes, path),
        Err(e) => writes_failed(path, &e),
    }
}

/// The bytes of a record: `magic`, the key's length and the key, `payload`, and the FNV-1a hash
/// of everything before it.
fn encode(magic: &[u8], key: &str, payload: &[u8]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(magic.len() + 16 + key.len() + payload.len());
    bytes.extend_from_slice(magic);
    bytes.extend_from_slice(&(key.len() as u64).to_le_bytes());
    bytes.extend_from_slice(key.as_bytes());
    bytes.extend_from_slice(payload);
    let sum = super::hash(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    bytes
}

fn try_write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let _writing = crate::files::hold_writes();
    // A unique name of this writer's own (tempfile's random suffix), in the same directory so
    // that the rename is atomic.
    let mut file = tempfile::Builder::new()
        .prefix(PARTIAL_PREFIX)
        .tempfile_in(dir)?;
    file.write_all(bytes)?;
    file.flush()?;
    file.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// The disk cache in `path`'s folder is off for this process: say so once.
fn writes_failed(path: &Path, e: &std::io::Error) {
    let folder = folder_of(path);
    let first = failed_folders()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(folder.clone());
    if first {
        let dir = folder.parent().unwrap_or(&folder);
        eprintln!(
            "skyglow: warning: the kernel cache in {} cannot be written ({e}); kernels are kept in memory for the rest of this run",
            dir.display()
        );
    }
}

/// Whether a write to `path`'s folder failed in this process, so that the disk cache is off
/// there ([`write_record`]).
pub(super) fn writes_are_off(path: &Path) -> bool {
    failed_folders()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .contains(&folder_of(path))
}

/// The payload of the cache file at `path`, if it is a whole one of `magic` for `key`; a hit
/// marks the file as recently used.
pub(super) fn read_record(path: &Path, magic: &[u8], key: &str) -> Option<Vec<u8>> {
    let bytes = std::fs::read(path).ok()?;
    let payload = decode(&bytes, magic, key)?.to_vec();
    touch(path);
    Some(payload)
}

/// The payload of `bytes` if they are a whole record of `magic` for `key` ([`encode`]).
fn decode<'a>(bytes: &'a [u8], magic: &[u8], key: &str) -> Option<&'a [u8]> {
    let (body, sum) = bytes.split_at_checked(bytes.len().checked_sub(8)?)?;
    if super::hash(body).to_le_bytes() != sum {
        return None;
    }
    let rest = body.strip_prefix(magic)?;
    let (len, rest) = rest.split_at_checked(8)?;
    let key_len = usize::try_from(u64::from_le_bytes(len.try_into().ok()?)).ok()?;
    let (stored_key, payload) = rest.split_at_checked(key_len)?;
    (stored_key == key.as_bytes()).then_some(payload)
}

/// Mark `path` as just used (its modification time), for the least-recently-used pruning. A
/// cache that cannot be written (read-only) keeps its old times.
fn touch(path: &Path) {
    if let Ok(file) = std::fs::File::options().append(true).open(path) {
        let _ = file.set_modified(SystemTime::now());
    }
}

/// Remove the least recently used records of `folder` until its records take at most
/// `max_bytes`, never `keep` (the record just written); and temporary files older than
/// [`STALE_PARTIAL`] (a writer killed before its rename).
fn prune(folder: &Path, max_bytes: u64, keep: &Path) {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    let now = SystemTime::now();
    let mut records: Vec<(SystemTime, u64, PathBuf)> = Vec::new();
    for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        let Ok(meta) = std::fs::metadata(&path) else {
            continue; // removed by another process meanwhile
        };
        let modified = meta.modified().unwrap_or(now);
        if is_partial(&path) {
            if now.duration_since(modified).unwrap_or_default() > STALE_PARTIAL {
                let _ = std::fs::remove_file(&path);
            }
        } else if is_record(&path) {
            records.push((modified, meta.len(), path));
        }
    }
    let mut total: u64 = records.iter().map(|(_, len, _)| len).sum();
    records.sort_by_key(|(modified, _, _)| *modified);
    for (_, len, path) in records {
        if total <= max_bytes {
            break;
        }
        // Another process may have removed it already: either way it is gone.
        if path != keep && (std::fs::remove_file(&path).is_ok() || !path.exists()) {
            total = total.saturating_sub(len);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_round_trips_and_a_cut_a_flipped_byte_or_another_key_is_a_miss() {
        let bytes = encode(b"magic\n", "key a", &[1, 2, 3, 4, 5, 6, 7, 8]);
        assert_eq!(
            decode(&bytes, b"magic\n", "key a"),
            Some(&[1, 2, 3, 4, 5, 6, 7, 8][..])
        );
        assert_eq!(decode(&bytes, b"magic\n", "key b"), None);
        assert_eq!(decode(&bytes, b"other\n", "key a"), None);
        for cut in 0..bytes.len() {
            assert_eq!(
                decode(&bytes[..cut], b"magic\n", "key a"),
                None,
                "cut at {cut}"
            );
        }
        let mut flipped = bytes.clone();
        flipped[20] ^= 1;
        assert_eq!(decode(&flipped, b"magic\n", "key a"), None);
    }

    #[test]
    fn pruning_removes_the_least_recently_used_first_and_stale_partials() {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let folder = dir.path();
        let old = SystemTime::now() - Duration::from_secs(10_000);
        let mut paths = Vec::new();
        for i in 0..5u64 {
            let path = folder.join(format!("{i}.rings"));
            std::fs::write(&path, vec![0u8; 1000]).expect("written");
            let file = std::fs::File::options()
                .append(true)
                .open(&path)
                .expect("open");
            // File 0 is the least recently used, file 4 the most.
            file.set_modified(old + Duration::from_secs(i * 100))
                .expect("time");
            paths.push(path);
        }
        let stale = folder.join(".partial-abc");
        std::fs::write(&stale, b"half").expect("written");
        std::fs::File::options()
            .append(true)
            .open(&stale)
            .expect("open")
            .set_modified(old)
            .expect("time");
        let fresh = folder.join(".partial-def");
        std::fs::write(&fresh, b"being written").expect("written");
        let other = folder.join("notes.txt");
        std::fs::write(&other, vec![0u8; 10_000]).expect("written");

        // Reading file 1 makes it recent; the bound keeps three files' worth.
        touch(&paths[1]);
        prune(folder, 3000, &paths[0]);
        let exists: Vec<bool> = paths.iter().map(|p| p.exists()).collect();
        // File 0 is the one just written (kept), 2 and 3 the least recently used after it.
        assert_eq!(exists, [true, true, false, false, true]);
        assert!(!stale.exists() && fresh.exists() && other.exists());
    }
}
