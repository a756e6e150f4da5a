//! `lwa4`: the thesis's experiments from the command line (`lwa4 --help`). The
//! implementation is the crate `lwa4-cli` (crates/lwa4-cli).

fn main() -> std::process::ExitCode {
    lwa4_cli::main()
}
