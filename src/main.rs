//! The `vvl` binary: glue only; the logic lives in the library.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
