//! The `flexarm` binary; everything is in the crate's library half (`src/lib.rs`), which the
//! fuzz target for the command-line arguments shares.

fn main() -> std::process::ExitCode {
    flexarm_cli::main()
}
