//! The `airgem` command-line tool: a thin binary over `airgem_runner`.

fn main() -> std::process::ExitCode {
    airgem_runner::cli::main()
}
