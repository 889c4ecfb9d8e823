//! The platforms an FMU carries and the toolchains that build them: which
//! Rust target, and which linker.
//!
//! The Linux binaries are linked by zig (PyPI's `ziglang`, driven by
//! `cargo-zigbuild`, both pinned in `build-fmu/zig-requirements.txt` and
//! installed into a virtual environment under the target directory) against
//! the symbol versions of glibc 2.17, the manylinux2014 floor: linked by the
//! system's gcc they take the newest versions of the build machine's glibc
//! (`fstat64@GLIBC_2.33` on Debian 12) and do not load on RHEL 8, Ubuntu
//! 20.04 or older cluster machines. zig carries the headers and link stubs
//! of every glibc version, so no old sysroot or container is needed, and it
//! cross-links aarch64 the same way; rustc still compiles every instruction,
//! so the results stay bit-identical. The Windows DLL keeps mingw-w64 from
//! Debian's packages, which links against system DLLs only.
//!
//! The macOS binaries (x86_64 and arm64, one universal file for FMI 2.0's
//! darwin64) are linked by LLVM's Mach-O linker, rustup's own `rust-lld`
//! as ld64.lld, against the link stubs (.tbd) of macOS's libSystem that
//! zig carries; no SDK is needed for a library that calls the system's C
//! library only. Not zig's own Mach-O linker: it ignores the exported-symbol
//! list rustc passes, so the dylib exported every Rust symbol (1972 where
//! the Linux library exports the FMI functions only); ld64.lld honours it,
//! and signs the arm64 slice ad hoc as macOS requires. They are built and
//! inspected here (tests/python/test_macos.py), not run: no Mac is here.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A platform folder of the FMU and how to build its binary.
#[derive(Debug)]
pub struct Platform {
    /// The folder under `binaries/` (FMI 2.0's name, or FMI 3.0's where FMI
    /// 2.0 has none).
    pub folder: &'static str,
    /// The Rust target.
    pub target: &'static str,
    /// FMI 3.0's folder of the binary (section 2.5.1.1), where it is one
    /// binary.
    pub fmi3_folder: &'static str,
    /// For a universal binary: its slices (built one by one and joined;
    /// FMI 3.0 has a folder each), else empty.
    pub slices: &'static [Slice],
    pub linker: Linker,
    /// A shared library's file name is `{prefix}{name}{extension}`.
    pub library_prefix: &'static str,
    pub library_extension: &'static str,
}

/// One architecture of a universal binary.
#[derive(Debug)]
pub struct Slice {
    /// The Rust target.
    pub target: &'static str,
    /// The architecture's name in the Mach-O fat header.
    pub arch: &'static str,
    /// FMI 3.0's folder of the slice.
    pub fmi3_folder: &'static str,
}

impl Platform {
    /// The Rust targets built: the platform's, or its slices'.
    pub fn targets(&self) -> Vec<&'static str> {
        match self.slices {
            [] => vec![self.target],
            slices => slices.iter().map(|s| s.target).collect(),
        }
    }

    /// FMI 3.0's folders of the platform's binaries.
    pub fn fmi3_folders(&self) -> Vec<&'static str> {
        match self.slices {
            [] => vec![self.fmi3_folder],
            slices => slices.iter().map(|s| s.fmi3_folder).collect(),
        }
    }

    /// The file cargo writes for the library crate `lib` (its lib name).
    pub fn built(&self, lib: &str) -> String {
        format!("{}{lib}{}", self.library_prefix, self.library_extension)
    }

    /// The binary's name in the FMU: the model identifier (FMI 2.0 §2.3).
    pub fn packaged(&self, model_identifier: &str) -> String {
        format!("{model_identifier}{}", self.library_extension)
    }
}

/// The crate of an FMU's shared library (`fmu/…`): one per model, named in
/// the registry (`crate::registry::FMUS`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FmuCrate {
    /// The cargo package.
    pub package: &'static str,
    /// Its lib name (the file cargo writes).
    pub lib: &'static str,
    /// The FMU's model identifier (the binary's name in the FMU).
    pub model_identifier: &'static str,
}

/// How a platform's library is linked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Linker {
    /// zig through cargo-zigbuild, against the symbol versions of this
    /// glibc (the oldest glibc the binary loads on).
    Zig { glibc: &'static str },
    /// A C cross linker from a Debian package.
    Gcc(CrossToolchain),
    /// rustup's rust-lld as ld64.lld against zig's libSystem stubs, for
    /// this oldest macOS.
    Lld { macos: &'static str },
}

/// A C linker for a Rust target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CrossToolchain {
    pub target: &'static str,
    pub linker: &'static str,
    /// The Debian/Ubuntu package that installs `linker`.
    pub package: &'static str,
}

/// The oldest glibc the Linux binaries load on: manylinux2014's.
pub const OLDEST_GLIBC: &str = "2.17";

/// The oldest macOS the macOS binaries load on: the first with Apple
/// silicon, the arm64 Rust target's floor.
pub const OLDEST_MACOS: &str = "11.0";

pub const PLATFORMS: [Platform; 4] = [
    Platform {
        folder: "linux64",
        target: "x86_64-unknown-linux-gnu",
        fmi3_folder: "x86_64-linux",
        linker: Linker::Zig {
            glibc: OLDEST_GLIBC,
        },
        library_prefix: "lib",
        library_extension: ".so",
        slices: &[],
    },
    Platform {
        folder: "win64",
        target: "x86_64-pc-windows-gnu",
        fmi3_folder: "x86_64-windows",
        linker: Linker::Gcc(CrossToolchain {
            target: "x86_64-pc-windows-gnu",
            linker: "x86_64-w64-mingw32-gcc",
            package: "gcc-mingw-w64-x86-64",
        }),
        library_prefix: "",
        library_extension: ".dll",
        slices: &[],
    },
    Platform {
        folder: "aarch64-linux",
        target: "aarch64-unknown-linux-gnu",
        fmi3_folder: "aarch64-linux",
        linker: Linker::Zig {
            glibc: OLDEST_GLIBC,
        },
        library_prefix: "lib",
        library_extension: ".so",
        slices: &[],
    },
    // FMI 2.0 names one folder for macOS: a universal binary, as importers
    // on both kinds of Mac look there; FMI 3.0 has a folder per slice.
    Platform {
        folder: "darwin64",
        target: "x86_64-apple-darwin",
        fmi3_folder: "x86_64-darwin",
        linker: Linker::Lld {
            macos: OLDEST_MACOS,
        },
        library_prefix: "lib",
        library_extension: ".dylib",
        slices: &[
            Slice {
                target: "x86_64-apple-darwin",
                arch: "x86_64",
                fmi3_folder: "x86_64-darwin",
            },
            Slice {
                target: "aarch64-apple-darwin",
                arch: "arm64",
                fmi3_folder: "aarch64-darwin",
            },
        ],
    },
];

/// The platform of an FMU folder name.
pub fn platform(folder: &str) -> Option<&'static Platform> {
    PLATFORMS.iter().find(|p| p.folder == folder)
}

/// The platform of this machine's own binaries (the demo and the
/// benchmarks load it).
pub fn host_platform() -> &'static Platform {
    platform("linux64").expect("linux64 is a platform")
}

/// The pinned zig toolchain: a virtual environment with `ziglang` and
/// `cargo-zigbuild` (its `bin` folder).
#[derive(Debug, Clone)]
pub struct ZigTools {
    pub bin: PathBuf,
}

impl ZigTools {
    /// The cargo-zigbuild program.
    pub fn cargo_zigbuild(&self) -> PathBuf {
        self.bin.join("cargo-zigbuild")
    }

    /// PATH with the environment first: cargo-zigbuild finds zig as the
    /// `ziglang` module of the `python3` it finds there.
    pub fn path_variable(&self) -> std::ffi::OsString {
        let mut paths = vec![self.bin.clone()];
        if let Some(path) = std::env::var_os("PATH") {
            paths.extend(std::env::split_paths(&path));
        }
        std::env::join_paths(paths).expect("PATH entries without separators")
    }
}

/// The requirements of the zig toolchain (pinned versions).
pub const ZIG_REQUIREMENTS: &str = include_str!("../zig-requirements.txt");

/// Makes the pinned zig toolchain available under `target_dir`: a virtual
/// environment made with `python3 -m venv` and the pinned packages, made
/// again when the pins change.
pub fn ensure_zig(target_dir: &Path) -> Result<ZigTools, String> {
    let venv = target_dir.join("zig-toolchain");
    let tools = ZigTools {
        bin: venv.join("bin"),
    };
    let stamp = venv.join("requirements.txt");
    if std::fs::read_to_string(&stamp).is_ok_and(|s| s == ZIG_REQUIREMENTS)
        && tools.cargo_zigbuild().is_file()
    {
        return Ok(tools);
    }
    println!(
        "installing the pinned zig linker into {} (python3 -m venv; pip install ziglang cargo-zigbuild)",
        venv.display()
    );
    let run = |program: &Path, args: &[&str]| -> Result<(), String> {
        let status = Command::new(program)
            .args(args)
            .status()
            .map_err(|e| format!("cannot run {}: {e}", program.display()))?;
        if status.success() {
            Ok(())
        } else {
            Err(format!("`{} {}` failed", program.display(), args.join(" ")))
        }
    };
    let hint = "the Linux binaries are linked by zig against glibc 2.17; it needs python3 with venv and pip (Debian: apt-get install python3-venv) and PyPI";
    run(
        Path::new("python3"),
        &["-m", "venv", &venv.to_string_lossy()],
    )
    .map_err(|e| format!("{e}: {hint}"))?;
    let requirements = venv.join("requirements.in");
    std::fs::write(&requirements, ZIG_REQUIREMENTS).map_err(|e| e.to_string())?;
    run(
        &tools.bin.join("python"),
        &[
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "-r",
            &requirements.to_string_lossy(),
        ],
    )
    .map_err(|e| format!("{e}: {hint}"))?;
    std::fs::write(&stamp, ZIG_REQUIREMENTS).map_err(|e| e.to_string())?;
    Ok(tools)
}

/// A platform's linker, installed and ready: what the cargo invocation
/// ([`crate::cargo::library_command`]) runs.
#[derive(Debug, Clone)]
pub enum ReadyLinker {
    /// zig through the pinned cargo-zigbuild, against this glibc.
    Zig {
        tools: ZigTools,
        glibc: &'static str,
    },
    /// A C cross linker on the PATH.
    Gcc(CrossToolchain),
    /// rust-lld and a folder of macOS link stubs (`usr/lib/*.tbd`).
    Lld {
        rust_lld: PathBuf,
        sdk: PathBuf,
        macos: &'static str,
    },
}

/// Makes a platform's toolchain available: the Rust target, and zig or the
/// C cross linker.
pub fn ensure_platform_toolchain(
    system: &mut impl System,
    platform: &Platform,
    target_dir: &Path,
) -> Result<ReadyLinker, String> {
    for target in platform.targets() {
        ensure_rust_target(system, target)?;
    }
    match platform.linker {
        Linker::Zig { glibc } => Ok(ReadyLinker::Zig {
            tools: ensure_zig(target_dir)?,
            glibc,
        }),
        Linker::Gcc(cross) => {
            ensure_cross_toolchain(system, &cross).map(|()| ReadyLinker::Gcc(cross))
        }
        Linker::Lld { macos } => Ok(ReadyLinker::Lld {
            rust_lld: rust_lld()?,
            sdk: macos_link_stubs(&ensure_zig(target_dir)?, target_dir)?,
            macos,
        }),
    }
}

/// One universal (fat) Mach-O file of thin libraries, each slice byte for
/// byte (their signatures stay valid: a signature covers its slice only).
pub fn universal_binary(libraries: Vec<Vec<u8>>) -> Result<Vec<u8>, String> {
    let mut fat = fat_macho::FatWriter::new();
    for library in libraries {
        fat.add(library).map_err(|e| e.to_string())?;
    }
    let mut bytes = Vec::new();
    fat.write_to(&mut bytes).map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// A platform's binary under FMI 3.0's folder names: the binary, or a
/// universal binary's slices, byte for byte.
pub fn fmi3_binaries(
    platform: &Platform,
    binary: &[u8],
) -> Result<Vec<(&'static str, Vec<u8>)>, String> {
    if platform.slices.is_empty() {
        return Ok(vec![(platform.fmi3_folder, binary.to_vec())]);
    }
    let reader = fat_macho::FatReader::new(binary).map_err(|e| e.to_string())?;
    platform
        .slices
        .iter()
        .map(|s| {
            reader
                .extract(s.arch)
                .map(|slice| (s.fmi3_folder, slice.to_vec()))
                .ok_or_else(|| format!("the universal binary has no {} slice", s.arch))
        })
        .collect()
}

/// rustup's rust-lld of the toolchain that builds (beside its own
/// libraries: `rustc --print sysroot`, the host's `lib/rustlib/<host>/bin`).
fn rust_lld() -> Result<PathBuf, String> {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let output = |args: &[&str]| -> Result<String, String> {
        let out = Command::new(&rustc)
            .args(args)
            .output()
            .map_err(|e| format!("cannot run rustc: {e}"))?;
        Ok(String::from_utf8_lossy(&out.stdout).trim().to_owned())
    };
    let sysroot = output(&["--print", "sysroot"])?;
    let host = output(&["-vV"])?
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(str::to_owned))
        .ok_or("rustc -vV names no host")?;
    let lld = Path::new(&sysroot)
        .join("lib/rustlib")
        .join(host)
        .join("bin/rust-lld");
    if lld.is_file() {
        Ok(lld)
    } else {
        Err(format!(
            "{} is not there: the macOS binaries are linked by rustup's rust-lld (a rustup toolchain has it)",
            lld.display()
        ))
    }
}

/// The link stubs of the macOS libraries rustc's standard library names
/// (-lSystem, -lc, -lm, -liconv), in `target_dir/macos-link-stubs/usr/lib`:
/// zig's libSystem.tbd, as libc and libm too (on macOS both are libSystem),
/// and a symbol-free stub of /usr/lib/libiconv.2.dylib (nothing calls it;
/// `-dead_strip_dylibs` then leaves it out of the load commands).
fn macos_link_stubs(zig: &ZigTools, target_dir: &Path) -> Result<PathBuf, String> {
    let venv = zig.bin.parent().ok_or("the zig toolchain has no folder")?;
    let lib = std::fs::read_dir(venv.join("lib"))
        .map_err(|e| format!("{}: {e}", venv.display()))?
        .filter_map(Result::ok)
        .map(|e| {
            e.path()
                .join("site-packages/ziglang/lib/libc/darwin/libSystem.tbd")
        })
        .find(|p| p.is_file())
        .ok_or_else(|| format!("zig under {} carries no libSystem.tbd", venv.display()))?;
    let sdk = target_dir.join("macos-link-stubs");
    let usr_lib = sdk.join("usr/lib");
    std::fs::create_dir_all(&usr_lib).map_err(|e| e.to_string())?;
    let system = std::fs::read(&lib).map_err(|e| format!("{}: {e}", lib.display()))?;
    for name in ["libSystem.tbd", "libc.tbd", "libm.tbd"] {
        std::fs::write(usr_lib.join(name), &system).map_err(|e| e.to_string())?;
    }
    std::fs::write(usr_lib.join("libiconv.tbd"), ICONV_STUB).map_err(|e| e.to_string())?;
    Ok(sdk)
}

/// A text-based stub (TAPI v4) of macOS's libiconv: its install name and
/// versions, no symbols.
const ICONV_STUB: &str = "--- !tapi-tbd\ntbd-version: 4\ntargets: [ x86_64-macos, arm64-macos ]\ninstall-name: '/usr/lib/libiconv.2.dylib'\ncurrent-version: 7\ncompatibility-version: 7\n...\n";

/// What the toolchain set-up asks of the machine; the real one runs
/// commands, a test one records them.
pub trait System {
    /// Whether `program --version` runs and succeeds.
    fn has_program(&self, program: &str) -> bool;
    fn is_root(&self) -> bool;
    /// The installed Rust targets, or None without rustup.
    fn installed_rust_targets(&self) -> Option<Vec<String>>;
    /// Runs a command, with its output shown to the user; true on success.
    fn run(&mut self, program: &str, args: &[&str]) -> bool;
}

/// This machine.
pub struct Host;

impl System for Host {
    fn has_program(&self, program: &str) -> bool {
        Command::new(program)
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    }

    fn is_root(&self) -> bool {
        Command::new("id")
            .arg("-u")
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
    }

    fn installed_rust_targets(&self) -> Option<Vec<String>> {
        let output = Command::new("rustup")
            .args(["target", "list", "--installed"])
            .output()
            .ok()?;
        output.status.success().then(|| {
            String::from_utf8_lossy(&output.stdout)
                .lines()
                .map(|l| l.trim().to_string())
                .collect()
        })
    }

    fn run(&mut self, program: &str, args: &[&str]) -> bool {
        Command::new(program)
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .is_ok_and(|s| s.success())
    }
}

/// Adds the Rust target with rustup when it is missing.
fn ensure_rust_target(system: &mut impl System, target: &str) -> Result<(), String> {
    match system.installed_rust_targets() {
        Some(targets) if targets.iter().any(|t| t == target) => Ok(()),
        Some(_) => {
            println!("installing the Rust target {target} (rustup target add {target})");
            if system.run("rustup", &["target", "add", target]) {
                Ok(())
            } else {
                Err(format!("`rustup target add {target}` failed"))
            }
        }
        None => Err(format!(
            "rustup is not available: add the Rust target {target} to your toolchain"
        )),
    }
}

/// Makes a cross toolchain available: adds the Rust target and installs the
/// Debian package of the linker that is missing, where this machine allows
/// it (root with apt-get); otherwise says what to install.
pub fn ensure_cross_toolchain(
    system: &mut impl System,
    toolchain: &CrossToolchain,
) -> Result<(), String> {
    let CrossToolchain {
        target,
        linker,
        package,
    } = *toolchain;
    ensure_rust_target(system, target)?;
    if system.has_program(linker) {
        return Ok(());
    }
    if !(system.is_root() && system.has_program("apt-get")) {
        return Err(format!(
            "the linker {linker} is missing: install it (Debian/Ubuntu: sudo apt-get install {package})"
        ));
    }
    println!("installing the linker {linker} (apt-get install {package})");
    if !(system.run("apt-get", &["update", "-qq"])
        && system.run("apt-get", &["install", "-y", "-qq", package]))
    {
        return Err(format!("apt-get install {package} failed"));
    }
    if !system.has_program(linker) {
        return Err(format!(
            "apt-get installed {package}, but the linker {linker} is still not found"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A machine with the programs named and rustup with the host target;
    /// as root with a working apt-get, installing a package adds the
    /// programs it provides.
    struct FakeMachine {
        programs: Vec<String>,
        targets: Vec<String>,
        commands: Vec<String>,
        root: bool,
        apt_provides: bool,
    }

    impl FakeMachine {
        fn new(programs: &[&str]) -> Self {
            FakeMachine {
                programs: programs.iter().map(|p| p.to_string()).collect(),
                targets: vec!["x86_64-unknown-linux-gnu".into()],
                commands: Vec::new(),
                root: true,
                apt_provides: true,
            }
        }
    }

    impl System for FakeMachine {
        fn has_program(&self, program: &str) -> bool {
            self.programs.iter().any(|p| p == program)
        }
        fn is_root(&self) -> bool {
            self.root
        }
        fn installed_rust_targets(&self) -> Option<Vec<String>> {
            Some(self.targets.clone())
        }
        fn run(&mut self, program: &str, args: &[&str]) -> bool {
            self.commands.push(format!("{program} {}", args.join(" ")));
            let provided = match (program, args) {
                ("apt-get", ["install", "-y", "-qq", "gcc-mingw-w64-x86-64"]) => {
                    "x86_64-w64-mingw32-gcc"
                }
                ("apt-get", ["install", "-y", "-qq", "gcc-aarch64-linux-gnu"]) => {
                    "aarch64-linux-gnu-gcc"
                }
                ("rustup", ["target", "add", target]) => {
                    self.targets.push(target.to_string());
                    return true;
                }
                _ => return true,
            };
            if self.apt_provides {
                self.programs.push(provided.into());
            }
            true
        }
    }

    /// Two gcc cross toolchains for the installer's rules: the Windows one
    /// of [`PLATFORMS`], and one for aarch64 (which the FMU links with zig).
    fn toolchain(folder: &str) -> CrossToolchain {
        match (folder, platform(folder).map(|p| p.linker)) {
            (_, Some(Linker::Gcc(cross))) => cross,
            _ => CrossToolchain {
                target: "aarch64-unknown-linux-gnu",
                linker: "aarch64-linux-gnu-gcc",
                package: "gcc-aarch64-linux-gnu",
            },
        }
    }

    #[test]
    fn the_linux_binaries_are_linked_by_zig_against_the_oldest_glibc() {
        for folder in ["linux64", "aarch64-linux"] {
            assert_eq!(
                platform(folder).unwrap().linker,
                Linker::Zig { glibc: "2.17" }
            );
        }
        assert!(matches!(platform("win64").unwrap().linker, Linker::Gcc(_)));
        assert!(ZIG_REQUIREMENTS.lines().any(|l| l.starts_with("ziglang==")));
        assert!(
            ZIG_REQUIREMENTS
                .lines()
                .any(|l| l.starts_with("cargo-zigbuild=="))
        );
    }

    fn installs(machine: &FakeMachine) -> Vec<&str> {
        machine
            .commands
            .iter()
            .filter_map(|c| c.strip_prefix("apt-get install -y -qq "))
            .collect()
    }

    #[test]
    fn each_missing_linker_gets_its_own_package() {
        // Only the aarch64 linker missing: the aarch64 package, not mingw.
        let mut machine = FakeMachine::new(&["apt-get", "x86_64-w64-mingw32-gcc"]);
        ensure_cross_toolchain(&mut machine, &toolchain("aarch64-linux")).unwrap();
        ensure_cross_toolchain(&mut machine, &toolchain("win64")).unwrap();
        assert_eq!(installs(&machine), ["gcc-aarch64-linux-gnu"]);

        // Only mingw missing.
        let mut machine = FakeMachine::new(&["apt-get", "aarch64-linux-gnu-gcc"]);
        ensure_cross_toolchain(&mut machine, &toolchain("win64")).unwrap();
        ensure_cross_toolchain(&mut machine, &toolchain("aarch64-linux")).unwrap();
        assert_eq!(installs(&machine), ["gcc-mingw-w64-x86-64"]);

        // Both missing (a fresh machine): one package each, and the targets.
        let mut machine = FakeMachine::new(&["apt-get"]);
        ensure_cross_toolchain(&mut machine, &toolchain("win64")).unwrap();
        ensure_cross_toolchain(&mut machine, &toolchain("aarch64-linux")).unwrap();
        assert_eq!(
            installs(&machine),
            ["gcc-mingw-w64-x86-64", "gcc-aarch64-linux-gnu"]
        );
        assert!(
            machine
                .targets
                .iter()
                .any(|t| t == "aarch64-unknown-linux-gnu")
        );
    }

    #[test]
    fn an_install_that_does_not_provide_the_linker_is_an_error() {
        let mut machine = FakeMachine::new(&["apt-get"]);
        machine.apt_provides = false;
        let err = ensure_cross_toolchain(&mut machine, &toolchain("aarch64-linux")).unwrap_err();
        assert!(
            err.contains("aarch64-linux-gnu-gcc is still not found"),
            "{err}"
        );
    }

    #[test]
    fn without_root_the_message_names_the_right_package() {
        let mut machine = FakeMachine::new(&["apt-get"]);
        machine.root = false;
        let err = ensure_cross_toolchain(&mut machine, &toolchain("aarch64-linux")).unwrap_err();
        assert!(
            err.contains("sudo apt-get install gcc-aarch64-linux-gnu"),
            "{err}"
        );
        assert!(!err.contains("mingw"), "{err}");
        assert!(
            !machine.commands.iter().any(|c| c.starts_with("apt-get")),
            "apt-get is not run without root"
        );
    }
}
