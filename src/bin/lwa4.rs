//! `lwa4`: the thesis's experiments from the command line (`lwa4 --help`). The
//! implementation is `lwa4_sim::cli`.

fn main() -> std::process::ExitCode {
    lwa4::sim::cli::main()
}
