//! A C3D file's force plates in the lab frame, from the C3D format's
//! FORCE_PLATFORM group: the force on the subject, the centre of pressure
//! and the free moment, per analog sample.
//!
//! Conventions (C3D user guide, FORCE_PLATFORM):
//! - A plate's axes come from its CORNERS (four points in the lab, in POINT
//!   units, numbered from the plate's +x+y quadrant): x along corner 1 −
//!   corner 2, y along corner 1 − corner 4, z = x × y, which points into the
//!   plate; the surface centre is the mean of the corners.
//! - The channels give the ground reaction force and moment (those on the
//!   subject) in plate axes, so a standing subject's Fz is negative: type 2 six channels Fx, Fy, Fz, Mx, My, Mz about
//!   the transducer origin; type 4 the same through the 6 × 6 CAL_MATRIX;
//!   type 3 (Kistler) eight channels fx12, fx34, fy14, fy23, fz1, fz2, fz3,
//!   fz4 with the sensor offsets a, b and az0 in ORIGIN.
//! - ORIGIN of types 2 and 4 is the surface centre seen from the transducer
//!   origin, in plate axes: its z is ≤ 0 (the surface is above the origin,
//!   and z points down); files that store the vector the other way round
//!   (z > 0) are read with its sign turned.
//! - The moment about the surface centre gives the centre of pressure
//!   (−My/Fz, Mx/Fz, 0) and the free moment Tz = Mz − (x Fy − y Fx).
//!
//! Reported: the force on the subject in lab axes, N; the centre of pressure in lab axes and m, only
//! where the plate's vertical force is at least a threshold (NaN
//! elsewhere); the free moment on the subject about the plate's upward
//! normal, N·m.

use crate::c3d::{C3dError, C3dFile};
use crate::gait::ZeroLagLowpass;
use crate::vec3::{cross, sub, unit};

/// The force plate types read here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlateType {
    /// Six channels: force and moment about the transducer origin.
    Six,
    /// Eight channels of a Kistler plate (type 3).
    Kistler,
    /// Six channels through a 6 × 6 calibration matrix (type 4).
    Calibrated,
}

/// One plate's geometry and channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Plate {
    /// 1-based, as FORCE_PLATFORM numbers them.
    pub number: usize,
    pub kind: PlateType,
    /// The C3D type number (2, 3 or 4).
    pub type_number: i32,
    /// Lab coordinates of the four corners, m.
    pub corners: [[f64; 3]; 4],
    /// ORIGIN in POINT units, as the file has it.
    pub origin: [f64; 3],
    /// Analog channel indices (0-based) in the type's order.
    pub channels: Vec<usize>,
    /// Row-major calibration matrix (type 4).
    pub calibration: Option<[[f64; 6]; 6]>,
}

/// A plate's output at the analog rate, in lab axes.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateRecord {
    pub number: usize,
    /// s from the capture's start.
    pub time: Vec<f64>,
    /// Force on the subject, N.
    pub force: Vec<[f64; 3]>,
    /// Centre of pressure, m (NaN where the plate carries less than the
    /// threshold).
    pub cop: Vec<[f64; 3]>,
    /// Free moment on the subject about the plate's upward normal, N·m
    /// (NaN where the centre of pressure is).
    pub free_moment: Vec<f64>,
    /// The plate's upward unit normal in lab axes.
    pub normal: [f64; 3],
}

/// Options of the plate computation.
#[derive(Debug, Clone, Copy)]
pub struct PlateOptions {
    /// The centre of pressure only where the vertical force is at least
    /// this, N.
    pub threshold: f64,
    /// Zero-lag low-pass of the channels before the computation, Hz.
    pub lowpass: Option<f64>,
}

impl Default for PlateOptions {
    fn default() -> Self {
        Self {
            threshold: 20.0,
            lowpass: None,
        }
    }
}

/// Plate axes → lab axes: the columns are the plate's x, y, z in the lab.
fn rotation(corners: &[[f64; 3]; 4]) -> Option<[[f64; 3]; 3]> {
    let x = sub(corners[0], corners[1]);
    let y0 = sub(corners[0], corners[3]);
    let z = unit(cross(x, y0))?;
    let x = unit(x)?;
    let y = cross(z, x);
    Some([[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]])
}

fn apply(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

/// The plates of FORCE_PLATFORM.
pub fn plates(c3d: &C3dFile) -> Result<Vec<Plate>, C3dError> {
    let bad = |message: String| C3dError::Format {
        file: c3d.file.clone(),
        message,
    };
    let p = &c3d.parameters;
    let used = match p.number("FORCE_PLATFORM", "USED") {
        None => return Ok(Vec::new()),
        Some(u) => u as u16 as usize,
    };
    if used == 0 {
        return Ok(Vec::new());
    }
    let metres = c3d.point_metres()?;
    let need = |name: &str, per: usize| -> Result<Vec<f64>, C3dError> {
        let v = p.numbers("FORCE_PLATFORM", name).unwrap_or_default();
        if v.len() < per * used {
            return Err(bad(format!(
                "FORCE_PLATFORM:{name} has {} values for {used} plates ({per} each)",
                v.len()
            )));
        }
        Ok(v)
    };
    let types = need("TYPE", 1)?;
    let corners = need("CORNERS", 12)?;
    let origins = need("ORIGIN", 3)?;
    let channel_param = p
        .get("FORCE_PLATFORM", "CHANNEL")
        .ok_or_else(|| bad("FORCE_PLATFORM:CHANNEL is missing".into()))?;
    let per_plate = channel_param.dimensions.first().copied().unwrap_or(0);
    let channels = channel_param.numbers();
    if per_plate == 0 || channels.len() < per_plate * used {
        return Err(bad(format!(
            "FORCE_PLATFORM:CHANNEL has {} values for {used} plates",
            channels.len()
        )));
    }
    let calibration = p.get("FORCE_PLATFORM", "CAL_MATRIX");
    let mut out = Vec::new();
    for k in 0..used {
        let type_number = types[k] as i32;
        let (kind, n) = match type_number {
            2 => (PlateType::Six, 6),
            3 => (PlateType::Kistler, 8),
            4 => (PlateType::Calibrated, 6),
            other => {
                return Err(bad(format!(
                    "force plate {} is of type {other}: types 2, 3 and 4 are supported",
                    k + 1
                )));
            }
        };
        if per_plate < n {
            return Err(bad(format!(
                "force plate {} (type {type_number}) needs {n} channels; FORCE_PLATFORM:CHANNEL has {per_plate} per plate",
                k + 1
            )));
        }
        let mut list = Vec::with_capacity(n);
        for j in 0..n {
            let c = channels[k * per_plate + j];
            if !(c >= 1.0 && (c as usize) <= c3d.analog.len()) {
                return Err(bad(format!(
                    "force plate {} uses analog channel {c}, but the file has channels 1 to {}",
                    k + 1,
                    c3d.analog.len()
                )));
            }
            list.push(c as usize - 1);
        }
        let corner = |i: usize| [0, 1, 2].map(|a| corners[k * 12 + i * 3 + a] * metres);
        let calibration = if kind == PlateType::Calibrated {
            let c = calibration.ok_or_else(|| {
                bad(format!(
                    "force plate {} is of type 4 but FORCE_PLATFORM:CAL_MATRIX is missing",
                    k + 1
                ))
            })?;
            let values = c.numbers();
            if values.len() < 36 * (k + 1) {
                return Err(bad(format!(
                    "FORCE_PLATFORM:CAL_MATRIX has {} values: not a 6 × 6 matrix for plate {}",
                    values.len(),
                    k + 1
                )));
            }
            // The first dimension is the row.
            let mut m = [[0.0; 6]; 6];
            for (j, column) in values[36 * k..36 * (k + 1)].chunks_exact(6).enumerate() {
                for (i, v) in column.iter().enumerate() {
                    m[i][j] = *v;
                }
            }
            Some(m)
        } else {
            None
        };
        let plate = Plate {
            number: k + 1,
            kind,
            type_number,
            corners: [corner(0), corner(1), corner(2), corner(3)],
            origin: [0, 1, 2].map(|a| origins[k * 3 + a]),
            channels: list,
            calibration,
        };
        if rotation(&plate.corners).is_none() {
            return Err(bad(format!(
                "force plate {}: its CORNERS do not span a plane",
                k + 1
            )));
        }
        out.push(plate);
    }
    Ok(out)
}

/// One plate's force, centre of pressure and free moment per analog sample.
pub fn record(
    c3d: &C3dFile,
    plate: &Plate,
    options: &PlateOptions,
) -> Result<PlateRecord, C3dError> {
    let metres = c3d.point_metres()?;
    let r = rotation(&plate.corners).expect("checked when the plates were read");
    let centre = [0, 1, 2].map(|a| plate.corners.iter().map(|c| c[a]).sum::<f64>() / 4.0);
    let mut channels: Vec<Vec<f64>> = plate
        .channels
        .iter()
        .map(|&c| c3d.analog[c].clone())
        .collect();
    if let Some(cutoff) = options.lowpass {
        let filter =
            ZeroLagLowpass::butterworth(cutoff, c3d.analog_rate).map_err(|e| C3dError::Format {
                file: c3d.file.clone(),
                message: format!("a low-pass cut-off of {cutoff} Hz for the plates' channels: {e}"),
            })?;
        for ch in &mut channels {
            *ch = filter.filtfilt(ch).map_err(|e| C3dError::Format {
                file: c3d.file.clone(),
                message: format!("force plate {}: {e}", plate.number),
            })?;
        }
    }
    // Origin in metres, the surface centre from the transducer (z ≤ 0).
    let mut origin = plate.origin.map(|v| v * metres);
    if plate.kind != PlateType::Kistler && origin[2] > 0.0 {
        origin = origin.map(|v| -v);
    }
    let n = c3d.analog.first().map_or(0, Vec::len);
    let t0 = (c3d.first_frame - 1) as f64 / c3d.point_rate;
    let mut out = PlateRecord {
        number: plate.number,
        time: (0..n).map(|i| t0 + i as f64 / c3d.analog_rate).collect(),
        force: Vec::with_capacity(n),
        cop: Vec::with_capacity(n),
        free_moment: Vec::with_capacity(n),
        normal: [-r[0][2], -r[1][2], -r[2][2]],
    };
    // Moments in the channels are in N × POINT unit (N·mm for mm files).
    for i in 0..n {
        // At most eight channels (type 3); no allocation per sample.
        let mut ch = [0.0; 8];
        for (v, c) in ch.iter_mut().zip(&channels) {
            *v = c[i];
        }
        let (f, m_surface) = match plate.kind {
            PlateType::Six | PlateType::Calibrated => {
                let raw: [f64; 6] = match &plate.calibration {
                    Some(cal) => {
                        [0, 1, 2, 3, 4, 5].map(|row| (0..6).map(|j| cal[row][j] * ch[j]).sum())
                    }
                    None => [ch[0], ch[1], ch[2], ch[3], ch[4], ch[5]],
                };
                let f = [raw[0], raw[1], raw[2]];
                let m = [raw[3], raw[4], raw[5]].map(|v| v * metres);
                // About the surface centre: M_o + (o − c) × F, o − c = −origin.
                (f, sub(m, cross(origin, f)))
            }
            PlateType::Kistler => {
                let [a, b, az0] = origin;
                let [fx12, fx34, fy14, fy23, fz1, fz2, fz3, fz4] =
                    [ch[0], ch[1], ch[2], ch[3], ch[4], ch[5], ch[6], ch[7]];
                let f = [fx12 + fx34, fy14 + fy23, fz1 + fz2 + fz3 + fz4];
                let m = [
                    b * (fz1 + fz2 - fz3 - fz4),
                    a * (-fz1 + fz2 + fz3 - fz4),
                    b * (-fx12 + fx34) + a * (fy14 - fy23),
                ];
                // The sensors sit az0 below the surface (az0 < 0, z down).
                let az0 = if az0 > 0.0 { -az0 } else { az0 };
                (f, [m[0] + f[1] * az0, m[1] - f[0] * az0, m[2]])
            }
        };
        out.force.push(apply(&r, f));
        if f[2].abs() >= options.threshold {
            let c = [-m_surface[1] / f[2], m_surface[0] / f[2], 0.0];
            let tz = m_surface[2] - (c[0] * f[1] - c[1] * f[0]);
            let lab = apply(&r, c);
            out.cop.push([0, 1, 2].map(|a| lab[a] + centre[a]));
            // About the upward normal, which is −z of the plate.
            out.free_moment.push(-tz);
        } else {
            out.cop.push([f64::NAN; 3]);
            out.free_moment.push(f64::NAN);
        }
    }
    Ok(out)
}
