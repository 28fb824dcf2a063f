//! The response kernels' rings kept between renders: in memory for the life of the process (the
//! viewer's next edit), and on disk between runs (the next render of a scene of the same kind).
//!
//! A ring is one distance's grid of a kernel ([`crate::fast::field`]); it depends only on what its
//! key says: the towns' kind (atmosphere, emission law, height, effects), the grid, the direct
//! rule, the ring's distance, and the model's code. The key holds all of them in full, so a
//! different K, tolerance or model version misses and builds anew; no stale ring is ever reused.
//! A file that cannot be read, is cut short or holds another key is ignored and rewritten.
//!
//! Many processes may share one cache directory ([`disk`]: whole files renamed into place, a
//! checksum, a size bound with least-recently-used pruning; a directory that cannot be written
//! turns the disk cache off with one warning).
//!
//! Beside the rings, a field of towns leaves a record of where its build ended (its last round's
//! resolutions and the result of its self-check: [`field_record`]), keyed by everything the field
//! depends on, its towns included, so that the next build of the same field (the next render of
//! the same scene) is that last round alone, with no integrand evaluated.
//!
//! Where the disk cache lives is the front end's choice, a [`KernelCache`] it installs: the
//! command line and the viewer take the user's cache directory ([`KernelCache::user`]), a test a
//! temporary one. A process that installs none keeps its kernels in memory only: the library
//! itself reads no environment variable and writes no file.

mod disk;

use disk::{FIELD_EXTENSION, RINGS_EXTENSION, read_record, record_file, write_record};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

/// One ring's grid: ln(T + floor) at its nodes, and the floor.
#[derive(Debug, Clone, PartialEq)]
pub struct RingValues {
    /// The floor added before the logarithm, cd km⁻².
    pub floor: f64,
    /// ln(T + floor) at the grid's nodes, row-major.
    pub values: Vec<f64>,
}

/// The rings of one kernel grid (a key), by ring index.
type Rings = BTreeMap<i64, Arc<RingValues>>;

/// The memory cache holds at most this many ring values (8 bytes each: 64 MiB; a render kernel
/// at 1 % is about 100,000) before it starts afresh.
const MEMORY_LIMIT_VALUES: usize = 8 << 20;

/// The first line of a rings file: its format.
const MAGIC: &[u8] = b"skyglow kernel rings v2\n";

/// The first line of a field's file ([`field_record`]): its format.
const FIELD_MAGIC: &[u8] = b"skyglow field record v2\n";

/// The disk cache's size bound unless the user sets one (`SKYGLOW_CACHE_MAX_MB`): a render's
/// kernels take a few MB to a few tens of MB, so this keeps many scenes' worth on a laptop.
pub const DEFAULT_MAX_MB: f64 = 1024.0;

const fn megabytes(mb: f64) -> u64 {
    (mb * 1e6) as u64
}

#[derive(Default)]
struct Memory {
    kernels: HashMap<String, Rings>,
    values: usize,
    /// Field records ([`field_record`]): a few numbers each.
    fields: HashMap<String, Vec<f64>>,
}

fn memory() -> &'static Mutex<Memory> {
    static MEMORY: OnceLock<Mutex<Memory>> = OnceLock::new();
    MEMORY.get_or_init(Default::default)
}

/// Where a process's disk cache is: a [`KernelCache`] a front end installed, else none.
fn installed() -> &'static Mutex<KernelCache> {
    static INSTALLED: Mutex<KernelCache> = Mutex::new(KernelCache::memory_only());
    &INSTALLED
}

/// Where the kernel cache keeps its files between runs: a directory, or none (memory only). A
/// front end chooses one and [`install`](KernelCache::install)s it before it renders; the rings
/// kept in memory are the process's whichever it chose.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KernelCache {
    directory: Option<PathBuf>,
    /// The most bytes its files may take: past it, the least recently used go.
    max_bytes: u64,
}

impl KernelCache {
    /// No disk cache: kernels live as long as the process.
    pub const fn memory_only() -> Self {
        KernelCache {
            directory: None,
            max_bytes: megabytes(DEFAULT_MAX_MB),
        }
    }

    /// A disk cache in `directory` (created when first written), of at most [`DEFAULT_MAX_MB`].
    pub fn in_directory(directory: impl Into<PathBuf>) -> Self {
        KernelCache {
            directory: Some(directory.into()),
            ..Self::memory_only()
        }
    }

    /// This cache with at most `max_mb` megabytes (10⁶ bytes) of files: after each write the
    /// least recently used files are removed until they fit.
    pub fn with_max_mb(self, max_mb: f64) -> Self {
        KernelCache {
            max_bytes: megabytes(max_mb.max(0.0)),
            ..self
        }
    }

    /// The user's cache, as the command line and the viewer take it: `$SKYGLOW_CACHE_DIR`
    /// (`off`: memory only), else `$XDG_CACHE_HOME/skyglow`, else `$HOME/.cache/skyglow`, else
    /// memory only; of at most `$SKYGLOW_CACHE_MAX_MB` megabytes ([`DEFAULT_MAX_MB`] unless set;
    /// a value that is not a number is warned of and the default taken).
    pub fn user() -> Self {
        let env = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
        let directory = match env("SKYGLOW_CACHE_DIR") {
            Some(dir) => (dir != "off").then(|| PathBuf::from(dir)),
            None => env("XDG_CACHE_HOME")
                .map(|d| PathBuf::from(d).join("skyglow"))
                .or_else(|| env("HOME").map(|h| PathBuf::from(h).join(".cache").join("skyglow"))),
        };
        let max_mb = env("SKYGLOW_CACHE_MAX_MB").map_or(DEFAULT_MAX_MB, |v| {
            let text = v.to_string_lossy();
            match text.trim().parse::<f64>() {
                Ok(mb) if mb.is_finite() && mb >= 0.0 => mb,
                _ => {
                    eprintln!(
                        "skyglow: warning: SKYGLOW_CACHE_MAX_MB={text} is not a size in MB; the kernel cache keeps its default of {DEFAULT_MAX_MB} MB"
                    );
                    DEFAULT_MAX_MB
                }
            }
        });
        KernelCache {
            directory,
            ..Self::memory_only()
        }
        .with_max_mb(max_mb)
    }

    /// The cache this process's renders use now ([`KernelCache::memory_only`] until a front end
    /// installs another).
    pub fn current() -> Self {
        installed()
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Use this cache for every kernel this process builds or reads from now on.
    pub fn install(self) {
        *installed().lock().unwrap_or_else(|e| e.into_inner()) = self;
    }

    /// The disk cache's directory, if there is one.
    pub fn directory(&self) -> Option<&Path> {
        self.directory.as_deref()
    }

    /// The most bytes the disk cache's files may take.
    pub fn max_bytes(&self) -> u64 {
        self.max_bytes
    }

    /// The cache's files on disk: their directory, how many there are and their size in bytes.
    pub fn disk_usage(&self) -> Option<(PathBuf, usize, u64)> {
        let dir = self.directory.clone()?;
        let (files, bytes) = disk::cache_files(&dir)
            .iter()
            .filter_map(|p| std::fs::metadata(p).ok())
            .fold((0, 0), |(n, b), m| (n + 1, b + m.len()));
        Some((dir, files, bytes))
    }

    /// Remove the cache's files from disk (and forget the rings in memory); how many were removed.
    pub fn clear_disk(&self) -> std::io::Result<usize> {
        clear_memory();
        let Some(dir) = &self.directory else {
            return Ok(0);
        };
        let files = disk::cache_files(dir);
        for file in &files {
            match std::fs::remove_file(file) {
                // Another process removed it (or renamed it into place) meanwhile.
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                other => other?,
            }
        }
        Ok(files.len())
    }
}

/// Forget the rings kept in memory (the disk cache stays).
pub fn clear_memory() {
    *memory().lock().unwrap_or_else(|e| e.into_inner()) = Memory::default();
}

/// The installed disk cache, if there is one: its directory and size bound.
fn disk_cache() -> Option<(PathBuf, u64)> {
    let cache = KernelCache::current();
    Some((cache.directory?, cache.max_bytes))
}

/// A fingerprint of the model's code: a ring computed by another version of the integrand is a
/// different ring. The sources are hashed (FNV-1a), so any edit to them misses the cache.
fn model_fingerprint() -> u64 {
    static FINGERPRINT: OnceLock<u64> = OnceLock::new();
    *FINGERPRINT.get_or_init(|| {
        // The model's equations, a city's optics and its element integral (the floor, the
        // observer's leg), and the kernel's own code.
        let core = [
            include_str!("field/band.rs"),
            include_str!("field/build.rs"),
            include_str!("field/check.rs"),
            include_str!("field/convolve.rs"),
            include_str!("field/fields.rs"),
            include_str!("field/gpu.rs"),
            include_str!("field/heights.rs"),
            include_str!("field/kernel.rs"),
            include_str!("field/kinds.rs"),
            include_str!("field/lookup.rs"),
            include_str!("field/mod.rs"),
            include_str!("field/probes.rs"),
            include_str!("field/tuning.rs"),
            include_str!("tables.rs"),
            include_str!("../sky/mod.rs"),
            include_str!("../sky/prepared.rs"),
        ];
        let sources = skyglow_model::SOURCE.iter().chain(core.iter());
        let mut hasher = fnv::FnvHasher::default();
        for source in sources {
            std::hash::Hasher::write(&mut hasher, source.as_bytes());
        }
        std::hash::Hasher::finish(&hasher)
    })
}

/// The full key of a kernel grid: `description` (what the caller's rings depend on) with the crate
/// version and the model's fingerprint.
fn full_key(description: &str) -> String {
    format!(
        "skyglow {}|model {:016x}|{description}",
        env!("CARGO_PKG_VERSION"),
        model_fingerprint()
    )
}

/// What [`rings`] did: how many rings it computed, and how many it found (in memory or on disk).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheUse {
    /// Rings computed.
    pub built: usize,
    /// Rings found in the cache.
    pub found: usize,
}

impl std::ops::AddAssign for CacheUse {
    fn add_assign(&mut self, other: CacheUse) {
        self.built += other.built;
        self.found += other.found;
    }
}

/// The rings `indices` of the kernel grid `description`, from the cache where it has them, the
/// others from `build` (run in parallel), which then joins the cache.
pub fn rings(
    description: &str,
    indices: std::ops::RangeInclusive<i64>,
    build: impl Fn(i64) -> RingValues + Sync,
) -> (Vec<Arc<RingValues>>, CacheUse) {
    use rayon::prelude::*;
    let key = full_key(description);
    let mut known = lookup(&key);
    let missing: Vec<i64> = indices.clone().filter(|j| !known.contains_key(j)).collect();
    let built: Vec<(i64, Arc<RingValues>)> = missing
        .par_iter()
        .map(|&j| (j, Arc::new(build(j))))
        .collect();
    let usage = CacheUse {
        built: built.len(),
        found: indices.clone().count() - built.len(),
    };
    if !built.is_empty() {
        known.extend(built);
        if let Some((dir, max_bytes)) = disk_cache() {
            let path = file_for(&dir, &key);
            // Rings another process wrote meanwhile stay: a ring depends on its key alone, so
            // theirs and ours are the same where both have one.
            for (j, ring) in read_file(&path, &key).unwrap_or_default() {
                known.entry(j).or_insert(ring);
            }
            write_file(&path, &key, &known, max_bytes);
        }
        remember(&key, &known);
    }
    let out = indices.map(|j| known[&j].clone()).collect();
    (out, usage)
}

/// The numbers a field's build left under `description` (what they depend on: its towns, its
/// kind, its tolerance), from memory or disk, if a build of the same version of the model did.
/// What they are is the caller's ([`crate::fast::field`]: where its refinement ended, and its check).
pub(crate) fn field_record(description: &str) -> Option<Vec<f64>> {
    let key = full_key(description);
    let mut memory = memory().lock().unwrap_or_else(|e| e.into_inner());
    if let Some(record) = memory.fields.get(&key) {
        return Some(record.clone());
    }
    let (dir, _) = disk_cache()?;
    let bytes = read_record(&record_file(&dir, &key, FIELD_EXTENSION), FIELD_MAGIC, &key)?;
    if bytes.len() % 8 != 0 {
        return None;
    }
    let record = f64s(&bytes);
    memory.fields.insert(key, record.clone());
    Some(record)
}

/// Keep `record` under `description` ([`field_record`]), in memory and on disk.
pub(crate) fn remember_field(description: &str, record: &[f64]) {
    let key = full_key(description);
    if let Some((dir, max_bytes)) = disk_cache() {
        let payload: Vec<u8> = record.iter().flat_map(|v| v.to_le_bytes()).collect();
        let path = record_file(&dir, &key, FIELD_EXTENSION);
        write_record(&path, FIELD_MAGIC, &key, &payload, max_bytes);
    }
    let mut memory = memory().lock().unwrap_or_else(|e| e.into_inner());
    memory.fields.insert(key, record.to_vec());
}

/// The rings known for `key`: memory first, then the disk file.
fn lookup(key: &str) -> Rings {
    if let Some(rings) = memory()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .kernels
        .get(key)
    {
        return rings.clone();
    }
    let from_disk = disk_cache()
        .and_then(|(dir, _)| read_file(&file_for(&dir, key), key))
        .unwrap_or_default();
    if !from_disk.is_empty() {
        remember(key, &from_disk);
    }
    from_disk
}

fn remember(key: &str, rings: &Rings) {
    let mut memory = memory().lock().unwrap_or_else(|e| e.into_inner());
    let size: usize = rings.values().map(|r| r.values.len()).sum();
    if memory.values + size > MEMORY_LIMIT_VALUES {
        *memory = Memory::default();
    }
    let old: usize = memory
        .kernels
        .get(key)
        .map_or(0, |r| r.values().map(|r| r.values.len()).sum());
    memory.values = memory.values + size - old;
    memory.kernels.insert(key.to_string(), rings.clone());
}

/// The rings' file of `key` in `dir`.
fn file_for(dir: &Path, key: &str) -> PathBuf {
    record_file(dir, key, RINGS_EXTENSION)
}

/// FNV-1a of `bytes`.
pub(crate) fn hash(bytes: &[u8]) -> u64 {
    let mut hasher = fnv::FnvHasher::default();
    std::hash::Hasher::write(&mut hasher, bytes);
    std::hash::Hasher::finish(&hasher)
}

/// Write `rings` whole or not at all ([`write_record`]).
fn write_file(path: &Path, key: &str, rings: &Rings, max_bytes: u64) {
    let mut payload = Vec::new();
    payload.extend_from_slice(&(rings.len() as u64).to_le_bytes());
    for (j, ring) in rings {
        payload.extend_from_slice(&j.to_le_bytes());
        payload.extend_from_slice(&ring.floor.to_le_bytes());
        payload.extend_from_slice(&(ring.values.len() as u64).to_le_bytes());
        for v in &ring.values {
            payload.extend_from_slice(&v.to_le_bytes());
        }
    }
    write_record(path, MAGIC, key, &payload, max_bytes);
}

/// The rings in the file at `path`, if it is a whole cache file of `key`.
fn read_file(path: &Path, key: &str) -> Option<Rings> {
    let bytes = read_record(path, MAGIC, key)?;
    let mut reader = Reader { bytes: &bytes };
    let count = reader.u64()?;
    let mut rings = Rings::new();
    for _ in 0..count {
        let j = i64::from_le_bytes(reader.take(8)?.try_into().ok()?);
        let floor = reader.f64()?;
        let n = reader.u64()? as usize;
        let values = f64s(reader.take(n.checked_mul(8)?)?);
        rings.insert(j, Arc::new(RingValues { floor, values }));
    }
    reader.bytes.is_empty().then_some(rings)
}

/// The little-endian f64s of `raw` (a whole number of them: a trailing part is left out).
fn f64s(raw: &[u8]) -> Vec<f64> {
    raw.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect()
}

struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if n > self.bytes.len() {
            return None;
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Some(head)
    }

    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }

    fn f64(&mut self) -> Option<f64> {
        Some(f64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A kernel depends on every file of the fields: each is in the fingerprint, so that an edit
    /// to any of them misses the cache.
    #[test]
    fn the_fingerprint_covers_every_file_of_the_fields() {
        let this = include_str!("cache.rs");
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/fast/field");
        for entry in std::fs::read_dir(dir).expect("the fields' folder") {
            let name = entry.expect("an entry").file_name();
            let line = format!("include_str!(\"field/{}\")", name.to_string_lossy());
            assert!(
                this.contains(&line),
                "{line} is missing from the fingerprint"
            );
        }
    }

    #[test]
    fn a_file_round_trips_and_refuses_another_key_or_a_cut() {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = dir.path().join("k.rings");
        let mut rings = Rings::new();
        rings.insert(
            -3,
            Arc::new(RingValues {
                floor: 1e-9,
                values: vec![1.0, -2.5, f64::MIN_POSITIVE],
            }),
        );
        rings.insert(
            7,
            Arc::new(RingValues {
                floor: 0.5,
                values: vec![],
            }),
        );
        write_file(&path, "key a", &rings, u64::MAX);
        assert_eq!(read_file(&path, "key a"), Some(rings));
        assert_eq!(read_file(&path, "key b"), None);
        let bytes = std::fs::read(&path).expect("read");
        std::fs::write(&path, &bytes[..bytes.len() - 3]).expect("cut");
        assert_eq!(read_file(&path, "key a"), None);
    }
}
