//! The `clfcert` command line. Exit codes are documented in [`clfcert::verdict`].
mod cli;

fn main() {
    std::process::exit(cli::main());
}
