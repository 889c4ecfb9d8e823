//! A C3D file's bytes: the reader refuses or reads, never panics, hangs or
//! allocates without bound (the header's counts are checked against the
//! file's length before anything is allocated).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use transfemoral_knee::c3d::C3dFile;

fuzz_target!(|data: &[u8]| {
    if let Ok(file) = C3dFile::parse(Path::new("fuzz.c3d"), data) {
        // What knee analyze asks of a file it read.
        let _ = file.point_metres();
        let _ = file.body_mass();
        let _ = file.gaps.iter().map(|g| g.total()).sum::<usize>();
        if !file.points.is_empty() {
            let _ = file.frame_time(0);
        }
    }
});
