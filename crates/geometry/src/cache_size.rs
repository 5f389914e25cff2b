//! The size of a core's L2 cache, which decides whether a tree stays in the caches while rays
//! walk it ([`crate::Bvh::intersect_stream`]): read once from Linux's
//! `/sys/devices/system/cpu/cpu0/cache/index*/` (the level-2 entry that is not for
//! instructions), [`DEFAULT_L2_BYTES`] where the system does not say.

use std::path::Path;
use std::sync::OnceLock;

/// The L2 size assumed where the system does not give it: a Zen 3 core's.
pub(crate) const DEFAULT_L2_BYTES: usize = 512 << 10;

/// A core's L2 cache, in bytes.
pub(crate) fn l2_bytes() -> usize {
    static L2: OnceLock<usize> = OnceLock::new();
    *L2.get_or_init(|| read_l2(Path::new("/sys/devices/system/cpu/cpu0/cache")))
}

/// The L2 size the cache entries under `dir` give, or [`DEFAULT_L2_BYTES`].
fn read_l2(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return DEFAULT_L2_BYTES;
    };
    for entry in entries.flatten() {
        let read = |name: &str| std::fs::read_to_string(entry.path().join(name)).ok();
        let level_2 = read("level").is_some_and(|l| l.trim() == "2");
        let for_data = read("type").is_some_and(|t| t.trim() != "Instruction");
        if level_2
            && for_data
            && let Some(bytes) = read("size").and_then(|s| parse_size(s.trim()))
        {
            return bytes;
        }
    }
    DEFAULT_L2_BYTES
}

/// A cache size as sysfs writes it ("512K", "1M", or plain bytes), in bytes; `None` for
/// anything else or zero.
fn parse_size(s: &str) -> Option<usize> {
    let (digits, unit) = match s.as_bytes().last()? {
        b'K' => (&s[..s.len() - 1], 1 << 10),
        b'M' => (&s[..s.len() - 1], 1 << 20),
        b'G' => (&s[..s.len() - 1], 1 << 30),
        _ => (s, 1),
    };
    let n: usize = digits.parse().ok()?;
    n.checked_mul(unit).filter(|&b| b > 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sysfs_sizes_read_as_bytes() {
        assert_eq!(parse_size("512K"), Some(512 << 10));
        assert_eq!(parse_size("2048K"), Some(2 << 20));
        assert_eq!(parse_size("1M"), Some(1 << 20));
        assert_eq!(parse_size("65536"), Some(65536));
        for bad in ["", "K", "12Q", "-1K", "0K", "1.5M"] {
            assert_eq!(parse_size(bad), None, "{bad}");
        }
    }

    #[test]
    fn the_level_2_entry_for_data_is_the_one_read() {
        let dir = std::env::temp_dir().join(format!("penumbra-cache-{}", std::process::id()));
        let entry = |name: &str, level: &str, kind: &str, size: &str| {
            let d = dir.join(name);
            std::fs::create_dir_all(&d).unwrap();
            for (file, text) in [("level", level), ("type", kind), ("size", size)] {
                std::fs::write(d.join(file), format!("{text}\n")).unwrap();
            }
        };
        entry("index0", "1", "Data", "32K");
        entry("index1", "2", "Instruction", "64K");
        assert_eq!(read_l2(&dir), DEFAULT_L2_BYTES, "no level-2 entry for data");
        entry("index2", "2", "Unified", "1280K");
        entry("index3", "3", "Unified", "32768K");
        assert_eq!(read_l2(&dir), 1280 << 10);
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(read_l2(&dir), DEFAULT_L2_BYTES, "no directory");
    }
}
