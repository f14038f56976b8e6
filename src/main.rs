//! `vehsim`: see [`vehsim::cli`].

fn main() -> std::process::ExitCode {
    vehsim::cli::main()
}
