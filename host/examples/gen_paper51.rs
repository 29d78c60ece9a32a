//! Prints scenes/paper51.toml: `cargo run -p strata --example gen_paper51 > scenes/paper51.toml`.

fn main() {
    print!("{}", strata::scene::paper51::generate());
}
