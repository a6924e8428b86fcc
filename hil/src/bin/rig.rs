//! `rig`: runs the organism firmware in its digital twin. See `rig --help`.

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(emergent_hil::cli::main_with(std::env::args_os()))
}
