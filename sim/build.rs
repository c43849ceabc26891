//! Build script: `SIM_SOURCE_HASH`, a hash of every source the simulator's numbers depend on
//! (this crate, the controllers, the generator, the robot files), so a campaign folder written
//! by another build of different code is refused on resume and merge.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else if matches!(
            p.extension().and_then(|x| x.to_str()),
            Some("rs" | "toml" | "fis")
        ) {
            out.push(p);
        }
    }
}

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
    let root = manifest.parent().map(Path::to_path_buf).unwrap_or_default();
    let dirs = [
        manifest.join("src"),
        manifest.join("scenarios"),
        manifest.join("campaigns"),
        root.join("controllers/src"),
        root.join("codegen/src"),
        root.join("ur5-dyn-generated/src"),
        root.join("ur5-dyn-generated/build.rs"),
        root.join("robots"),
    ];
    let mut all = Vec::new();
    for d in &dirs {
        println!("cargo:rerun-if-changed={}", d.display());
        if d.is_file() {
            all.push(d.clone());
        } else {
            files(d, &mut all);
        }
    }
    all.sort();
    // FNV-1a over (relative path, contents) of every file, in sorted order
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for f in &all {
        let rel = f.strip_prefix(&root).unwrap_or(f);
        eat(rel.to_string_lossy().as_bytes());
        eat(&std::fs::read(f).unwrap_or_default());
    }
    println!("cargo:rustc-env=SIM_SOURCE_HASH={h:016x}");
}
