//! The `cspr` command line: parse, call the library, print. No numerics here.

fn main() {
    std::process::exit(cspr::cli::run(std::env::args_os()));
}
