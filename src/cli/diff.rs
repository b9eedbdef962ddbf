use std::path::PathBuf;
use tetvr::image::Image;

#[derive(clap::Args)]
pub struct Args {
    /// First image (.exr for linear values, or .png).
    a: PathBuf,
    /// Second image, the same size.
    b: PathBuf,
    /// Write a heat map of the per-pixel difference (black none, white at --scale and above).
    #[arg(long, value_name = "OUT.png")]
    heatmap: Option<PathBuf>,
    /// The difference shown as white in the heat map [default: the largest difference].
    #[arg(long)]
    scale: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (a, b) = (Image::load(&args.a)?, Image::load(&args.b)?);
    let d = a.diff(&b)?;
    if let Some(path) = &args.heatmap {
        let scale = args.scale.unwrap_or(d.max_abs).max(f64::MIN_POSITIVE);
        a.heatmap(&b, scale).save(path, [0.0; 3])?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&d)?);
    } else {
        println!("RMSE {:.6e}  max abs {:.6e} at pixel ({}, {})  PSNR {:.2} dB", d.rmse, d.max_abs, d.max_at.0, d.max_at.1, d.psnr_db);
    }
    Ok(())
}
