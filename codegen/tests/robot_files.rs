//! The naming rule of robot files: stems, `-urdf` beside a TOML of the same stem, extensions in
//! any case, dotfiles skipped, and names that would collide or are reserved refused by name.

use codegen::robot_files::robot_files;

fn folder(name: &str, files: &[&str]) -> std::path::PathBuf {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("robot-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in files {
        std::fs::write(dir.join(f), "").unwrap();
    }
    dir
}

#[test]
fn names_come_from_stems_and_a_urdf_beside_its_toml_is_stem_urdf() {
    let dir = folder(
        "ok",
        &[
            "ur5.toml",
            "ur5.urdf",
            "arm-two.URDF",
            ".#ur5.toml",
            "notes.md",
        ],
    );
    let entries = robot_files(&dir).unwrap();
    let names: Vec<(&str, String, String)> = entries
        .iter()
        .map(|e| (e.name.as_str(), e.module(), e.variant()))
        .collect();
    assert_eq!(
        names,
        vec![
            ("arm-two", "arm_two".into(), "ArmTwo".into()),
            ("ur5", "ur5".into(), "Ur5".into()),
            ("ur5-urdf", "ur5_urdf".into(), "Ur5Urdf".into()),
        ]
    );
}

#[test]
fn colliding_reserved_or_malformed_names_are_refused_naming_the_file() {
    for (files, needles) in [
        (
            vec!["ur-5.toml", "ur5.toml"],
            vec!["ur-5.toml", "ur5.toml", "same robot name"],
        ),
        (vec!["paper.toml"], vec!["paper.toml", "already uses"]),
        (vec!["type.urdf"], vec!["type.urdf", "already uses"]),
        (vec!["UR5.toml"], vec!["UR5.toml", "lower-case"]),
        (vec!["5ur.toml"], vec!["5ur.toml", "starting with a letter"]),
    ] {
        let dir = folder(&files[0].replace('.', "-"), &files);
        let err = robot_files(&dir).unwrap_err();
        for n in needles {
            assert!(err.contains(n), "`{n}` missing from {err}");
        }
    }
    assert!(robot_files(std::path::Path::new("/nonexistent/robots")).is_err());
}
