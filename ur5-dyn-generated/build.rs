//! Runs the `codegen` crate on `robots/ur5.toml`, `robots/ur5-paper.toml` and
//! `robots/ur5-geared.toml` at build time,
//! writing the generated modules into `OUT_DIR`.

use std::path::{Path, PathBuf};

fn generate(workspace: &Path, out_dir: &Path, robot_file: &str, out_name: &str) {
    let path = workspace.join(robot_file);
    println!("cargo:rerun-if-changed={}", path.display());
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let robot = codegen::Robot::from_toml_str(&text, robot_file).unwrap_or_else(|e| panic!("{e}"));
    let module =
        codegen::generate_module(&robot, robot_file, &text, codegen::RuntimeLocation::Parent)
            .unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(out_dir.join(out_name), module.source)
        .unwrap_or_else(|e| panic!("cannot write {out_name}: {e}"));
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let workspace = manifest
        .parent()
        .expect("crate lives in the workspace")
        .to_path_buf();
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("set by cargo"));
    generate(&workspace, &out_dir, "robots/ur5.toml", "ur5.rs");
    generate(
        &workspace,
        &out_dir,
        "robots/ur5-paper.toml",
        "ur5_paper.rs",
    );
    generate(
        &workspace,
        &out_dir,
        "robots/ur5-geared.toml",
        "ur5_geared.rs",
    );
    let runtime = codegen::emit::generate_runtime_with_lanes().expect("runtime tokens parse");
    std::fs::write(out_dir.join("real.rs"), runtime).expect("cannot write real.rs");
    println!("cargo:rerun-if-changed=build.rs");
}
