//! `rig`: runs the organism firmware in its digital twin. See `rig --help`.

/// The commit this binary was built from, `+` when the tree had changes;
/// the package version where there is no git.
const BUILD: &str = git_version::git_version!(
    args = ["--always", "--dirty=+"],
    cargo_prefix = "",
    fallback = "unknown"
);

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(emergent_hil::cli::main_with_build(
        std::env::args_os(),
        BUILD,
    ))
}
