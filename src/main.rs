//! The `fluxcamp` command.

fn main() -> std::process::ExitCode {
    fluxcamp::cli::main()
}
