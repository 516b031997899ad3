//! The committed manifest (`crate/sound-pack/manifest.toml`): which package members make up each
//! category, their hashes, licences, authors, clusters and splits.

use serde::Deserialize;
use std::collections::BTreeSet;

/// The manifest compiled into the binary.
pub const BUILTIN_MANIFEST: &str = include_str!("../manifest.toml");

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: String,
    #[serde(rename = "package")]
    pub packages: Vec<Package>,
    pub hrtf: HrtfSource,
    #[serde(rename = "sound")]
    pub sounds: Vec<Sound>,
    #[serde(rename = "dropped", default)]
    pub dropped: Vec<Dropped>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Package {
    pub name: String,
    pub version: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HrtfSource {
    pub package: String,
    pub path: String,
    pub sha256: String,
    pub licence: String,
    pub author: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sound {
    pub category: String,
    pub group: String,
    pub cluster: String,
    pub split: String,
    #[serde(rename = "member")]
    pub members: Vec<Member>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Member {
    pub package: String,
    /// The file inside the `.deb` (no leading `./`).
    pub path: String,
    /// The file inside a container (`.rcc` resource path, `opensfx.cat` sample name).
    #[serde(default)]
    pub entry: Option<String>,
    pub sha256: String,
    pub licence: String,
    pub author: String,
}

impl Member {
    /// How the member is named in messages.
    pub fn label(&self) -> String {
        match &self.entry {
            Some(e) => format!("{}:{} [{}]", self.package, self.path, e),
            None => format!("{}:{}", self.package, self.path),
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dropped {
    pub category: String,
    /// The member left out (absent: the whole category).
    #[serde(default)]
    pub member: Option<String>,
    pub reason: String,
}

/// A manifest that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("sound-pack manifest {file}: {reason}")]
pub struct ManifestError {
    pub file: String,
    pub reason: String,
}

impl Manifest {
    /// Parses and checks a manifest (`file` names it in errors).
    pub fn parse(text: &str, file: &str) -> Result<Manifest, ManifestError> {
        let fail = |reason: String| ManifestError { file: file.to_string(), reason };
        let m: Manifest = toml::from_str(text).map_err(|e| fail(e.to_string()))?;
        if m.format != "sasavan-sound-pack/1" {
            return Err(fail(format!("format {:?}, expected \"sasavan-sound-pack/1\"", m.format)));
        }
        let packages: BTreeSet<&str> = m.packages.iter().map(|p| p.name.as_str()).collect();
        let mut names = BTreeSet::new();
        let mut cluster_split = std::collections::BTreeMap::new();
        for (i, s) in m.sounds.iter().enumerate() {
            let at = format!("sound[{i}] ({})", s.category);
            let valid_name = !s.category.is_empty()
                && s.category.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_');
            if !valid_name {
                return Err(fail(format!("{at}.category: use lowercase letters, digits and `_`")));
            }
            if !names.insert(s.category.as_str()) {
                return Err(fail(format!("{at}.category: listed twice")));
            }
            if !matches!(s.split.as_str(), "train" | "val" | "test") {
                return Err(fail(format!("{at}.split: {:?} is not train, val or test", s.split)));
            }
            if let Some(other) = cluster_split.insert(s.cluster.as_str(), s.split.as_str()) {
                if other != s.split {
                    return Err(fail(format!(
                        "{at}.split: cluster {:?} is split across {other} and {}",
                        s.cluster, s.split
                    )));
                }
            }
            if s.members.is_empty() {
                return Err(fail(format!("{at}.member: none")));
            }
            for (j, mm) in s.members.iter().enumerate() {
                if !packages.contains(mm.package.as_str()) {
                    return Err(fail(format!("{at}.member[{j}].package: {:?} is not a [[package]]", mm.package)));
                }
                if mm.sha256.len() != 64 || !mm.sha256.bytes().all(|b| b.is_ascii_hexdigit()) {
                    return Err(fail(format!("{at}.member[{j}].sha256: not 64 hex digits")));
                }
            }
        }
        if !packages.contains(m.hrtf.package.as_str()) {
            return Err(fail(format!("hrtf.package: {:?} is not a [[package]]", m.hrtf.package)));
        }
        Ok(m)
    }

    pub fn builtin() -> Result<Manifest, ManifestError> {
        Manifest::parse(BUILTIN_MANIFEST, "crate/sound-pack/manifest.toml (built in)")
    }

    pub fn version_of(&self, package: &str) -> Option<&str> {
        self.packages.iter().find(|p| p.name == package).map(|p| p.version.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_manifest_is_valid_with_the_soundspaces_split_ratio() {
        let m = Manifest::builtin().unwrap();
        let count = |s: &str| m.sounds.iter().filter(|x| x.split == s).count();
        let (train, val, test) = (count("train"), count("val"), count("test"));
        assert!(m.sounds.len() >= 150, "{} categories", m.sounds.len());
        // SoundSpaces: 73 / 11 / 18 of 102.
        let n = m.sounds.len() as f32;
        assert!((train as f32 / n - 73.0 / 102.0).abs() < 0.03, "{train}/{val}/{test}");
        assert!((val as f32 / n - 11.0 / 102.0).abs() < 0.02, "{train}/{val}/{test}");
        assert!((test as f32 / n - 18.0 / 102.0).abs() < 0.02, "{train}/{val}/{test}");
        assert!(m.sounds.iter().all(|s| s.members.iter().all(|mm| !mm.path.contains("drum_kit"))));
    }

    #[test]
    fn manifest_errors_name_the_field() {
        let good = Manifest::builtin().unwrap();
        assert!(!good.sounds.is_empty());
        let bad = BUILTIN_MANIFEST.replacen("split = \"train\"", "split = \"training\"", 1);
        let err = Manifest::parse(&bad, "m.toml").unwrap_err().to_string();
        assert!(err.contains("m.toml") && err.contains(".split"), "{err}");
    }
}
