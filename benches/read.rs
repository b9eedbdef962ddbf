//! Reading one file as `tetvr` does (read, validate, build the tet mesh), one field decoded: the load
//! time (best of REPEATS) and the process's peak resident memory (and its children's: a reader run in
//! a child process) against the mesh built. One JSON line;
//! `benches/formats.sh` runs it on the same mesh in every format.
//!
//!     cargo bench --bench read -- FILE FIELD [REPEATS]

use std::time::Instant;
use tetvr::FieldSelection;

/// This process's peak resident set (VmHWM), in bytes.
fn peak_rss() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status.lines().find_map(|l| l.strip_prefix("VmHWM:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok()).map_or(0, |kb| kb * 1024)
}

/// The largest peak resident set of any child this process waited for (CGNS reads in a forked child).
fn child_peak_rss() -> u64 {
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) } != 0 {
        return 0;
    }
    usage.ru_maxrss as u64 * 1024
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let (Some(file), Some(field)) = (args.first(), args.get(1)) else {
        eprintln!("usage: cargo bench --bench read -- FILE FIELD [REPEATS]");
        std::process::exit(2);
    };
    let repeats: usize = args.get(2).and_then(|r| r.parse().ok()).unwrap_or(3);
    let selection = FieldSelection::Names(vec![field.clone()]);
    let mut best = f64::INFINITY;
    let mut mesh = None;
    for _ in 0..repeats {
        drop(mesh.take());
        let start = Instant::now();
        let m = tetvr::io::load_step(std::path::Path::new(file), &selection, tetvr::io::ReadOptions::default()).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
        best = best.min(start.elapsed().as_secs_f64() * 1e3);
        mesh = Some(m);
    }
    let m = mesh.expect("at least one repeat");
    println!(
        "{{\"file\": {:?}, \"cells\": {}, \"tets\": {}, \"points\": {}, \"load_ms\": {:.1}, \"peak_rss_bytes\": {}, \"child_peak_rss_bytes\": {}, \"mesh_bytes\": {}}}",
        file,
        m.report().cells_in_file,
        m.tet_count(),
        m.point_count(),
        best,
        peak_rss(),
        child_peak_rss(),
        m.memory_bytes()
    );
}
