//! The pack's share of a static demo site (`cargo xtask site`, through `sasavan sounds site`):
//! the categories that anyone may redistribute with attribution alone, their clips, a
//! `pack.json` that lists only them and a `CREDITS.md` for them.
//!
//! A public site hands the clips to every visitor, so the rule is stricter than for the cache:
//! a category goes in only when every licence its kept recordings carry is in
//! [`REDISTRIBUTABLE_LICENCES`] (public-domain dedications and attribution-only licences).
//! Share-alike and copyleft ones (CC-BY-SA, GPL, the Free Art License) would put duties on
//! whoever hosts the site, so those categories stay out and the page lists only the rest. The
//! measured HRTF stays out too: the page does not use it, and its SOFA file says "No license
//! provided".

use crate::manifest::Manifest;
use crate::{clip_path, index_path, io_error, read_index, PackError};
use std::path::Path;

/// Licences (as the manifest spells them) that allow redistribution with attribution only.
pub const REDISTRIBUTABLE_LICENCES: [&str; 5] = ["CC0", "CC0-1.0", "CC-BY-3.0", "MIT", "Expat"];

/// Whether a category's licence field (its kept recordings' licences, joined by `"; "`) allows
/// it on a public site.
pub fn redistributable(licence_field: &str) -> bool {
    let mut licences = licence_field.split(';').map(str::trim).filter(|l| !l.is_empty()).peekable();
    licences.peek().is_some() && licences.all(|l| REDISTRIBUTABLE_LICENCES.contains(&l))
}

/// What [`export_for_site`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SiteExport {
    /// The categories put on the site, in the pack's order.
    pub included: Vec<String>,
    /// The categories left out, each with its licence field.
    pub excluded: Vec<(String, String)>,
    /// Clip files copied (all stored rates).
    pub clips: u64,
    /// Bytes written, clips and index together.
    pub bytes: u64,
}

/// Copies the redistributable part of the fetched pack in `cache` into `to` (created; files
/// already there are replaced): `pack.json`, `CREDITS.md` and `clips/<rate>/<category>/`,
/// the same layout the page reads from the cache.
pub fn export_for_site(cache: &Path, manifest: &Manifest, to: &Path) -> Result<SiteExport, PackError> {
    let Some(mut index) = read_index(cache)? else {
        return Err(PackError::NotFetched { cache: cache.display().to_string() });
    };
    let mut out = SiteExport { included: Vec::new(), excluded: Vec::new(), clips: 0, bytes: 0 };
    let (kept, left_out): (Vec<_>, Vec<_>) = index.categories.drain(..).partition(|c| redistributable(&c.licence));
    for c in &left_out {
        out.excluded.push((c.name.clone(), c.licence.clone()));
        index.skipped.push(format!("{}: left out of this site (licence {})", c.name, c.licence));
    }
    for c in &kept {
        for &rate in &index.rates_hz {
            for v in 0..c.variants {
                let from = clip_path(cache, rate, &c.name, v);
                let dest = clip_path(to, rate, &c.name, v);
                if let Some(dir) = dest.parent() {
                    std::fs::create_dir_all(dir).map_err(io_error(dir))?;
                }
                out.bytes += std::fs::copy(&from, &dest).map_err(io_error(&from))?;
                out.clips += 1;
            }
        }
        out.included.push(c.name.clone());
    }
    index.categories = kept;
    index.hrtf = None;
    let json = serde_json::to_vec_pretty(&index).map_err(|e| PackError::Invalid {
        file: index_path(to).display().to_string(),
        reason: format!("cannot encode the site's index: {e}"),
    })?;
    write(&index_path(to), &json)?;
    out.bytes += json.len() as u64;
    let credits = credits(manifest, &out.included);
    write(&to.join("CREDITS.md"), credits.as_bytes())?;
    out.bytes += credits.len() as u64;
    Ok(out)
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), PackError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    }
    std::fs::write(path, bytes).map_err(io_error(path))
}

/// The attribution the included categories need: every manifest recording of theirs whose
/// licence is redistributable (the others were not kept in the clips, or the category would
/// not be here).
fn credits(manifest: &Manifest, included: &[String]) -> String {
    let mut s = String::from(
        "# Credits of the sound clips on this site\n\n\
         The clips in `clips/` are one-second excerpts (downmixed, resampled, joined or looped) of the recordings \
         below, taken from Debian packages by `sasavan sounds fetch` and put here by `cargo xtask site`. Only \
         categories whose recordings are public domain (CC0) or need attribution alone (CC-BY-3.0, MIT) are \
         included; keep this file with them.\n\n\
         | category | package | file | licence | author |\n| --- | --- | --- | --- | --- |\n",
    );
    for sound in manifest.sounds.iter().filter(|s| included.contains(&s.category)) {
        for m in sound.members.iter().filter(|m| redistributable(&m.licence)) {
            let file = m.entry.clone().unwrap_or_else(|| m.path.clone()).replace('|', "\\|");
            s.push_str(&format!(
                "| {} | {} | {file} | {} | {} |\n",
                sound.category,
                m.package,
                m.licence,
                m.author.replace('|', "\\|")
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_attribution_only_licences_are_redistributable_and_every_part_must_be() {
        assert!(redistributable("CC0"));
        assert!(redistributable("CC-BY-3.0; CC0-1.0"));
        assert!(redistributable("CC0; MIT"));
        assert!(!redistributable("CC-BY-SA-3.0"));
        assert!(!redistributable("GPL-2; GPL-3+"));
        assert!(!redistributable("CC-BY-3.0; free-art"));
        assert!(!redistributable("CC0-1.0; GPL-2"));
        assert!(!redistributable(""));
    }
}

#[cfg(test)]
mod export_tests {
    use super::*;
    use crate::manifest::Manifest;

    /// A cache with one CC0 and one GPL category, as `sasavan sounds fetch` lays it out.
    fn fake_cache(dir: &Path) {
        let index = r#"{"format": "sasavan-sound-pack-cache/1", "manifest_sha256": "x", "rates_hz": [16000, 44100],
            "categories": [
              {"name": "tabla", "group": "instruments", "cluster": "hand_drums", "split": "val", "variants": 2, "source": "sonic-pi-samples", "licence": "CC0"},
              {"name": "frog", "group": "animals", "cluster": "frog", "split": "train", "variants": 1, "source": "gcompris-qt-data", "licence": "GPL-2; GPL-3+"}
            ], "hrtf": "hrtf/kemar-openal-44100.sashrtf", "skipped": [], "incomplete": false}"#;
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(dir.join("pack.json"), index).unwrap();
        for rate in [16_000, 44_100] {
            for (name, variants) in [("tabla", 2), ("frog", 1)] {
                for v in 0..variants {
                    let p = clip_path(dir, rate, name, v);
                    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
                    std::fs::write(p, format!("{name}{v}@{rate}")).unwrap();
                }
            }
        }
    }

    #[test]
    fn the_site_gets_only_redistributable_categories_their_clips_and_credits_and_no_hrtf() {
        let root = std::env::temp_dir().join(format!("sasavan-site-{}", std::process::id()));
        let (cache, to) = (root.join("cache"), root.join("site"));
        fake_cache(&cache);
        let manifest = Manifest::builtin().expect("the built-in manifest parses");
        let out = export_for_site(&cache, &manifest, &to).expect("the export succeeds");
        assert_eq!(out.included, ["tabla"]);
        assert_eq!(out.excluded, [("frog".to_string(), "GPL-2; GPL-3+".to_string())]);
        assert_eq!(out.clips, 4);
        assert!(clip_path(&to, 44_100, "tabla", 1).is_file());
        assert!(!to.join("clips/16000/frog").exists());
        let index = read_index(&to).expect("the site's index reads back").expect("it exists");
        assert_eq!(index.categories.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["tabla"]);
        assert_eq!(index.hrtf, None);
        assert!(index.skipped.iter().any(|s| s.starts_with("frog: left out")), "{:?}", index.skipped);
        let credits = std::fs::read_to_string(to.join("CREDITS.md")).unwrap();
        assert!(credits.contains("| tabla | sonic-pi-samples |"), "{credits}");
        assert!(!credits.contains("| frog |"), "{credits}");
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn a_cache_without_a_fetch_is_an_error_naming_it() {
        let root = std::env::temp_dir().join(format!("sasavan-site-empty-{}", std::process::id()));
        let manifest = Manifest::builtin().unwrap();
        let err = export_for_site(&root, &manifest, &root.join("site")).unwrap_err();
        assert!(matches!(err, PackError::NotFetched { .. }), "{err}");
        assert!(err.to_string().contains(&root.display().to_string()));
    }
}
