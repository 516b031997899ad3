//! The two container formats some packages keep their sounds in.
//!
//! * **Qt resource files** (`.rcc`, GCompris): header `qres`, version (1–3), then the offsets of
//!   the tree, the data and the names. Tree nodes are 14 bytes (version 1) or 22 (2 and 3, which
//!   add a modification time): name offset, flags (2 = directory, 1 = zlib, 4 = zstd), then for a
//!   directory the child count and first child, for a file country, language and data offset. A
//!   name is a u16 length, a u32 hash and UTF-16BE characters; a data block is a u32 length and
//!   the bytes, zlib ones prefixed by the u32 uncompressed size (Qt's `qCompress`). Big-endian.
//! * **OpenTTD sound catalogues** (`opensfx.cat`): a table of little-endian `(offset | 0x80000000,
//!   size)` pairs, the first offset giving the table's length; at each offset a length byte, a
//!   NUL-terminated title (`"Name". Original ... by .... License: ...`) and a RIFF WAV of `size`
//!   bytes (the size does not count the title).

use std::collections::BTreeMap;
use std::io::Read;

/// A container that could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {reason}")]
pub struct ContainerError {
    pub file: String,
    pub reason: String,
}

fn be_u16(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_be_bytes(b.get(at..at + 2)?.try_into().ok()?))
}
fn be_u32(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_be_bytes(b.get(at..at + 4)?.try_into().ok()?))
}
fn le_u32(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

/// Every file in a Qt `.rcc`, by its full resource path (`gcompris/src/activities/...`),
/// decompressed. Only entries `wanted` accepts are decompressed and returned.
pub fn rcc_entries(
    bytes: &[u8],
    file: &str,
    wanted: &dyn Fn(&str) -> bool,
) -> Result<BTreeMap<String, Vec<u8>>, ContainerError> {
    let fail = |reason: String| ContainerError { file: file.to_string(), reason };
    if bytes.get(..4) != Some(b"qres") {
        return Err(fail("not a Qt resource file (no `qres` magic)".into()));
    }
    let header = |at| be_u32(bytes, at).ok_or_else(|| fail("truncated header".into()));
    let version = header(4)?;
    let (tree, data, names) = (header(8)? as usize, header(12)? as usize, header(16)? as usize);
    let node_size = match version {
        1 => 14,
        2 | 3 => 22,
        v => return Err(fail(format!("unsupported rcc version {v}"))),
    };
    let name_at = |offset: u32| -> Result<String, ContainerError> {
        let at = names + offset as usize;
        let len = be_u16(bytes, at).ok_or_else(|| fail(format!("name at {at} out of bounds")))? as usize;
        let raw = bytes.get(at + 6..at + 6 + 2 * len).ok_or_else(|| fail(format!("name at {at} truncated")))?;
        let units: Vec<u16> = raw.chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]])).collect();
        String::from_utf16(&units).map_err(|_| fail(format!("name at {at} is not UTF-16")))
    };
    let mut out = BTreeMap::new();
    // (node index, path prefix); an explicit stack bounds the work on hostile input.
    let mut stack = vec![(0u32, String::new())];
    let mut visited = 0u32;
    while let Some((index, prefix)) = stack.pop() {
        visited += 1;
        if visited > 1_000_000 {
            return Err(fail("resource tree too large or cyclic".into()));
        }
        let base = tree + index as usize * node_size;
        let field = |at: usize| be_u32(bytes, base + at).ok_or_else(|| fail(format!("tree node {index} truncated")));
        let flags = be_u16(bytes, base + 4).ok_or_else(|| fail(format!("tree node {index} truncated")))?;
        let name = if index == 0 { String::new() } else { name_at(field(0)?)? };
        let path = if prefix.is_empty() { name } else { format!("{prefix}/{name}") };
        if flags & 2 != 0 {
            let (count, first) = (field(6)?, field(10)?);
            if first <= index && count > 0 {
                return Err(fail(format!("tree node {index} points backwards")));
            }
            for child in first..first.saturating_add(count) {
                stack.push((child, path.clone()));
            }
            continue;
        }
        if !wanted(&path) {
            continue;
        }
        let at = data + field(10)? as usize;
        let size = be_u32(bytes, at).ok_or_else(|| fail(format!("{path}: data offset out of bounds")))? as usize;
        let raw = bytes.get(at + 4..at + 4 + size).ok_or_else(|| fail(format!("{path}: data truncated")))?;
        let content = if flags & 1 != 0 {
            let stream = raw.get(4..).ok_or_else(|| fail(format!("{path}: compressed block too short")))?;
            let mut v = Vec::new();
            flate2::read::ZlibDecoder::new(stream)
                .take(256 << 20)
                .read_to_end(&mut v)
                .map_err(|e| fail(format!("{path}: zlib: {e}")))?;
            v
        } else if flags & 4 != 0 {
            return Err(fail(format!("{path}: zstd-compressed entries are not supported")));
        } else {
            raw.to_vec()
        };
        out.insert(path, content);
    }
    Ok(out)
}

/// One sample of an OpenTTD sound catalogue.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CatalogueEntry {
    /// The whole title string (name, original author, editor, licence).
    pub title: String,
    /// The quoted name at the start of the title (`Cow`, `Tropical: Bird (1)`).
    pub name: String,
    /// The RIFF WAV bytes (empty for the placeholder entries).
    pub wav: Vec<u8>,
}

/// Every entry of an `opensfx.cat`.
pub fn catalogue_entries(bytes: &[u8], file: &str) -> Result<Vec<CatalogueEntry>, ContainerError> {
    let fail = |reason: String| ContainerError { file: file.to_string(), reason };
    let first = le_u32(bytes, 0).ok_or_else(|| fail("empty catalogue".into()))? & 0x7fff_ffff;
    let count = first / 8;
    if count == 0 || first as usize > bytes.len() {
        return Err(fail(format!("bad table length {first}")));
    }
    let mut out = Vec::with_capacity(count as usize);
    for i in 0..count as usize {
        let offset = le_u32(bytes, 8 * i).ok_or_else(|| fail(format!("entry {i}: table truncated")))? & 0x7fff_ffff;
        let size = le_u32(bytes, 8 * i + 4).ok_or_else(|| fail(format!("entry {i}: table truncated")))?;
        let (offset, size) = (offset as usize, size as usize);
        let len = *bytes.get(offset).ok_or_else(|| fail(format!("entry {i}: offset {offset} out of bounds")))? as usize;
        let title_bytes =
            bytes.get(offset + 1..offset + 1 + len).ok_or_else(|| fail(format!("entry {i}: title truncated")))?;
        // The size counts the WAV only, not the length byte and title before it.
        let wav = bytes
            .get(offset + 1 + len..offset + 1 + len + size)
            .ok_or_else(|| fail(format!("entry {i}: {size}-byte sample runs past the end")))?;
        // Titles are Latin-1 (the catalogue predates UTF-8 in OpenTTD).
        let title: String = title_bytes.iter().take_while(|&&b| b != 0).map(|&b| b as char).collect();
        let name = title.strip_prefix('"').and_then(|t| t.split('"').next()).unwrap_or(&title).to_string();
        out.push(CatalogueEntry { title, name, wav: wav.to_vec() });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// Builds a version-2 rcc holding `dir/a.txt` (stored) and `dir/b.bin` (zlib).
    fn tiny_rcc() -> Vec<u8> {
        let name = |s: &str| {
            let mut v = (s.len() as u16).to_be_bytes().to_vec();
            v.extend_from_slice(&0u32.to_be_bytes());
            for u in s.encode_utf16() {
                v.extend_from_slice(&u.to_be_bytes());
            }
            v
        };
        let mut names = Vec::new();
        let offs: Vec<u32> = ["dir", "a.txt", "b.bin"]
            .iter()
            .map(|s| {
                let o = names.len() as u32;
                names.extend(name(s));
                o
            })
            .collect();
        let mut data = Vec::new();
        data.extend_from_slice(&5u32.to_be_bytes());
        data.extend_from_slice(b"hello");
        let b_off = data.len() as u32;
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&[7u8; 100]).unwrap();
        let z = z.finish().unwrap();
        data.extend_from_slice(&(z.len() as u32 + 4).to_be_bytes());
        data.extend_from_slice(&100u32.to_be_bytes());
        data.extend_from_slice(&z);
        let node = |name: u32, flags: u16, a: u32, b: u32| {
            let mut v = name.to_be_bytes().to_vec();
            v.extend_from_slice(&flags.to_be_bytes());
            v.extend_from_slice(&a.to_be_bytes());
            v.extend_from_slice(&b.to_be_bytes());
            v.extend_from_slice(&0u64.to_be_bytes());
            v
        };
        let mut tree = Vec::new();
        tree.extend(node(0, 2, 1, 1)); // root → dir
        tree.extend(node(offs[0], 2, 2, 2)); // dir → a, b
        tree.extend(node(offs[1], 0, 0, 0));
        tree.extend(node(offs[2], 1, 0, b_off));
        let mut out = b"qres".to_vec();
        let tree_at = 20u32;
        let data_at = tree_at + tree.len() as u32;
        let names_at = data_at + data.len() as u32;
        for v in [2, tree_at, data_at, names_at] {
            out.extend_from_slice(&v.to_be_bytes());
        }
        out.extend(tree);
        out.extend(data);
        out.extend(names);
        out
    }

    #[test]
    fn rcc_tree_is_walked_and_zlib_entries_inflated() {
        let all = rcc_entries(&tiny_rcc(), "t.rcc", &|_| true).unwrap();
        assert_eq!(all.keys().collect::<Vec<_>>(), ["dir/a.txt", "dir/b.bin"]);
        assert_eq!(all["dir/a.txt"], b"hello");
        assert_eq!(all["dir/b.bin"], vec![7u8; 100]);
        let some = rcc_entries(&tiny_rcc(), "t.rcc", &|p| p.ends_with(".bin")).unwrap();
        assert_eq!(some.len(), 1);
    }

    #[test]
    fn broken_containers_are_errors_naming_the_file() {
        let mut rcc = tiny_rcc();
        rcc.truncate(60);
        let err = rcc_entries(&rcc, "cut.rcc", &|_| true).unwrap_err();
        assert!(err.to_string().starts_with("cut.rcc: "), "{err}");
        assert!(rcc_entries(b"nope", "x.rcc", &|_| true).is_err());
        assert!(catalogue_entries(&[16, 0, 0, 0x80], "x.cat").is_err());
    }

    #[test]
    fn catalogue_titles_and_wavs_are_split() {
        let title = b"\"Cow\". By someone. License: Creative Commons Zero 1.0.\0";
        let mut entry = vec![title.len() as u8];
        entry.extend_from_slice(title);
        entry.extend_from_slice(b"RIFFdata");
        let mut cat = Vec::new();
        cat.extend_from_slice(&(8u32 | 0x8000_0000).to_le_bytes());
        cat.extend_from_slice(&8u32.to_le_bytes());
        cat.extend(entry);
        let entries = catalogue_entries(&cat, "t.cat").unwrap();
        assert_eq!(entries.len(), 1);
        assert_eq!(entries[0].name, "Cow");
        assert_eq!(entries[0].wav, b"RIFFdata");
        assert!(entries[0].title.ends_with("Zero 1.0."));
    }
}
