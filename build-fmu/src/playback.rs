//! GaitPlayback's part of its generated files: the default record (Winter's
//! kinematics as `knee inputs` writes them), and what its
//! modelDescription.xml states beside its table and capabilities (the
//! record's times as the default experiment; outputs of time alone).

use crate::model_description::{DEFAULT_TOLERANCE, ModelSpecifics, Unknown, fmt_real};
use transfemoral_knee::playback::Record;
use transfemoral_knee::playback::fmu::GaitPlayback;
use transfemoral_knee::playback::variables::{self, MODEL_IDENTIFIER, SIGNALS};

/// Winter's kinematics CSV (the default record in resources/trial.csv).
pub fn default_record() -> anyhow::Result<String> {
    let study = transfemoral_knee::study::Study::winter(transfemoral_knee::Params::default())?;
    let mut bytes = Vec::new();
    study.kinematics.write_csv(&mut bytes)?;
    Ok(String::from_utf8(bytes)?)
}

/// GaitPlayback's modelDescription.xml for the record `csv`.
pub fn model_description(csv: &str) -> anyhow::Result<String> {
    Ok(crate::model_description::model_description::<GaitPlayback>(
        MODEL_IDENTIFIER,
        &specifics(csv)?,
    ))
}

/// GaitPlayback's FMI 3.0 modelDescription.xml for the record `csv`: the
/// same variables and structure.
pub fn model_description3(csv: &str) -> anyhow::Result<String> {
    Ok(
        crate::model_description3::model_description3::<GaitPlayback>(
            MODEL_IDENTIFIER,
            &specifics(csv)?,
        ),
    )
}

fn specifics(csv: &str) -> anyhow::Result<ModelSpecifics> {
    // Read as the FMU reads its embedded record, named as it is there.
    let path = std::path::Path::new("resources").join(variables::RECORD_FILE);
    let record = Record::parse(&path, csv).map_err(anyhow::Error::msg)?;

    let step = record.time[1] - record.time[0];
    // The outputs depend on time only.
    let time_only = |vr: usize| Unknown {
        value_reference: vr as u32,
        dependencies: Vec::new(),
        kinds: None,
    };
    let specifics = ModelSpecifics {
        description: "A recorded gait trial (resources/trial.csv, or the CSV the record parameter names) played as the TransfemoralKnee inputs of the same names: thigh and shank angles, their rates and accelerations, hip accelerations, ground reaction force and its point",
        default_experiment: vec![
            ("startTime", fmt_real(record.start())),
            ("stopTime", fmt_real(record.end())),
            ("stepSize", fmt_real(step)),
            ("tolerance", fmt_real(DEFAULT_TOLERANCE)),
        ],
        outputs: (0..SIGNALS.len()).map(time_only).collect(),
        derivatives: Vec::new(),
        initial_unknowns: (0..SIGNALS.len()).map(time_only).collect(),
    };
    Ok(specifics)
}
