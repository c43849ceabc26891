//! The robot files of a folder and the names they are compiled in under: one rule for every
//! build script and listing.
//!
//! Every `*.toml` and `*.urdf` file is a robot. Its name is the file stem (`ur5-paper.toml` →
//! `ur5-paper`), except a URDF file whose stem a TOML file of the folder already has, which is
//! named `STEM-urdf` (`ur5.urdf` beside `ur5.toml` → `ur5-urdf`). Names are lower-case letters,
//! digits and `-`, starting with a letter, since they become Rust module names (`-` → `_`) and
//! enum variants (`ur5-paper` → `Ur5Paper`): two names that give one module or one variant, and
//! names the generated crate or Rust reserves (`paper`, `geared`, `real`, `type`, …), are
//! refused. Extensions match in any letter case; files starting with `.` are skipped.

use std::path::{Path, PathBuf};

/// One robot file and its name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RobotFileEntry {
    /// The file.
    pub path: PathBuf,
    /// The robot's name.
    pub name: String,
}

impl RobotFileEntry {
    /// The Rust module name: the robot name with `-` → `_`.
    pub fn module(&self) -> String {
        self.name.replace('-', "_")
    }

    /// The Rust enum variant: each `-`-separated part capitalised (`ur5-paper` → `Ur5Paper`).
    pub fn variant(&self) -> String {
        self.name
            .split('-')
            .map(|part| {
                let mut chars = part.chars();
                chars.next().map_or_else(String::new, |first| {
                    first.to_ascii_uppercase().to_string() + chars.as_str()
                })
            })
            .collect()
    }
}

/// The robot files of `dir`, sorted by name.
///
/// # Errors
/// A message naming the folder (unreadable) or the file (a name that is not lower-case letters,
/// digits and `-` starting with a letter, or two files with one name).
pub fn robot_files(dir: &Path) -> Result<Vec<RobotFileEntry>, String> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        // editor lock and backup files (`.#ur5.toml`) are not robots
        .filter(|p| {
            !p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .filter(|p| extension(p).is_some())
        .collect();
    paths.sort();
    let stem = |p: &Path| p.file_stem().map(|s| s.to_string_lossy().into_owned());
    let toml_stems: Vec<String> = paths
        .iter()
        .filter(|p| extension(p) == Some(Kind::Toml))
        .filter_map(|p| stem(p))
        .collect();
    let mut entries = Vec::with_capacity(paths.len());
    for path in paths {
        let Some(s) = stem(&path) else { continue };
        let is_urdf = extension(&path) == Some(Kind::Urdf);
        let name = if is_urdf && toml_stems.contains(&s) {
            format!("{s}-urdf")
        } else {
            s
        };
        let valid = name.chars().next().is_some_and(|c| c.is_ascii_lowercase())
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-');
        if !valid {
            return Err(format!(
                "{}: a robot file name must be lower-case letters, digits and '-', starting with \
                 a letter (it becomes the robot's name and a Rust module)",
                path.display()
            ));
        }
        if RESERVED.contains(&name.replace('-', "_").as_str()) {
            return Err(format!(
                "{}: `{name}` is a name the generated crate or Rust already uses; rename the file",
                path.display()
            ));
        }
        entries.push(RobotFileEntry { path, name });
    }
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    // module names (`-` → `_`) and enum variants (CamelCase of the parts) must both be unique
    for (k, a) in entries.iter().enumerate() {
        if let Some(b) = entries[..k]
            .iter()
            .find(|b| b.module() == a.module() || b.variant() == a.variant())
        {
            return Err(format!(
                "{} and {} give the same robot name or type (`{}`, `{}`); rename one",
                b.path.display(),
                a.path.display(),
                b.name,
                a.name
            ));
        }
    }
    Ok(entries)
}

/// Module names the generated crate already has, and Rust keywords.
const RESERVED: &[&str] = &[
    "real", "registry", "paper", "geared", "na", "as", "break", "const", "continue", "crate",
    "else", "enum", "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop", "match",
    "mod", "move", "mut", "pub", "ref", "return", "self", "static", "struct", "super", "trait",
    "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn", "abstract",
    "become", "box", "do", "final", "macro", "override", "priv", "typeof", "unsized", "virtual",
    "yield", "try", "gen",
];

/// The two robot file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Toml,
    Urdf,
}

/// The format of a path by its extension, in any letter case.
fn extension(path: &Path) -> Option<Kind> {
    let e = path.extension()?.to_string_lossy().to_ascii_lowercase();
    match e.as_str() {
        "toml" => Some(Kind::Toml),
        "urdf" => Some(Kind::Urdf),
        _ => None,
    }
}
