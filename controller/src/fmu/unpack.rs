//! An FMU's archive unpacked with caps: the archive's size, the number of its entries and the
//! bytes they unpack to are bounded, and an entry that would land outside the folder (`../`, an
//! absolute path) or is a link is refused, so that a zip bomb or a crafted archive fails whole,
//! before anything of it is loaded.

use std::io::{Read, Write};
use std::path::Path;

use super::FmuError;

/// The largest FMU archive read, bytes.
pub const MAX_ARCHIVE_BYTES: u64 = 512 << 20;
/// The most entries an FMU archive may hold.
pub const MAX_ENTRIES: usize = 10_000;
/// The most bytes an FMU archive may unpack to.
pub const MAX_UNPACKED_BYTES: u64 = 1 << 30;

/// How the folder an FMU is unpacked into is named: this, then random letters.
pub const FOLDER_PREFIX: &str = "fmu-";

/// Removes the unpacked FMUs a killed controller left in `dir` (a controller that ends removes
/// its own); one it cannot remove stays, as any file of a run folder.
pub fn remove_left_in(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        if name.to_string_lossy().starts_with(FOLDER_PREFIX) && e.path().is_dir() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// Unpacks the FMU at `fmu` into `into` (an empty folder), within the caps.
pub fn unpack(fmu: &Path, into: &Path) -> Result<(), FmuError> {
    unpack_within(fmu, into, MAX_UNPACKED_BYTES)
}

/// [`unpack`] with a cap on the unpacked bytes of `max_bytes`.
pub(crate) fn unpack_within(fmu: &Path, into: &Path, max_bytes: u64) -> Result<(), FmuError> {
    let bad = |why: String| FmuError::Archive { path: fmu.to_path_buf(), why };
    let file = std::fs::File::open(fmu).map_err(|e| bad(e.to_string()))?;
    let len = file.metadata().map_err(|e| bad(e.to_string()))?.len();
    if len > MAX_ARCHIVE_BYTES {
        return Err(bad(format!("{len} bytes, over the {MAX_ARCHIVE_BYTES} an FMU may have")));
    }
    let mut zip =
        zip::ZipArchive::new(std::io::BufReader::new(file)).map_err(|e| bad(format!("not a zip archive: {e}")))?;
    if zip.len() > MAX_ENTRIES {
        return Err(bad(format!("{} entries, over the {MAX_ENTRIES} an FMU may have", zip.len())));
    }
    let mut left = max_bytes;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| bad(format!("entry {i}: {e}")))?;
        let name = entry.name().to_string();
        // An absolute name or a `..` anywhere is refused outright, even where it would stay inside.
        let escapes = name.starts_with('/') || name.starts_with('\\') || name.split(['/', '\\']).any(|c| c == "..");
        let Some(rel) = entry.enclosed_name().filter(|_| !escapes) else {
            return Err(bad(format!("entry `{name}` would land outside the FMU's folder")));
        };
        if entry.is_symlink() {
            return Err(bad(format!("entry `{name}` is a link")));
        }
        let path = into.join(rel);
        if entry.is_dir() {
            std::fs::create_dir_all(&path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
            continue;
        }
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| bad(format!("{}: {e}", parent.display())))?;
        }
        let mut out = std::fs::File::create(&path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        // The declared size may lie: count what is written, one byte past the cap at most.
        let written = copy_at_most(&mut entry, &mut out, left).map_err(|e| bad(format!("entry `{name}`: {e}")))?;
        if written > left {
            return Err(bad(format!("unpacks to more than {max_bytes} bytes (a zip bomb?)")));
        }
        left -= written;
    }
    Ok(())
}

/// Copies at most `cap + 1` bytes from `from` to `to`, returning how many were copied.
fn copy_at_most(from: &mut impl Read, to: &mut impl Write, cap: u64) -> std::io::Result<u64> {
    std::io::copy(&mut from.take(cap.saturating_add(1)), to)
}

#[cfg(test)]
mod tests {
    use std::io::Write;

    use super::*;

    fn archive(dir: &Path, entries: &[(&str, &[u8])]) -> std::path::PathBuf {
        let path = dir.join("a.fmu");
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        for (name, bytes) in entries {
            zip.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
            zip.write_all(bytes).unwrap();
        }
        zip.finish().unwrap();
        path
    }

    #[test]
    fn an_archive_unpacks_within_its_caps_and_a_bomb_is_refused() {
        let dir = bridge_runtime::scratch::Scratch::new("fmu-unpack").unwrap();
        let fmu = archive(&dir, &[("binaries/linux64/m.so", &[7; 600]), ("modelDescription.xml", b"<x/>")]);
        let into = dir.join("ok");
        std::fs::create_dir(&into).unwrap();
        unpack_within(&fmu, &into, 604).unwrap();
        assert_eq!(std::fs::read(into.join("binaries/linux64/m.so")).unwrap().len(), 600);
        let small = dir.join("small");
        std::fs::create_dir(&small).unwrap();
        let e = unpack_within(&fmu, &small, 603).unwrap_err().to_string();
        assert!(e.contains("unpacks to more than 603 bytes"), "{e}");
    }

    #[test]
    fn an_entry_outside_the_folder_is_refused_before_anything_is_written_there() {
        let dir = bridge_runtime::scratch::Scratch::new("fmu-escape").unwrap();
        for name in ["../up.txt", "/abs.txt", "a/../../up2.txt"] {
            let fmu = archive(&dir, &[(name, b"x")]);
            let into = dir.join("in");
            let _ = std::fs::create_dir(&into);
            let e = unpack(&fmu, &into).unwrap_err().to_string();
            assert!(e.contains("outside the FMU's folder"), "{name}: {e}");
        }
        assert!(!dir.join("up.txt").exists() && !dir.join("up2.txt").exists());
    }
}
