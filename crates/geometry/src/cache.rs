//! A folder of cache files, each the product of one expensive step (an OBJ loaded, a BVH
//! built) under a key: the 128-bit XXH3 hash of everything the step reads, penumbra's version
//! and the format's. A file is a 64-byte header (magic, format, kind, key, payload length and
//! XXH3-64 checksum), a table of section lengths, then the sections, each on a 64-byte
//! boundary so that a memory-mapped file is read in place. A file whose header, length or
//! checksum is wrong is not trusted: its step runs again, with a warning, and rewrites it. Files
//! are written to a temporary name and renamed, so a reader never sees half of one.

use memmap2::Mmap;
use std::fs::File;
use std::io::{Seek, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use xxhash_rust::xxh3::{Xxh3, xxh3_64};

/// The layout's version: bump it when a section changes (3: the OBJ recipe's unknown `usemtl`;
/// 4: meshes without normals split at their creases; 5: an OBJ's materials as runs, a
/// tree's groups without their empty lanes).
const FORMAT: u32 = 5;
/// The first eight bytes of every cache file.
const MAGIC: &[u8; 8] = b"PNMBRCAC";
/// Header bytes.
const HEADER: usize = 64;
/// Sections start on multiples of this.
const ALIGN: usize = 64;

/// Where cache files are kept, and the warnings about them since last asked.
#[derive(Debug)]
pub struct Cache {
    dir: PathBuf,
    warnings: Mutex<Vec<String>>,
}

/// A key hasher seeded with the format, penumbra's version and the kind of step.
pub(crate) struct KeyHasher(Xxh3);

impl KeyHasher {
    /// A hasher for a step of this kind.
    pub fn new(kind: &str) -> Self {
        let mut h = Xxh3::new();
        h.update(&FORMAT.to_le_bytes());
        h.update(env!("CARGO_PKG_VERSION").as_bytes());
        h.update(kind.as_bytes());
        KeyHasher(h)
    }

    /// Adds bytes, preceded by their length (so that boundaries count).
    pub fn bytes(&mut self, b: &[u8]) -> &mut Self {
        self.0.update(&(b.len() as u64).to_le_bytes());
        self.0.update(b);
        self
    }

    /// The key.
    pub fn finish(&self) -> u128 {
        self.0.digest128()
    }
}

/// A cache file's sections, memory-mapped.
pub(crate) struct Sections {
    map: Mmap,
    ranges: Vec<Range<usize>>,
}

impl Sections {
    /// The number of sections.
    pub fn len(&self) -> usize {
        self.ranges.len()
    }

    /// Section `i`'s bytes.
    pub fn bytes(&self, i: usize) -> &[u8] {
        &self.map[self.ranges[i].clone()]
    }

    /// Section `i` as values of a plain type, or why it cannot be.
    pub fn values<T: bytemuck::Pod>(&self, i: usize) -> Result<&[T], String> {
        bytemuck::try_cast_slice(self.bytes(i))
            .map_err(|e| format!("section {i} does not hold whole values ({e})"))
    }
}

/// What a lookup found.
pub(crate) enum Lookup {
    /// A sound file.
    Hit(Sections),
    /// No file under the key.
    Miss,
}

impl Cache {
    /// A cache in `dir` (made when first written).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Cache {
            dir: dir.into(),
            warnings: Mutex::new(Vec::new()),
        }
    }

    /// The default folder: `$XDG_CACHE_HOME/penumbra`, else `$HOME/.cache/penumbra`.
    pub fn default_dir() -> Option<PathBuf> {
        let from = |var: &str| {
            std::env::var_os(var)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        from("XDG_CACHE_HOME")
            .or_else(|| from("HOME").map(|h| h.join(".cache")))
            .map(|d| d.join("penumbra"))
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The warnings since last asked (damaged files found, files that could not be written).
    pub fn take_warnings(&self) -> Vec<String> {
        std::mem::take(&mut *self.warnings.lock().expect("no panics holding it"))
    }

    /// Records a warning.
    pub(crate) fn warn(&self, message: String) {
        self.warnings
            .lock()
            .expect("no panics holding it")
            .push(message);
    }

    /// The file of a key.
    pub fn path_of(&self, kind: &str, key: u128) -> PathBuf {
        self.dir.join(format!("{kind}-{key:032x}.bin"))
    }

    /// The sections stored under a key; a damaged or foreign file is a warning and a miss.
    pub(crate) fn read(&self, kind: &str, key: u128) -> Lookup {
        let path = self.path_of(kind, key);
        let Ok(file) = File::open(&path) else {
            return Lookup::Miss;
        };
        // SAFETY: the mapping is read only; penumbra replaces cache files by renaming new ones
        // over them, never by writing into one, so the mapped bytes do not change under it.
        let map = match unsafe { Mmap::map(&file) } {
            Ok(m) => m,
            Err(e) => {
                self.warn(format!(
                    "cache file {}: cannot map it ({e}); rebuilding",
                    path.display()
                ));
                return Lookup::Miss;
            }
        };
        match check(map, kind, key) {
            Ok(sections) => Lookup::Hit(sections),
            Err(reason) => {
                self.warn(format!(
                    "cache file {} is damaged or foreign ({reason}); rebuilding it",
                    path.display()
                ));
                Lookup::Miss
            }
        }
    }

    /// Stores sections under a key; a failure is a warning.
    pub(crate) fn write(&self, kind: &str, key: u128, sections: &[&[u8]]) {
        let path = self.path_of(kind, key);
        if let Err(e) = write_file(&self.dir, &path, kind, key, sections) {
            self.warn(format!("cannot write cache file {}: {e}", path.display()));
        }
    }
}

/// The 8-byte tag of a kind of step.
fn tag(kind: &str) -> [u8; 8] {
    let mut t = [0u8; 8];
    let k = kind.as_bytes();
    t[..k.len().min(8)].copy_from_slice(&k[..k.len().min(8)]);
    t
}

/// Padding after `n` bytes up to the next section boundary.
fn pad(n: usize) -> usize {
    n.next_multiple_of(ALIGN) - n
}

/// Writes a cache file through a temporary file renamed into place: the payload streamed
/// through the checksum, then the header.
fn write_file(
    dir: &Path,
    path: &Path,
    kind: &str,
    key: u128,
    sections: &[&[u8]],
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut table = Vec::new();
    table.extend_from_slice(&(sections.len() as u64).to_le_bytes());
    for s in sections {
        table.extend_from_slice(&(s.len() as u64).to_le_bytes());
    }
    table.resize(table.len() + pad(HEADER + table.len()), 0);
    let zeros = [0u8; ALIGN];
    let mut pieces: Vec<&[u8]> = vec![&table];
    let mut at = HEADER + table.len();
    for s in sections {
        pieces.push(s);
        at += s.len();
        pieces.push(&zeros[..pad(at)]);
        at += pad(at);
    }
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::io::BufWriter::with_capacity(1 << 20, File::create(&tmp)?);
        f.write_all(&[0; HEADER])?;
        let mut sum = Xxh3::new();
        for piece in &pieces {
            sum.update(piece);
            f.write_all(piece)?;
        }
        let mut header = Vec::with_capacity(HEADER);
        header.extend_from_slice(MAGIC);
        header.extend_from_slice(&FORMAT.to_le_bytes());
        header.extend_from_slice(&[0; 4]);
        header.extend_from_slice(&tag(kind));
        header.extend_from_slice(&key.to_le_bytes());
        header.extend_from_slice(&((at - HEADER) as u64).to_le_bytes());
        header.extend_from_slice(&sum.digest().to_le_bytes());
        header.resize(HEADER, 0);
        let mut f = f.into_inner().map_err(|e| e.into_error())?;
        f.seek(std::io::SeekFrom::Start(0))?;
        f.write_all(&header)?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result
}

/// The sections of a mapped file, if its header, length, checksum and table are sound.
fn check(map: Mmap, kind: &str, key: u128) -> Result<Sections, String> {
    if map.len() < HEADER {
        return Err(format!("{} bytes, shorter than its header", map.len()));
    }
    let word = |at: usize| u64::from_le_bytes(map[at..at + 8].try_into().expect("8 bytes"));
    if &map[..8] != MAGIC {
        return Err("not a penumbra cache file".into());
    }
    let format = u32::from_le_bytes(map[8..12].try_into().expect("4 bytes"));
    if format != FORMAT {
        return Err(format!("format {format}, expected {FORMAT}"));
    }
    if map[16..24] != tag(kind) {
        return Err(format!("not a `{kind}` file"));
    }
    if u128::from_le_bytes(map[24..40].try_into().expect("16 bytes")) != key {
        return Err("its key is not its name's".into());
    }
    let length = word(40) as usize;
    if map.len() - HEADER != length {
        return Err(format!(
            "{} bytes of payload, its header says {length}: truncated or extended",
            map.len() - HEADER
        ));
    }
    if xxh3_64(&map[HEADER..]) != word(48) {
        return Err("its checksum does not match".into());
    }
    let count = word(HEADER) as usize;
    let table_end = HEADER + 8 + count.checked_mul(8).ok_or("absurd section count")?;
    if table_end > map.len() {
        return Err("its section table runs past its end".into());
    }
    let mut at = table_end + pad(table_end);
    let mut ranges = Vec::with_capacity(count);
    for i in 0..count {
        let n = word(HEADER + 8 + 8 * i) as usize;
        let end = at
            .checked_add(n)
            .filter(|&e| e <= map.len())
            .ok_or("a section runs past its end")?;
        ranges.push(at..end);
        at = end + pad(end);
    }
    Ok(Sections { map, ranges })
}

/// A slice of plain values as bytes, for writing.
pub(crate) fn bytes_of<T: bytemuck::NoUninit>(values: &[T]) -> &[u8] {
    bytemuck::cast_slice(values)
}
