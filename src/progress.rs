//! What a long render tells its caller, and how the caller stops it: a command line draws a bar from
//! `advance`, Python answers `cancelled` after Ctrl-C. Any `Fn(u64) + Sync` closure is a `Progress`
//! that never cancels.

/// Told how much of a render is done (rays or pixels, per finished tile); asked whether to stop.
pub trait Progress: Sync {
    /// `done` more units (rays for ray casting, pixels for projection) are finished.
    fn advance(&self, done: u64);

    /// True once the caller wants the render stopped: the tiles not yet started are skipped and
    /// the renderer returns `Error::Cancelled`.
    fn cancelled(&self) -> bool {
        false
    }
}

impl<F: Fn(u64) + Sync> Progress for F {
    fn advance(&self, done: u64) {
        self(done)
    }
}

/// No progress reported, never cancelled.
pub struct Quiet;

impl Progress for Quiet {
    fn advance(&self, _: u64) {}
}
