//! GaitPlayback's generated files: modelDescription.xml from its variable
//! table (`transfemoral_knee::playback::variables`) and the default record,
//! Winter's kinematics as `knee inputs` writes them.

use crate::model_description::{UNITS, W, close, empty, fmt_real, open, s, unit_element};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};
use transfemoral_knee::fmi::instance::LOG_CATEGORIES;
use transfemoral_knee::fmi::model::Model;
use transfemoral_knee::playback::Record;
use transfemoral_knee::playback::fmu::GaitPlayback;
use transfemoral_knee::playback::variables::{
    self, INTERPOLATION_CODES, INTERPOLATION_START, INTERPOLATION_VR, MODEL_IDENTIFIER, SIGNALS,
};

/// Winter's kinematics CSV (the default record in resources/trial.csv).
pub fn default_record() -> anyhow::Result<String> {
    let study = transfemoral_knee::study::Study::winter(transfemoral_knee::Params::default())?;
    let mut bytes = Vec::new();
    study.kinematics.write_csv(&mut bytes)?;
    Ok(String::from_utf8(bytes)?)
}

/// GaitPlayback's modelDescription.xml for the record `csv`.
pub fn model_description(csv: &str) -> anyhow::Result<String> {
    let dir = std::env::temp_dir().join(format!("gait-playback-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join(variables::RECORD_FILE);
    std::fs::write(&path, csv)?;
    let record = Record::read(&path).map_err(anyhow::Error::msg);
    std::fs::remove_dir_all(&dir)?;
    let record = record?;

    let mut w: W = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("writing to memory");
    open(
        &mut w,
        "fmiModelDescription",
        &[
            ("fmiVersion", s("2.0")),
            ("modelName", s(MODEL_IDENTIFIER)),
            ("guid", s(variables::guid())),
            (
                "description",
                s(
                    "A recorded gait trial (resources/trial.csv) played as the TransfemoralKnee inputs of the same names: thigh and shank angles, their rates and accelerations, hip accelerations, ground reaction force and its point",
                ),
            ),
            ("version", s(env!("CARGO_PKG_VERSION"))),
            (
                "generationTool",
                format!("build-fmu {}", env!("CARGO_PKG_VERSION")),
            ),
            ("license", s("MIT OR Apache-2.0")),
            ("variableNamingConvention", s("flat")),
            ("numberOfEventIndicators", s("0")),
        ],
    );
    let c = GaitPlayback::CAPABILITIES;
    let flag = |b: bool| s(if b { "true" } else { "false" });
    empty(
        &mut w,
        "CoSimulation",
        &[
            ("modelIdentifier", s(MODEL_IDENTIFIER)),
            (
                "canNotUseMemoryManagementFunctions",
                flag(c.can_not_use_memory_management_functions),
            ),
            ("canGetAndSetFMUstate", flag(c.can_get_and_set_fmu_state)),
            ("canSerializeFMUstate", flag(c.can_serialize_fmu_state)),
            (
                "providesDirectionalDerivative",
                flag(c.provides_directional_derivative),
            ),
            (
                "canHandleVariableCommunicationStepSize",
                flag(c.can_handle_variable_communication_step_size),
            ),
            ("canInterpolateInputs", flag(c.can_interpolate_inputs)),
            (
                "maxOutputDerivativeOrder",
                c.max_output_derivative_order.to_string(),
            ),
        ],
    );
    open(&mut w, "UnitDefinitions", &[]);
    for u in UNITS
        .iter()
        .filter(|u| SIGNALS.iter().any(|sig| sig.unit() == u.name))
    {
        unit_element(&mut w, u, "", true);
    }
    close(&mut w, "UnitDefinitions");
    open(&mut w, "LogCategories", &[]);
    for (name, description) in LOG_CATEGORIES {
        empty(
            &mut w,
            "Category",
            &[("name", s(name)), ("description", s(description))],
        );
    }
    close(&mut w, "LogCategories");
    let step = record.time[1] - record.time[0];
    empty(
        &mut w,
        "DefaultExperiment",
        &[
            ("startTime", fmt_real(record.start())),
            ("stopTime", fmt_real(record.end())),
            ("stepSize", fmt_real(step)),
            (
                "tolerance",
                fmt_real(crate::model_description::DEFAULT_TOLERANCE),
            ),
        ],
    );
    open(&mut w, "ModelVariables", &[]);
    for (vr, sig) in SIGNALS.iter().enumerate() {
        open(
            &mut w,
            "ScalarVariable",
            &[
                ("name", s(sig.name)),
                ("valueReference", vr.to_string()),
                ("description", sig.description()),
                ("causality", s("output")),
                ("variability", s("continuous")),
            ],
        );
        let mut a = vec![("unit", s(sig.unit()))];
        if let Some(d) = sig.display_unit() {
            a.push(("displayUnit", s(d)));
        }
        empty(&mut w, "Real", &a);
        close(&mut w, "ScalarVariable");
    }
    open(
        &mut w,
        "ScalarVariable",
        &[
            ("name", s("interpolation")),
            ("valueReference", INTERPOLATION_VR.to_string()),
            ("description", variables::interpolation_description()),
            ("causality", s("parameter")),
            ("variability", s("fixed")),
            ("initial", s("exact")),
        ],
    );
    empty(
        &mut w,
        "Integer",
        &[
            ("start", INTERPOLATION_START.to_string()),
            ("min", s("1")),
            ("max", INTERPOLATION_CODES.len().to_string()),
        ],
    );
    close(&mut w, "ScalarVariable");
    close(&mut w, "ModelVariables");
    // The outputs depend on time only.
    open(&mut w, "ModelStructure", &[]);
    for section in ["Outputs", "InitialUnknowns"] {
        open(&mut w, section, &[]);
        for vr in 0..SIGNALS.len() {
            empty(
                &mut w,
                "Unknown",
                &[("index", (vr + 1).to_string()), ("dependencies", s(""))],
            );
        }
        close(&mut w, section);
    }
    close(&mut w, "ModelStructure");
    close(&mut w, "fmiModelDescription");
    let mut text = String::from_utf8(w.into_inner()).expect("UTF-8");
    text.push('\n');
    Ok(text)
}
