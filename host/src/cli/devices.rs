//! `strata devices`: what each backend can run on.

#[derive(clap::Args)]
pub struct DevicesArgs {}

pub fn run(_a: DevicesArgs) -> anyhow::Result<()> {
    // CUDA: the cuda branch lists its GPUs here (name, compute capability, memory), or why
    // there are none (no libcuda, no device).
    println!("cuda: not built into this binary yet");

    wgpu_adapters();

    println!(
        "cpu: {} threads (the layered CPU backend and the f64 reference)",
        rayon::current_num_threads()
    );
    Ok(())
}

#[cfg(feature = "wgpu")]
fn wgpu_adapters() {
    let adapters = strata_wgpu::list_adapters();
    if adapters.is_empty() {
        println!(
            "wgpu: no adapter (on a machine without a GPU: apt-get install mesa-vulkan-drivers)"
        );
    }
    for (i, a) in adapters.iter().enumerate() {
        let auto = if a.is_gpu() {
            ""
        } else {
            ", not taken by --backend auto"
        };
        println!(
            "wgpu[{i}]: {} ({:?}, {:?}, driver {}{auto})",
            a.name, a.device_type, a.backend, a.driver
        );
    }
}

#[cfg(not(feature = "wgpu"))]
fn wgpu_adapters() {
    println!("wgpu: strata was built without the `wgpu` feature");
}
