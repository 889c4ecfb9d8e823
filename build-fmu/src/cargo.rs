//! The one cargo invocation that builds the FMU's shared library, shared by
//! the packaging (`build-fmu`) and the benchmarks, so that both measure and
//! ship the same binary.

use crate::toolchain::{self, FmuCrate, Platform, ReadyLinker};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The cargo profile of the FMU's libraries (see the workspace Cargo.toml).
pub const FMU_PROFILE: &str = "fmu-release";

/// The command that builds the shared library of the FMU crate `fmu` for
/// the Rust `target` of a platform with its `linker`
/// ([`toolchain::ensure_platform_toolchain`]).
pub fn library_command(root: &Path, target: &str, fmu: &FmuCrate, linker: &ReadyLinker) -> Command {
    let variable = |what: &str| {
        format!(
            "CARGO_TARGET_{}_{what}",
            target.to_uppercase().replace('-', "_")
        )
    };
    let mut link_args: Vec<String> = Vec::new();
    let mut cmd = match linker {
        ReadyLinker::Zig { tools, glibc } => {
            let mut cmd = Command::new(tools.cargo_zigbuild());
            cmd.env("PATH", tools.path_variable());
            // cargo-zigbuild reads the glibc version off the target's suffix
            // and hands cargo the plain target.
            cmd.arg("rustc")
                .args(["--target", &format!("{target}.{glibc}")]);
            cmd
        }
        ReadyLinker::Gcc(cross) => {
            let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
            let mut cmd = Command::new(cargo);
            cmd.arg("rustc")
                .args(["--target", target])
                .env(variable("LINKER"), cross.linker);
            // A PE file carries its link time unless told not to: without it
            // two builds of the same sources differ (the FMU must be
            // reproducible).
            if target.contains("windows") {
                cmd.env(
                    variable("RUSTFLAGS"),
                    "-C link-arg=-Wl,--no-insert-timestamp",
                );
            }
            cmd
        }
        ReadyLinker::Lld {
            rust_lld,
            sdk,
            macos,
        } => {
            let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
            let mut cmd = Command::new(cargo);
            let stubs = sdk.join("usr/lib");
            cmd.arg("rustc")
                .args(["--target", target])
                .env(variable("LINKER"), rust_lld)
                .env(
                    variable("RUSTFLAGS"),
                    format!(
                        "-C linker-flavor=ld64.lld -C link-arg=-L{} -C link-arg=-dead_strip_dylibs",
                        stubs.display()
                    ),
                )
                .env("SDKROOT", sdk)
                .env("MACOSX_DEPLOYMENT_TARGET", macos);
            // The install name a loader records: the library by its name
            // under @rpath (not the build machine's path).
            link_args.extend([
                "-install_name".into(),
                format!("@rpath/{}.dylib", fmu.model_identifier),
            ]);
            cmd
        }
    };
    // Only the cdylib (not an rlib beside it): then LTO can make every
    // Rust function internal to the library and inline it into the exports.
    cmd.args(["--profile", FMU_PROFILE, "--lib", "-p", fmu.package])
        .args(["--crate-type", "cdylib"])
        .current_dir(root);
    if !link_args.is_empty() {
        cmd.arg("--");
        for a in link_args {
            cmd.args(["-C", &format!("link-arg={a}")]);
        }
    }
    cmd
}

/// Builds the knee's library for this machine with the packaging's
/// toolchain and invocation; returns its path (the benchmarks load it).
pub fn build_host_library(root: &Path) -> Result<PathBuf, String> {
    let platform = toolchain::host_platform();
    let linker =
        toolchain::ensure_platform_toolchain(&mut toolchain::Host, platform, &target_dir(root))?;
    let knee = &crate::registry::fmu(transfemoral_knee::variables::MODEL_IDENTIFIER).library;
    let status = library_command(root, platform.target, knee, &linker)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err("cargo build of the shared library failed".into());
    }
    Ok(library_path(root, platform, platform.target, knee))
}

/// Where [`library_command`] writes the library of `fmu` for a Rust
/// `target` of `platform`.
pub fn library_path(root: &Path, platform: &Platform, target: &str, fmu: &FmuCrate) -> PathBuf {
    target_dir(root)
        .join(target)
        .join(FMU_PROFILE)
        .join(platform.built(fmu.lib))
}

/// Cargo's target directory.
pub fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}
