//! The one cargo invocation that builds the FMU's shared library, shared by
//! the packaging (`build-fmu`) and the benchmarks, so that both measure and
//! ship the same binary.

use crate::toolchain::CrossToolchain;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The cargo profile of the FMU's libraries (see the workspace Cargo.toml).
pub const FMU_PROFILE: &str = "fmu-release";

/// The command that builds the FMU's shared library, for `cross` or (None)
/// the host: the knee's, or with `features` (e.g. `gait-playback`) another
/// model's.
pub fn library_command(root: &Path, cross: Option<&CrossToolchain>) -> Command {
    model_library_command(root, cross, None)
}

/// [`library_command`] with the crate features that choose the model.
pub fn model_library_command(
    root: &Path,
    cross: Option<&CrossToolchain>,
    features: Option<&str>,
) -> Command {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    // Only the cdylib (not the rlib beside it): then LTO can make every
    // Rust function internal to the library and inline it into the exports.
    cmd.args([
        "rustc",
        "--profile",
        FMU_PROFILE,
        "--lib",
        "-p",
        "transfemoral-knee",
    ])
    .args(["--crate-type", "cdylib"])
    .current_dir(root);
    if let Some(features) = features {
        cmd.args(["--features", features]);
    }
    if let Some(cross) = cross {
        let variable = format!(
            "CARGO_TARGET_{}_LINKER",
            cross.target.to_uppercase().replace('-', "_")
        );
        cmd.args(["--target", cross.target])
            .env(variable, cross.linker);
        // A PE file carries its link time unless told not to: without it two
        // builds of the same sources differ (the FMU must be reproducible).
        if cross.target.contains("windows") {
            let flags = format!(
                "CARGO_TARGET_{}_RUSTFLAGS",
                cross.target.to_uppercase().replace('-', "_")
            );
            cmd.env(flags, "-C link-arg=-Wl,--no-insert-timestamp");
        }
    }
    cmd
}

/// Where [`library_command`] writes the library file `built`.
pub fn library_path(root: &Path, cross: Option<&CrossToolchain>, built: &str) -> PathBuf {
    let mut dir = target_dir(root);
    if let Some(cross) = cross {
        dir = dir.join(cross.target);
    }
    dir.join(FMU_PROFILE).join(built)
}

/// Cargo's target directory.
pub fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}
