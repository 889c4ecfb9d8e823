//! Code generation and packaging of `TransfemoralKnee.fmu`: every generated
//! file comes from the variable table of `transfemoral_knee::variables`.

// Not in test builds, which see the dev-dependencies too.
#![cfg_attr(not(test), warn(unused_crate_dependencies))]
#![deny(unsafe_code)]

// clap is the binary's (src/main.rs): the lint counts the package's
// dependencies against the library alone.
use clap as _;

pub mod cargo;
pub mod controller;
pub mod documentation;
pub mod free_leg;
pub mod header;
pub mod importer;
pub mod knee;
pub mod leg;
pub mod loop_ssp;
pub mod model_description;
pub mod model_description3;
pub mod package;
pub mod playback;
pub mod registry;
pub mod ssp;
pub mod toolchain;
pub mod trial_loop;

use std::path::{Path, PathBuf};

/// The repository root (the FMU crate).
pub fn repository_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("build-fmu lives in the repository")
        .to_path_buf()
}

/// The generated files committed under `modelDescription/`: (path relative
/// to the repository, contents).
pub fn generated_files(root: &Path) -> anyhow::Result<Vec<(PathBuf, String)>> {
    let mut files = Vec::new();
    for fmu in &registry::FMUS {
        let [fmi2, fmi3] = fmu.description_paths();
        files.push((PathBuf::from(fmi2), (fmu.fmi2_description)()?));
        files.push((PathBuf::from(fmi3), (fmu.fmi3_description)()?));
    }
    files.extend([
        (
            PathBuf::from("modelDescription/TransfemoralKnee.h"),
            header::header(root)?,
        ),
        (
            PathBuf::from("modelDescription/fmi3/TransfemoralKnee.h"),
            header::header3(root)?,
        ),
        (
            PathBuf::from("modelDescription/documentation/index.html"),
            documentation::index_html(),
        ),
        (
            PathBuf::from("modelDescription/GaitPlayback/resources/trial.csv"),
            playback::default_record()?,
        ),
        // The system models stay SSP 1.0 over FMI 2.0.
        (
            PathBuf::from("modelDescription/ssp/SystemStructure.ssd"),
            ssp::ssd(),
        ),
    ]);
    let record = transfemoral_knee::study::Study::winter(transfemoral_knee::Params::default())?;
    let first = record.kinematics.inputs(0.0, 0.0, 0.0, None)[0];
    let passive_beta2 = loop_ssp::passive_beta2()?;
    for variant in loop_ssp::Variant::ALL {
        files.push((
            PathBuf::from(format!("modelDescription/ssp-loop/{}", variant.ssd_file())),
            loop_ssp::ssd(variant),
        ));
        for set in loop_ssp::parameter_sets(variant, first.theta2, first.omega2, passive_beta2) {
            files.push((
                PathBuf::from(format!("modelDescription/ssp-loop/resources/{}", set.file)),
                loop_ssp::ssv(&set),
            ));
        }
    }
    for set in ssp::parameter_sets(root)? {
        files.push((
            PathBuf::from(format!("modelDescription/ssp/resources/{}.ssv", set.name)),
            ssp::ssv(&set),
        ));
    }
    Ok(files)
}
