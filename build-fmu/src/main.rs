//! `build-fmu`: regenerates modelDescription/, builds the release shared
//! library, packages `target/fmu/TransfemoralKnee.fmu`, then loads the
//! packaged binary and runs it on Winter's gait data.

use anyhow::{Context, Result, bail};
use build_fmu::cargo;
use build_fmu::importer::FmuLibrary;
use build_fmu::package::{Entry, extract, write_fmu};
use build_fmu::registry::{FMUS, Fmu};
use build_fmu::toolchain::{self, FmuCrate, Host, Platform, ReadyLinker};
use build_fmu::{generated_files, repository_root};
use clap::Parser;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use transfemoral_knee::analysis::nrmse;
use transfemoral_knee::controller_fmu::variables::MODEL_IDENTIFIER as CONTROLLER;
use transfemoral_knee::leg_fmu::variables::MODEL_IDENTIFIER as LEG;
use transfemoral_knee::model::{Inputs, Params};
use transfemoral_knee::playback::variables::MODEL_IDENTIFIER as PLAYBACK;
use transfemoral_knee::study::{Study, TABLE2, Window};
use transfemoral_knee::variables::{self, MODEL_IDENTIFIER};

#[derive(Parser)]
#[command(about = "Build and package TransfemoralKnee.fmu, then run it on Winter's gait data")]
struct Args {
    /// Only check that the committed files in modelDescription/ are up to date.
    #[arg(long)]
    check: bool,
    /// Only write the generated files of modelDescription/ (no build).
    #[arg(long, conflicts_with = "check")]
    generate: bool,
    /// Skip the demo run of the packaged FMU.
    #[arg(long)]
    no_demo: bool,
    /// Where to write the .fmu (default: target/fmu/TransfemoralKnee.fmu).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Platforms to build, comma-separated: linux64 (this machine), win64
    /// (mingw-w64), aarch64-linux (the FMI 3 folder name; FMI 2 has none)
    /// and darwin64 (macOS, x86_64 and arm64: FMI 2.0's universal binary,
    /// FMI 3.0's x86_64-darwin and aarch64-darwin), the cross toolchains
    /// installed here when missing and possible.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "linux64,win64,aarch64-linux,darwin64"
    )]
    platforms: Vec<String>,
}

/// Builds the shared library of the FMU crate `fmu` for a platform;
/// returns its bytes (a universal binary of its slices where it has them).
fn build_platform(
    root: &Path,
    platform: &Platform,
    fmu: &FmuCrate,
    linker: &ReadyLinker,
) -> Result<Vec<u8>> {
    let mut libraries = Vec::new();
    for target in platform.targets() {
        let status = cargo::library_command(root, target, fmu, linker)
            .status()
            .context("cannot run cargo")?;
        if !status.success() {
            bail!(
                "cargo build of the {} library of {} ({target}) failed",
                platform.folder,
                fmu.package
            );
        }
        let library = cargo::library_path(root, platform, target, fmu);
        libraries.push(
            std::fs::read(&library)
                .with_context(|| format!("cannot read {}", library.display()))?,
        );
    }
    if platform.slices.is_empty() {
        return Ok(libraries.remove(0));
    }
    toolchain::universal_binary(libraries).map_err(|e| anyhow::anyhow!("{}: {e}", platform.folder))
}

/// An error is its message and causes, exit code 1: without the backtrace
/// anyhow's report adds under `RUST_BACKTRACE`.
fn main() -> std::process::ExitCode {
    match build(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("Error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn build(args: Args) -> Result<()> {
    let root = repository_root();
    let stale = update_generated_files(&root, !args.check)?;
    if args.check {
        if !stale.is_empty() {
            bail!("stale generated files (run `cargo run --release -p build-fmu`): {stale:?}");
        }
        println!("generated files are up to date");
        return Ok(());
    }
    if args.generate {
        return Ok(());
    }
    let fmu = args.output.unwrap_or_else(|| {
        cargo::target_dir(&root)
            .join("fmu")
            .join(format!("{MODEL_IDENTIFIER}.fmu"))
    });
    let folder = fmu.parent().expect("a file in a folder");
    let shipped: Vec<&Fmu> = FMUS.iter().filter(|f| f.shipped).collect();
    let (built, packaged) = package_units(&root, &shipped, &args.platforms, folder)?;
    package_ssp(&root, &fmu, &packaged[PLAYBACK])?;
    package_loop_ssp(
        &root,
        &packaged[PLAYBACK],
        &packaged[LEG],
        &packaged[CONTROLLER],
    )?;
    if built.contains(&"linux64") {
        let examples: Vec<&Fmu> = FMUS.iter().filter(|f| !f.shipped).collect();
        package_units(
            &root,
            &examples,
            &["linux64".into()],
            &folder.join("examples"),
        )?;
    }
    println!("GUID      {}", variables::guid());
    if !args.no_demo && built.contains(&"linux64") {
        demo(&fmu)?;
    }
    Ok(())
}

/// Builds the libraries of `fmus` for `platforms` and packages each FMU in
/// both versions: `folder/<model>.fmu` and `folder/fmi3/<model>.fmu` (the
/// FMI 2.0 entries, its description first, with the FMI 3.0 description
/// from `modelDescription/fmi3/<its folder>`). Returns the platforms built
/// and each FMI 2.0 FMU's path by model identifier.
fn package_units(
    root: &Path,
    fmus: &[&Fmu],
    platforms: &[String],
    folder: &Path,
) -> Result<(Vec<&'static str>, BTreeMap<&'static str, PathBuf>)> {
    let mut entries = fmus
        .iter()
        .map(|f| fmi2_entries(root, f))
        .collect::<Result<Vec<_>>>()?;
    let built = build_binaries(root, platforms, fmus, &mut entries)?;
    let binaries2 = built.iter().map(|p| p.folder).collect::<Vec<_>>();
    let binaries3 = built
        .iter()
        .flat_map(|p| p.fmi3_folders())
        .collect::<Vec<_>>();
    let mut packaged = BTreeMap::new();
    for (f, entries) in fmus.iter().zip(&entries) {
        let path = folder.join(format!("{}.fmu", f.model_identifier()));
        write_unit(&path, entries, f.fmi2_summary, &binaries2.join(", "))?;
        packaged.insert(f.model_identifier(), path);
    }
    for (f, entries) in fmus.iter().zip(&entries) {
        let path = folder
            .join("fmi3")
            .join(format!("{}.fmu", f.model_identifier()));
        let description = read(root, &f.description_paths()[1])?;
        write_unit(
            &path,
            &fmi3_entries(description, entries)?,
            f.fmi3_summary,
            &binaries3.join(", "),
        )?;
    }
    Ok((binaries2, packaged))
}

/// A model's FMI 2.0 entries before its binaries: its committed
/// description, then the files its row names.
fn fmi2_entries(root: &Path, fmu: &Fmu) -> Result<Vec<Entry>> {
    let mut entries = vec![Entry {
        path: "modelDescription.xml".into(),
        contents: read(root, &fmu.description_paths()[0])?,
        executable: false,
    }];
    for (path, source) in (fmu.files)() {
        entries.push(Entry {
            path,
            contents: read(root, &source)?,
            executable: false,
        });
    }
    Ok(entries)
}

/// A file of the repository.
fn read(root: &Path, path: &str) -> Result<Vec<u8>> {
    std::fs::read(root.join(path)).with_context(|| format!("cannot read {path}"))
}

/// Writes the FMU at `path` and says what it is and where its binaries are.
fn write_unit(path: &Path, entries: &[Entry], what: &str, binaries: &str) -> Result<()> {
    write_fmu(path, entries)?;
    let kb = std::fs::metadata(path)?.len() / 1024;
    println!(
        "built     {} ({kb} kB; {what}; binaries: {binaries})",
        path.display()
    );
    Ok(())
}

/// The entries of the FMI 3.0 FMU of a model packaged for FMI 2.0 in
/// `fmi2_entries` (its description first): the same binaries, which export
/// both versions' functions, under FMI 3.0's folder names, and the same
/// resources and documentation, beside the FMI 3.0 description.
fn fmi3_entries(description: Vec<u8>, fmi2_entries: &[Entry]) -> Result<Vec<Entry>> {
    let mut entries = vec![Entry {
        path: "modelDescription.xml".into(),
        contents: description,
        executable: false,
    }];
    for e in &fmi2_entries[1..] {
        let Some((platform, file)) = e
            .path
            .strip_prefix("binaries/")
            .map(|rest| rest.split_once('/').expect("binaries/<platform>/<file>"))
        else {
            entries.push(Entry {
                path: e.path.clone(),
                contents: e.contents.clone(),
                executable: e.executable,
            });
            continue;
        };
        // FMI 3.0 has a folder per macOS architecture where FMI 2.0 has
        // one universal binary.
        let platform = toolchain::platform(platform).expect("a platform folder the build wrote");
        for (folder, contents) in
            toolchain::fmi3_binaries(platform, &e.contents).map_err(anyhow::Error::msg)?
        {
            entries.push(Entry {
                path: format!("binaries/{folder}/{file}"),
                contents,
                executable: e.executable,
            });
        }
    }
    Ok(entries)
}

/// Writes the generated files that differ from the committed ones (when
/// `write`); returns their paths.
fn update_generated_files(root: &Path, write: bool) -> Result<Vec<PathBuf>> {
    let mut stale = Vec::new();
    for (path, contents) in generated_files(root)? {
        let full = root.join(&path);
        let current = std::fs::read_to_string(&full).unwrap_or_default();
        if current != contents {
            if write {
                std::fs::create_dir_all(full.parent().expect("a file in a folder"))?;
                std::fs::write(&full, &contents)?;
                println!("updated   {}", path.display());
            }
            stale.push(path);
        }
    }
    Ok(stale)
}

/// Builds every FMU's library for each platform whose toolchain is here or
/// can be installed, into its entries; returns the platforms built.
fn build_binaries(
    root: &Path,
    platforms: &[String],
    fmus: &[&Fmu],
    entries: &mut [Vec<Entry>],
) -> Result<Vec<&'static Platform>> {
    let mut built = Vec::new();
    for name in platforms {
        let Some(platform) = toolchain::platform(name) else {
            bail!(
                "unknown platform {name:?}: the platforms are linux64, win64, aarch64-linux and darwin64"
            );
        };
        let linker = match toolchain::ensure_platform_toolchain(
            &mut Host,
            platform,
            &cargo::target_dir(root),
        ) {
            Ok(linker) => linker,
            Err(why) => {
                println!(
                    "warning: {} not built: {why}; the FMU carries the other platforms only",
                    platform.folder
                );
                continue;
            }
        };
        for (fmu, entries) in fmus.iter().zip(entries.iter_mut()) {
            entries.push(Entry {
                path: format!(
                    "binaries/{}/{}",
                    platform.folder,
                    platform.packaged(fmu.model_identifier())
                ),
                contents: build_platform(root, platform, &fmu.library, &linker)?,
                executable: true,
            });
        }
        built.push(platform);
    }
    if built.is_empty() {
        bail!("no platform was built");
    }
    Ok(built)
}

/// The system model: both FMUs, the structure, the parameter sets.
fn package_ssp(root: &Path, fmu: &Path, playback: &Path) -> Result<()> {
    let read = |p: &str| std::fs::read(root.join(p)).with_context(|| format!("cannot read {p}"));
    let ssp = fmu.with_extension("ssp");
    let mut ssp_entries = vec![Entry {
        path: "SystemStructure.ssd".into(),
        contents: read("modelDescription/ssp/SystemStructure.ssd")?,
        executable: false,
    }];
    for (name, file) in [
        ("TransfemoralKnee.fmu", fmu),
        ("GaitPlayback.fmu", playback),
    ] {
        ssp_entries.push(Entry {
            path: format!("resources/{name}"),
            contents: std::fs::read(file)?,
            executable: false,
        });
    }
    for set in build_fmu::ssp::parameter_sets(root)? {
        let path = format!("resources/{}.ssv", set.name);
        ssp_entries.push(Entry {
            contents: read(&format!("modelDescription/ssp/{path}"))?,
            path,
            executable: false,
        });
    }
    write_fmu(&ssp, &ssp_entries)?;
    println!(
        "built     {} (SSP 1.0: GaitPlayback -> TransfemoralKnee, {} parameter sets)",
        ssp.display(),
        ssp_entries.len() - 3
    );
    Ok(())
}

/// The closed loop: the playback, the plant and the controller, the
/// plant's and the controller's parameter sets. `TransfemoralLegLoop.ssp`
/// holds both systems (the passive knee as a variant SSD beside the
/// default); `TransfemoralLegLoopPassive.ssp` holds the passive knee as its
/// default system, for masters that run only an archive's
/// SystemStructure.ssd (Ecos, OMSimulator, FMPy).
fn package_loop_ssp(root: &Path, playback: &Path, leg: &Path, controller: &Path) -> Result<()> {
    use build_fmu::loop_ssp::Variant;
    let read = |p: &str| std::fs::read(root.join(p)).with_context(|| format!("cannot read {p}"));
    let fmus = |entries: &mut Vec<Entry>| -> Result<()> {
        for (name, fmu) in [
            ("GaitPlayback", playback),
            ("TransfemoralLeg", leg),
            ("KneeController", controller),
        ] {
            entries.push(Entry {
                path: format!("resources/{name}.fmu"),
                contents: std::fs::read(fmu)?,
                executable: false,
            });
        }
        Ok(())
    };
    let sets = |entries: &mut Vec<Entry>, variants: &[Variant]| -> Result<()> {
        for file in variants.iter().flat_map(|v| v.set_files()) {
            entries.push(Entry {
                path: format!("resources/{file}"),
                contents: read(&format!("modelDescription/ssp-loop/resources/{file}"))?,
                executable: false,
            });
        }
        Ok(())
    };
    let ssd = |variant: Variant| read(&format!("modelDescription/ssp-loop/{}", variant.ssd_file()));

    let both = playback.with_file_name("TransfemoralLegLoop.ssp");
    let mut entries = vec![];
    for variant in Variant::ALL {
        entries.push(Entry {
            path: variant.ssd_file().into(),
            contents: ssd(variant)?,
            executable: false,
        });
    }
    fmus(&mut entries)?;
    sets(&mut entries, &Variant::ALL)?;
    write_fmu(&both, &entries)?;
    println!(
        "built     {} (SSP 1.0: GaitPlayback -> TransfemoralLeg <-> KneeController; the passive knee as a variant)",
        both.display()
    );

    let passive = playback.with_file_name("TransfemoralLegLoopPassive.ssp");
    let mut entries = vec![Entry {
        path: "SystemStructure.ssd".into(),
        contents: ssd(Variant::Passive)?,
        executable: false,
    }];
    fmus(&mut entries)?;
    sets(&mut entries, &[Variant::Passive])?;
    write_fmu(&passive, &entries)?;
    println!(
        "built     {} (SSP 1.0: the same loop with the passive knee as its system)",
        passive.display()
    );
    Ok(())
}

/// Loads the packaged binary and runs the paper's cases on Winter's data.
fn demo(fmu: &Path) -> Result<()> {
    let dir = fmu.with_extension("extracted");
    if dir.exists() {
        std::fs::remove_dir_all(&dir)?;
    }
    extract(fmu, &dir)?;
    let loaded = FmuLibrary::load(
        &dir.join(format!("binaries/linux64/{MODEL_IDENTIFIER}.so")),
        variables::guid(),
    )?;
    let study = Study::winter(Params::default())?;
    let (markers, kinematics) = (&study.markers, &study.kinematics);
    let stride = study.range(Window::Stride)?;
    let input_vrs: Vec<u32> = (0..Inputs::COUNT)
        .map(variables::input_value_reference)
        .collect();
    let tau2 = variables::output_value_reference(1);
    let run = |beta2: f64, f1: f64, f2: f64| -> Result<Vec<f64>> {
        let samples: Vec<Vec<(u32, f64)>> = kinematics
            .inputs(beta2, f1, f2, None)
            .iter()
            .map(|x| input_vrs.iter().copied().zip(x.to_array()).collect())
            .collect();
        Ok(loaded
            .co_simulate(markers.dt, &samples, &[tau2])?
            .into_iter()
            .map(|r| r[0])
            .collect())
    };
    let base = run(0.3, 0.0, 0.0)?;
    let (lo, hi) = base
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    println!(
        "\nRan the packaged FMU (Co-Simulation) on Winter's record: {} samples, dt = {} s, stride frames {}-{}",
        kinematics.len(),
        markers.dt,
        stride.start() + 1,
        stride.end() + 1
    );
    println!("knee torque tau2 with beta2 = 0.3, no ground force: {lo:.2} to {hi:.2} N.m");
    let desired = run(0.0, 0.0, 0.0)?;
    println!(
        "\nNRMSE of tau2 against beta2 = F1 = F2 = 0 (paper's Table 2 cases, constant forces):"
    );
    println!(
        "{:>7} {:>7} {:>6} {:>14} {:>14} {:>12}",
        "F1 (N)", "F2 (N)", "beta2", "stride (%)", "record (%)", "paper (%)"
    );
    for (f1, f2, beta2, paper) in TABLE2 {
        let tau = run(beta2, f1, f2)?;
        let s = nrmse(&tau[stride.clone()], &desired[stride.clone()])?;
        let r = nrmse(&tau, &desired)?;
        println!("{f1:>7} {f2:>7} {beta2:>6} {s:>14.3} {r:>14.3} {paper:>12}");
    }
    println!(
        "\n(The paper's constant forces dominate the knee torque; see docs/model.md section 4.)"
    );
    Ok(())
}
