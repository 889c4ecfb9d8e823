//! What the fuzz targets share: an instance of any model as an importer
//! gets it (fmi2Instantiate's or fmi3Instantiate*'s checks, a resources
//! folder with a small record for GaitPlayback), and a model's Real
//! variables.

use std::path::PathBuf;
use std::sync::OnceLock;
use transfemoral_knee::fmi::instance::{FmiVersion, Instance, Instantiation, InterfaceType};
use transfemoral_knee::fmi::model::Model;

/// A resources folder with a GaitPlayback record, made once per process.
fn resources() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("knee-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a temporary folder");
        std::fs::write(
            dir.join("trial.csv"),
            "time,theta1,omega1,F2\n0,0.1,0.5,0\n0.5,0.3,0.2,400\n1,0.2,-0.4,0\n",
        )
        .expect("the record");
        dir
    })
}

/// An instance of `M` as `version` instantiates it for `interface`, or
/// None where the model has no such interface.
pub fn instance_of<M: Model>(version: FmiVersion, interface: InterfaceType) -> Option<Instance<M>> {
    let dir = resources();
    let location = match version {
        FmiVersion::Fmi2 => format!("file://{}/", dir.display()),
        FmiVersion::Fmi3 => format!("{}/", dir.display()),
    };
    let args = Instantiation {
        version,
        name: Some("fuzz"),
        fmu_type: interface as i32,
        guid: Some(M::guid()),
        resource_location: Some(&location),
        logging_on: false,
        early_return_allowed: false,
        event_mode_used: false,
    };
    Instance::instantiate(&args, Box::new(|_, _: &str, _: &str| {}))
}

/// The value references of `M`'s Real variables.
pub fn real_references<M: Model>() -> Vec<u32> {
    (0u32..)
        .map_while(|vr| M::VARIABLES.get(vr).map(|v| (vr, v)))
        .filter(|(_, v)| v.real().is_some())
        .map(|(vr, _)| vr)
        .collect()
}
