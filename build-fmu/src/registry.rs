//! The one list of FMUs: everything build-fmu does with a model (its
//! library crate, its descriptions in both versions, the files it packages,
//! what the build says of it) is read from its row here. A new FMU is a
//! row, its model crate and its FMU crate (ARCHITECTURE.md counts them).

use crate::model_description::{
    DEFAULT_TOLERANCE, ModelSpecifics, Unknown, fmt_real, model_description,
};
use crate::model_description3::model_description3;
use crate::toolchain::FmuCrate;
use crate::{controller, free_leg, knee, leg, playback};
use example_gain::ExampleGain;
use transfemoral_knee::playback::variables::RECORD_FILE;

/// A generated text: a description, or why it cannot be written.
pub type Generate = fn() -> anyhow::Result<String>;

/// One FMU.
pub struct Fmu {
    /// Its library crate in `fmu/` and its model identifier.
    pub library: FmuCrate,
    /// Its folder under `modelDescription/` and `modelDescription/fmi3/`,
    /// where its generated descriptions are committed ("" for the knee).
    pub folder: &'static str,
    pub fmi2_description: Generate,
    pub fmi3_description: Generate,
    /// Committed files it carries beside its description: (path in the
    /// FMU, path in the repository).
    pub files: fn() -> Vec<(String, String)>,
    /// Shipped (every platform, `target/fmu/`), or an example built for
    /// this machine only (`target/fmu/examples/`).
    pub shipped: bool,
    /// What the build says it is, per version.
    pub fmi2_summary: &'static str,
    pub fmi3_summary: &'static str,
}

impl Fmu {
    pub fn model_identifier(&self) -> &'static str {
        self.library.model_identifier
    }

    /// Its committed FMI 2.0 and FMI 3.0 descriptions' paths.
    pub fn description_paths(&self) -> [String; 2] {
        [
            format!("modelDescription/{}modelDescription.xml", self.folder),
            format!("modelDescription/fmi3/{}modelDescription.xml", self.folder),
        ]
    }
}

/// The FMUs, the knee first: the system models package it.
pub const FMUS: [Fmu; 6] = [
    Fmu {
        library: FmuCrate {
            package: "transfemoral-knee-fmu",
            lib: "transfemoral_knee_fmu",
            model_identifier: transfemoral_knee::variables::MODEL_IDENTIFIER,
        },
        folder: "",
        fmi2_description: || Ok(knee::model_description()),
        fmi3_description: || Ok(knee::model_description3()),
        files: || {
            vec![(
                "documentation/index.html".into(),
                "modelDescription/documentation/index.html".into(),
            )]
        },
        shipped: true,
        fmi2_summary: "FMI 2.0 ME + CS",
        fmi3_summary: "FMI 3.0 ME + CS",
    },
    Fmu {
        library: FmuCrate {
            package: "gait-playback-fmu",
            lib: "gait_playback_fmu",
            model_identifier: transfemoral_knee::playback::variables::MODEL_IDENTIFIER,
        },
        folder: "GaitPlayback/",
        fmi2_description: || playback::model_description(&playback::default_record()?),
        fmi3_description: || playback::model_description3(&playback::default_record()?),
        files: || {
            vec![(
                format!("resources/{RECORD_FILE}"),
                format!("modelDescription/GaitPlayback/resources/{RECORD_FILE}"),
            )]
        },
        shipped: true,
        fmi2_summary: "FMI 2.0 CS; record: Winter's, in resources/",
        fmi3_summary: "FMI 3.0 CS",
    },
    Fmu {
        library: FmuCrate {
            package: "knee-controller-fmu",
            lib: "knee_controller_fmu",
            model_identifier: transfemoral_knee::controller_fmu::variables::MODEL_IDENTIFIER,
        },
        folder: "KneeController/",
        fmi2_description: || Ok(controller::model_description()),
        fmi3_description: || Ok(controller::model_description3()),
        files: Vec::new,
        shipped: true,
        fmi2_summary: "FMI 2.0 CS, a finite-state impedance controller",
        fmi3_summary: "FMI 3.0 CS",
    },
    Fmu {
        library: FmuCrate {
            package: "transfemoral-leg-fmu",
            lib: "transfemoral_leg_fmu",
            model_identifier: transfemoral_knee::leg_fmu::variables::MODEL_IDENTIFIER,
        },
        folder: "TransfemoralLeg/",
        fmi2_description: || Ok(leg::model_description()),
        fmi3_description: || Ok(leg::model_description3()),
        files: Vec::new,
        shipped: true,
        fmi2_summary: "FMI 2.0 ME + CS, 2 continuous states, 2 event indicators",
        fmi3_summary: "FMI 3.0 ME + CS, 2 continuous states, 2 event indicators",
    },
    Fmu {
        library: FmuCrate {
            package: "transfemoral-free-leg-fmu",
            lib: "transfemoral_free_leg_fmu",
            model_identifier: transfemoral_knee::free_leg_fmu::variables::MODEL_IDENTIFIER,
        },
        folder: "TransfemoralFreeLeg/",
        fmi2_description: || Ok(free_leg::model_description()),
        fmi3_description: || Ok(free_leg::model_description3()),
        files: Vec::new,
        shipped: true,
        fmi2_summary: "FMI 2.0 ME + CS, both segments free: 4 continuous states, 2 event indicators",
        fmi3_summary: "FMI 3.0 ME + CS, 4 continuous states, 2 event indicators",
    },
    // The template a new FMU copies (crates/example-gain, fmu/example-gain).
    Fmu {
        library: FmuCrate {
            package: "example-gain-fmu",
            lib: "example_gain_fmu",
            model_identifier: example_gain::MODEL_IDENTIFIER,
        },
        folder: "examples/ExampleGain/",
        fmi2_description: || {
            Ok(model_description::<ExampleGain>(
                example_gain::MODEL_IDENTIFIER,
                &example_gain_structure(),
            ))
        },
        fmi3_description: || {
            Ok(model_description3::<ExampleGain>(
                example_gain::MODEL_IDENTIFIER,
                &example_gain_structure(),
            ))
        },
        files: Vec::new,
        shipped: false,
        fmi2_summary: "FMI 2.0 ME + CS, the template model",
        fmi3_summary: "FMI 3.0 ME + CS, the template model",
    },
];

/// ExampleGain's ModelStructure: y depends on u, and initially on k too.
fn example_gain_structure() -> ModelSpecifics {
    use example_gain::vr;
    ModelSpecifics {
        description: "The template of an FMU over the project's FMI layer: y = k u",
        default_experiment: vec![
            ("startTime", "0".into()),
            ("stopTime", fmt_real(1.0)),
            ("stepSize", fmt_real(1e-2)),
            ("tolerance", fmt_real(DEFAULT_TOLERANCE)),
        ],
        outputs: vec![Unknown::new(vr::Y, vec![vr::U])],
        derivatives: Vec::new(),
        initial_unknowns: vec![Unknown::new(vr::Y, vec![vr::U, vr::K])],
    }
}

/// The row of a model identifier.
pub fn fmu(model_identifier: &str) -> &'static Fmu {
    FMUS.iter()
        .find(|f| f.model_identifier() == model_identifier)
        .unwrap_or_else(|| panic!("{model_identifier} is not in the registry"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_row_per_model_identifier_package_and_folder() {
        for (i, a) in FMUS.iter().enumerate() {
            for b in &FMUS[i + 1..] {
                assert_ne!(a.model_identifier(), b.model_identifier());
                assert_ne!(a.library.package, b.library.package);
                assert_ne!(a.folder, b.folder);
            }
            assert_eq!(a.library.lib, a.library.package.replace('-', "_"));
        }
    }
}
