//! The `tetvr` command line: a thin front end over the library. Errors print as one line and exit 2.

mod cli;

fn main() {
    let code = match cli::run() {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("tetvr: error: {e:#}");
            2
        }
    };
    std::process::exit(code);
}
