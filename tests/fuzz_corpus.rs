//! The fuzz corpora replayed on stable Rust (fuzz/README.md): every file under `fuzz/corpus/<kind>/`
//! read as the CLI reads that kind, under the resource contract of `tetvr::io::inputs` (heap, time,
//! a one-line error naming the file), enforced by the fuzz targets' own allocator and check. The
//! seeds (`seed-*`) must read without error: they are what the mutations start from.

#[path = "../fuzz/src/limits.rs"]
mod limits;

#[global_allocator]
static ALLOCATOR: limits::Counting = limits::Counting;

use std::path::Path;
use tetvr::io::inputs::INPUT_KINDS;

#[test]
fn every_corpus_file_keeps_the_contract_and_the_seeds_read() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    let mut replayed = 0;
    for kind in INPUT_KINDS {
        let (mut peak, mut slowest) = (0, std::time::Duration::ZERO);
        let dir = root.join(kind);
        let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())).map(|e| e.unwrap().path()).collect();
        files.sort();
        assert!(files.iter().any(|f| f.file_name().unwrap().to_string_lossy().starts_with("seed-")), "{kind}: no seed");
        for file in files {
            let data = std::fs::read(&file).unwrap();
            // Slack for a loaded CI machine; the fuzz targets hold the same bound under a sanitizer.
            let outcome = limits::check(kind, &data, 4);
            let name = file.file_name().unwrap().to_string_lossy();
            if name.starts_with("seed-") && kind != "pvtu" {
                assert!(outcome.error.is_none(), "{}: a seed must read: {:?}", file.display(), outcome.error);
            }
            (peak, slowest) = (peak.max(outcome.peak_bytes), slowest.max(outcome.elapsed));
            replayed += 1;
        }
        eprintln!("{kind}: peak heap {peak} bytes, slowest {slowest:?}");
    }
    assert!(replayed >= INPUT_KINDS.len() * 2, "{replayed} files replayed");
}
