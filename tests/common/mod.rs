#![allow(dead_code)]
use std::path::{Path, PathBuf};

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name)
}

/// `../shared/data/<name>`, or None (with a message) where the shared data folder is absent.
pub fn shared_data(name: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(name);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("skipped: {} is absent (the real meshes live in ../shared/data beside the project)", p.display());
        None
    }
}
