//! The `wavetrace` command line (INTERFACE.md): render, compare, bench,
//! raytree, info, gen.

mod cli;

fn main() {
    std::process::exit(cli::run());
}
