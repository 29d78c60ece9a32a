//! `strata devices`: what each backend can run on.

#[derive(clap::Args)]
pub struct DevicesArgs {}

pub fn run(_a: DevicesArgs) -> anyhow::Result<()> {
    cuda_devices();

    wgpu_adapters();

    println!(
        "cpu: {} (the layered CPU backend and the f64 reference)",
        super::plural(rayon::current_num_threads(), "thread")
    );
    devices_all();
    Ok(())
}

/// What `strata render --backend B --devices all` would render on, per backend.
fn devices_all() {
    use strata::backend::devices::{self, DeviceList};
    use strata::backend::BackendKind;
    for kind in [BackendKind::Cuda, BackendKind::Wgpu, BackendKind::Cpu] {
        let name = super::options::name(kind);
        match devices::resolve(kind, &DeviceList::All) {
            Ok(ordinals) => {
                let labels: Vec<String> =
                    ordinals.iter().map(|&n| devices::label(kind, n)).collect();
                println!("--backend {name} --devices all: {}", labels.join(", "));
            }
            Err(e) => println!("--backend {name} --devices all: none ({e})"),
        }
    }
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

/// The CUDA GPUs (name, compute capability, memory), or why there are none.
#[cfg(feature = "cuda")]
fn cuda_devices() {
    use strata::backend::cuda;
    match cuda::list_devices() {
        Ok((driver, gpus)) if gpus.is_empty() => {
            println!("cuda: driver CUDA {driver}, no GPU")
        }
        Ok((driver, gpus)) => {
            for g in gpus {
                println!(
                    "cuda[{}]: {} (sm_{}{}, {:.1} GiB, driver CUDA {driver}, PTX ISA {}){}",
                    g.ordinal,
                    g.name,
                    g.compute.0,
                    g.compute.1,
                    g.memory as f64 / (1u64 << 30) as f64,
                    cuda::ptx_isa(),
                    if g.supported {
                        ""
                    } else {
                        ", too old for the strata kernels (need 7.0)"
                    }
                );
            }
        }
        Err(e) => println!("cuda: none ({e})"),
    }
}

#[cfg(not(feature = "cuda"))]
fn cuda_devices() {
    println!("cuda: not built into this binary (feature `cuda` off)");
}
