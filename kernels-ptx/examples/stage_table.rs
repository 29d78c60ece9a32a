//! Prints the registry's stage table: one line per PTX entry point, its name, then its
//! parameters in order (`params`, the work list for a listed kernel, then the buffers).
//! ci/build-ptx.sh reads the names from here to check that each is in the built PTX.
//!
//!   cargo run --release -q -p strata-kernels --example stage_table

use strata_kernels::registry::KERNELS;

fn main() {
    for k in &KERNELS {
        let mut params: Vec<&str> = k.args().map(|a| a.buf.name()).collect();
        if k.listed {
            params.insert(1, "list");
        }
        println!("{} {}", k.name, params.join(" "));
    }
}
