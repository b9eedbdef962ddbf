//! `tetvr stability`: the stability suite's table (`tetvr::stability`), written as Markdown and JSON.

use super::provenance::Provenance;
use std::path::PathBuf;
use tetvr::stability::{self, report, Env, Gpu};

#[derive(clap::Args)]
#[command(after_help = "Examples:
  tetvr stability                         every case, GPU rows where an adapter opens -> stability/
  tetvr stability --case grid --backend cpu   the grid cases, CPU rows only
  tetvr stability --list                  the cases and what each exercises")]
pub struct Args {
    /// Write stability.md (every row), summary.md (a line per case) and stability.json here.
    #[arg(long, default_value = "stability")]
    out: PathBuf,
    /// Where the GPU rows run: gpu (an error if no adapter opens), auto (any adapter that opens,
    /// software drivers included: these rows measure correctness, not speed), cpu (GPU rows skipped).
    #[arg(long, default_value = "auto", value_parser = super::choices(tetvr::render::BackendChoice::NAMES))]
    backend: String,
    /// Only the cases whose name contains this.
    #[arg(long, value_name = "NAME")]
    case: Option<String>,
    /// List the cases and exit.
    #[arg(long)]
    list: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let cases = stability::cases::all();
    if args.list {
        for c in &cases {
            println!("{:22} {}", c.name, c.what);
        }
        return Ok(());
    }
    if let Some(f) = &args.case {
        anyhow::ensure!(cases.iter().any(|c| c.name.contains(f.as_str())), "no case name contains '{f}'; `tetvr stability --list` lists them");
    }
    #[cfg(feature = "gpu")]
    let context = match args.backend.as_str() {
        "cpu" => None,
        choice => match tetvr::gpu::GpuContext::new() {
            Ok(g) => Some(g),
            Err(e) if choice == "auto" => {
                eprintln!("tetvr: GPU rows skipped ({e})");
                None
            }
            Err(e) => return Err(e.into()),
        },
    };
    #[cfg(feature = "gpu")]
    let (gpu, adapter) = match &context {
        Some(g) => (Gpu::On(g), g.describe()),
        None => (Gpu::Off(if args.backend == "cpu" { "--backend cpu".into() } else { "no GPU adapter opened".into() }), "none".into()),
    };
    #[cfg(not(feature = "gpu"))]
    let (gpu, adapter) = {
        anyhow::ensure!(args.backend != "gpu", "--backend gpu: this tetvr was built without the `gpu` feature; rebuild with default features");
        (Gpu::Off("built without the gpu feature".into()), "none".to_string())
    };
    let env = Env::from_source_tree(gpu);
    let rows = stability::run(&env, args.case.as_deref(), |c| eprintln!("tetvr stability: {}", c.name));
    let provenance = Provenance::now();
    let header = format!("{}; GPU rows on: {adapter}. `tetvr stability` regenerates this table.", provenance.line());
    std::fs::create_dir_all(&args.out).map_err(|e| anyhow::anyhow!("{}: {e}", args.out.display()))?;
    let md = report::markdown(&rows, &cases, &header);
    let json = serde_json::json!({ "provenance": provenance, "adapter": adapter, "rows": rows });
    let summary = report::summary(&rows, &cases, &header);
    for (name, text) in [("stability.md", md.clone()), ("summary.md", summary), ("stability.json", serde_json::to_string_pretty(&json)?)] {
        let path = args.out.join(name);
        std::fs::write(&path, text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    print!("{md}");
    let failed: Vec<String> = rows.iter().filter(|r| matches!(r.verdict, stability::Verdict::Fail(_))).map(|r| format!("{} / {}", r.case, r.method)).collect();
    anyhow::ensure!(failed.is_empty(), "{} rows failed their bound: {}", failed.len(), failed.join(", "));
    Ok(())
}
