//! The `tetvr` command line: a thin front end over the library. Errors print as one line and exit 2.

mod cli;

fn main() {
    // Output piped into `head` and closed early ends the program quietly, as other Unix tools do,
    // instead of a panic on the failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE, before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let code = match cli::run() {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("tetvr: error: {e:#}");
            2
        }
    };
    std::process::exit(code);
}
