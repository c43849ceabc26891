//! The robot files of a folder and the names they are compiled in under: one rule for every
//! build script and listing.
//!
//! Every `*.toml` and `*.urdf` file is a robot. Its name is the file stem (`ur5-paper.toml` →
//! `ur5-paper`), except a URDF file whose stem a TOML file of the folder already has, which is
//! named `STEM-urdf` (`ur5.urdf` beside `ur5.toml` → `ur5-urdf`). Names are lower-case letters,
//! digits and `-`, starting with a letter, since they become Rust module names (`-` → `_`).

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
        .filter(|p| p.extension().is_some_and(|e| e == "toml" || e == "urdf"))
        .collect();
    paths.sort();
    let stem = |p: &Path| p.file_stem().map(|s| s.to_string_lossy().into_owned());
    let toml_stems: Vec<String> = paths
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter_map(|p| stem(p))
        .collect();
    let mut entries = Vec::with_capacity(paths.len());
    for path in paths {
        let Some(s) = stem(&path) else { continue };
        let is_urdf = path.extension().is_some_and(|e| e == "urdf");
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
        entries.push(RobotFileEntry { path, name });
    }
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    for pair in entries.windows(2) {
        if pair[0].module() == pair[1].module() {
            return Err(format!(
                "{} and {} give the same robot name `{}`; rename one",
                pair[0].path.display(),
                pair[1].path.display(),
                pair[0].name
            ));
        }
    }
    Ok(entries)
}
