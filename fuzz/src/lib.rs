//! Fuzz targets for every reader (`tetvr::io::inputs::INPUT_KINDS`), run by `cargo fuzz`; see README.md.

pub mod limits;

#[global_allocator]
static ALLOCATOR: limits::Counting = limits::Counting;

/// One fuzz input: the contract of `limits::check`, with room for the sanitizer's slowdown.
pub fn fuzz(kind: &str, data: &[u8]) {
    limits::check(kind, data, 10);
}
