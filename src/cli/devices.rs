#[derive(clap::Args)]
pub struct Args {}

#[cfg(feature = "gpu")]
pub fn run(_: Args) -> anyhow::Result<()> {
    let all = tetvr::gpu::adapters();
    if all.is_empty() {
        println!("no GPU adapters");
    }
    for a in &all {
        println!("adapter   {a}");
    }
    let gpu = tetvr::gpu::GpuContext::new()?;
    println!("chosen    {}", gpu.describe());
    println!(
        "limits    storage binding {} MiB, buffer {} MiB, {} workgroups per dimension, {} invocations per workgroup",
        gpu.limits.max_storage_buffer_binding_size >> 20,
        gpu.limits.max_buffer_size >> 20,
        gpu.limits.max_compute_workgroups_per_dimension,
        gpu.limits.max_compute_invocations_per_workgroup
    );
    Ok(())
}

#[cfg(not(feature = "gpu"))]
pub fn run(_: Args) -> anyhow::Result<()> {
    anyhow::bail!("this tetvr was built without the `gpu` feature: rebuild with default features for GPU backends")
}
