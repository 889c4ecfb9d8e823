//! `knee analyze`'s results: the per-frame and stride tables, the
//! comparison with the reference, summary.json and what the user reads.

use super::*;

/// The model evaluated on the trial's frames.
pub(super) struct Evaluated {
    pub(super) params: Params,
    pub(super) body_mass: Option<f64>,
    pub(super) inputs: Vec<transfemoral_knee::model::Inputs>,
    pub(super) outputs: Vec<Outputs>,
}

/// What the comparison found, for the summary and the user.
struct Compared {
    stride: Option<Stride>,
    knee_rmse: Option<Rmse>,
    hip_rmse: Option<Rmse>,
    written: Vec<PathBuf>,
}

impl AnalyzeArgs {
    /// Writes every result and says what it found.
    pub(super) fn report(
        &self,
        leg: Leg,
        trial: &Trial,
        model: Option<&OsimModel>,
        ev: &Evaluated,
        mut notes: Vec<String>,
    ) -> Result<()> {
        let mut compared = self.write_tables(leg, trial, model, ev, &mut notes)?;
        compared
            .written
            .push(self.write_summary(leg, trial, ev, &compared, &notes)?);
        self.print(leg, trial, &compared, &notes);
        Ok(())
    }

    /// The frames and stride tables, and the comparison with the reference.
    fn write_tables(
        &self,
        leg: Leg,
        trial: &Trial,
        model: Option<&OsimModel>,
        ev: &Evaluated,
        notes: &mut Vec<String>,
    ) -> Result<Compared> {
        let outputs = &ev.outputs;
        std::fs::create_dir_all(&self.output)
            .with_context(|| format!("cannot create {}", self.output.display()))?;
        let written = self.write_frames(trial, &ev.inputs, outputs)?;
        let mut written = vec![written.0, written.1];

        let time = &trial.kinematics.time;
        let knee: Vec<f64> = outputs.iter().map(|o| o.tau2).collect();
        let hip: Vec<f64> = outputs.iter().map(|o| o.tau_hip).collect();
        let reference = self.reference(leg, trial, model, [&knee, &hip], notes)?;
        let reference = reference.map(|r| self.moment_about_the_axis(trial, ev, r, notes));
        let stride = match trial.strides.len() {
            0 => None,
            n if self.stride >= 1 && self.stride <= n => Some(trial.strides[self.stride - 1]),
            n => bail!(
                "--stride {}: the trial has {n} complete stride{} of the {leg} foot",
                self.stride,
                if n == 1 { "" } else { "s" }
            ),
        };
        let (knee_rmse, hip_rmse) = match &reference {
            Some((k, h)) => (
                Some(phase_rmse(time, &knee, k, stride.as_ref())),
                Some(phase_rmse(time, &hip, h, stride.as_ref())),
            ),
            None => (None, None),
        };

        if let Some(s) = &stride {
            written.extend(self.write_stride(s, trial, outputs, &reference, ev.body_mass)?);
        } else if trial.force.is_some() {
            notes.push(format!(
                "no complete stride of the {leg} foot (heel strike, toe-off, heel strike) inside the frames: no stride table"
            ));
        }
        Ok(Compared {
            stride,
            knee_rmse,
            hip_rmse,
            written,
        })
    }

    /// summary.json: the trial, the parameters, the events, the strides and the RMSEs.
    fn write_summary(
        &self,
        leg: Leg,
        trial: &Trial,
        ev: &Evaluated,
        compared: &Compared,
        notes: &[String],
    ) -> Result<PathBuf> {
        let time = &trial.kinematics.time;
        let (knee_rmse, hip_rmse) = (compared.knee_rmse, compared.hip_rmse);
        let summary = Summary {
            markers: self.markers.display().to_string(),
            leg: leg.to_string(),
            forward_axis: trial.forward.to_string(),
            vertical_axis: trial.up.to_string(),
            notes: notes.to_vec(),
            parameters: serde_json::json!({
                "m1": ev.params.m1, "r1": ev.params.r1, "I1": ev.params.i1, "L1": ev.params.l1,
                "m2": ev.params.m2, "r2": ev.params.r2, "I2": ev.params.i2, "L2": ev.params.l2,
                "g": ev.params.g, "beta1": ev.params.beta1, "beta2": self.beta2,
                "grf_point": match ev.params.grf_point { GrfPoint::FootPoint => "foot-point", GrfPoint::Given => "inputs" },
            }),
            measured_thigh_length: trial.thigh_length,
            measured_shank_length: trial.shank_length,
            body_mass: ev.body_mass,
            frames: time.len(),
            first_time: time[0],
            last_time: time[time.len() - 1],
            events: trial
                .events
                .iter()
                .map(|e| (e.kind.to_string(), e.time))
                .collect(),
            strides: trial
                .strides
                .iter()
                .map(|s| StrideSummary {
                    heel_strike: s.heel_strike,
                    toe_off: s.toe_off,
                    next_heel_strike: s.next_heel_strike,
                    stance_percent: 100.0 * s.stance_fraction(),
                })
                .collect(),
            knee_rmse,
            hip_rmse,
        };
        let path = self.output.join("summary.json");
        std::fs::write(&path, serde_json::to_string_pretty(&summary)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(path)
    }

    /// What the user reads.
    fn print(&self, leg: Leg, trial: &Trial, compared: &Compared, notes: &[String]) {
        let time = &trial.kinematics.time;
        let (stride, knee_rmse, hip_rmse) =
            (&compared.stride, compared.knee_rmse, compared.hip_rmse);
        println!(
            "{} leg, {} frames from {:.3} to {:.3} s; forward {}, up {}",
            leg,
            time.len(),
            time[0],
            time[time.len() - 1],
            trial.forward,
            trial.up
        );
        for n in notes {
            println!("note: {n}");
        }
        if let Some(s) = stride {
            println!(
                "stride {}: heel strike {:.4} s, toe-off {:.4} s, heel strike {:.4} s (stance {:.1} %)",
                self.stride,
                s.heel_strike,
                s.toe_off,
                s.next_heel_strike,
                100.0 * s.stance_fraction()
            );
        }
        for (what, r) in [("knee", knee_rmse), ("hip", hip_rmse)] {
            if let Some(r) = r {
                let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.2}"));
                let reference = self.compare.as_ref().expect("a reference").display();
                match r.stride {
                    Some(stride) => println!(
                        "{what} torque vs {reference}: RMSE {} N.m over the stride, {} in stance, {} in swing",
                        f(Some(stride)),
                        f(r.stance),
                        f(r.swing)
                    ),
                    None => println!(
                        "{what} torque vs {reference}: RMSE {} N.m over all frames (no complete stride)",
                        f(r.frames)
                    ),
                }
            }
        }
        for p in &compared.written {
            println!("wrote {}", p.display());
        }
    }
}

impl AnalyzeArgs {
    /// The reference knee and hip moments at the frames (None outside the
    /// reference's time range), in the model's senses: the knee positive in
    /// extension, the hip in flexion. OpenSim's moment of a coordinate is
    /// positive where the coordinate grows, and models differ (gait2354's
    /// knee_angle_r grows in extension, Rajagopal2016's in flexion): the
    /// sense is read from the model given with --osim (its coordinate's
    /// range); either way a reference that runs against the model's torque
    /// (correlation below [`SIGN_ERROR_CORRELATION`]) is refused rather
    /// than compared.
    fn reference(
        &self,
        leg: Leg,
        trial: &Trial,
        osim: Option<&OsimModel>,
        model: [&[f64]; 2],
        notes: &mut Vec<String>,
    ) -> Result<Option<Reference>> {
        let Some(path) = &self.compare else {
            return Ok(None);
        };
        let storage = Storage::read(path)?;
        let time = storage.column(path, "time")?;
        let s = leg.suffix();
        let coordinates = [format!("knee_angle_{s}"), format!("hip_flexion_{s}")];
        let mut columns = Vec::new();
        for (k, coordinate) in coordinates.iter().enumerate() {
            let values = storage.column(path, &format!("{coordinate}_moment"))?;
            // The knee model is positive in extension, the hip in flexion.
            let flexion_positive_in_model = k == 1;
            let sign = match osim.and_then(|m| m.flexion(coordinate)) {
                Some(flexion) => {
                    let flexion_positive = flexion == Flexion::Positive;
                    if flexion_positive != flexion_positive_in_model {
                        notes.push(format!(
                            "{coordinate}_moment of {} is compared with the opposite sign: {coordinate} grows in {} in {}",
                            path.display(),
                            if flexion_positive { "flexion" } else { "extension" },
                            self.osim.as_ref().expect("a model").display()
                        ));
                        -1.0
                    } else {
                        1.0
                    }
                }
                None => 1.0,
            };
            columns.push(values.into_iter().map(|v| sign * v).collect::<Vec<f64>>());
        }
        let at = |values: &[f64]| -> Vec<Option<f64>> {
            trial
                .kinematics
                .time
                .iter()
                .map(|&t| {
                    (time[0]..=time[time.len() - 1])
                        .contains(&t)
                        .then(|| trial::interpolate(&time, values, t))
                })
                .collect()
        };
        let reference = (at(&columns[0]), at(&columns[1]));
        for ((coordinate, theirs), ours) in coordinates
            .iter()
            .zip([&reference.0, &reference.1])
            .zip(model)
        {
            let pairs: Vec<(f64, f64)> = (ours.iter().zip(theirs))
                .filter_map(|(a, b)| b.map(|b| (*a, b)))
                .collect();
            if let Some(r) = correlation(&pairs)
                && r < SIGN_ERROR_CORRELATION
            {
                bail!(
                    "--compare {}: {coordinate}_moment runs against the model's {} torque (correlation {r:.3} over {} frames): either the trial's walking direction is wrong (forward {} here; pass --forward if it is), or the coordinate is positive in the other sense ({}); pass the model it belongs to with --osim, whose coordinate range says which way it turns, or a reference in the model's senses (knee positive in extension, hip in flexion)",
                    path.display(),
                    if coordinate.starts_with("knee") {
                        "knee"
                    } else {
                        "hip"
                    },
                    pairs.len(),
                    trial.forward,
                    if coordinate.starts_with("knee") {
                        "Rajagopal2016's walker knee grows in flexion, gait2354's knee in extension"
                    } else {
                        "the hip of every OpenSim gait model grows in flexion"
                    }
                );
            }
        }
        Ok(Some(reference))
    }

    /// A knee whose centre slides with flexion (the trial gives the slide):
    /// the reference's knee value is a generalized force, Q = n · M + F ·
    /// ∂p/∂φ (the moment about the flexion axis and the work of the knee's
    /// force F on the thigh's side along the centre's slide p(φ)); the model
    /// gives the moment. The reference is compared as the moment it holds:
    /// its knee value (in τ2's sense, −Q) plus F · ∂p/∂φ, with F the shank's
    /// knee force of the model (`Params::knee_reaction`).
    fn moment_about_the_axis(
        &self,
        trial: &Trial,
        ev: &Evaluated,
        (mut knee, hip): Reference,
        notes: &mut Vec<String>,
    ) -> Reference {
        let slide = trial
            .force
            .as_ref()
            .and_then(|f| f.about_axes.as_ref())
            .and_then(|a| a.knee_slide.as_ref());
        if let Some(slide) = slide {
            for (i, value) in knee.iter_mut().enumerate() {
                if let Some(v) = value {
                    let f = ev.params.knee_reaction(&ev.inputs[i]);
                    *v += f[0] * slide[i][0] + f[1] * slide[i][1];
                }
            }
            notes.push(format!(
                "the knee centre slides with flexion (the trial's knee slide): {}'s knee moment, a generalized force, is compared as the moment about the flexion axis it holds (less the knee force's work along the slide)",
                self.compare.as_ref().map_or(String::new(), |p| p.display().to_string())
            ));
        }
        (knee, hip)
    }

    /// inputs.csv (what `knee evaluate --grf-point inputs` reads) and
    /// torques.csv (what it writes, plus the flexion axes' terms where the
    /// trial has axes).
    fn write_frames(
        &self,
        trial: &Trial,
        inputs: &[transfemoral_knee::Inputs],
        outputs: &[Outputs],
    ) -> Result<(PathBuf, PathBuf)> {
        let path = self.output.join("inputs.csv");
        let file = std::fs::File::create(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
        let names = transfemoral_knee::Inputs::NAMES;
        w.write_record(std::iter::once("time").chain(names))?;
        for (t, x) in trial.kinematics.time.iter().zip(inputs) {
            w.write_record(
                std::iter::once(*t)
                    .chain(x.to_array())
                    .map(|v| format!("{v:?}")),
            )?;
        }
        w.flush()?;
        let torques = self.output.join("torques.csv");
        let file = std::fs::File::create(&torques)
            .with_context(|| format!("cannot create {}", torques.display()))?;
        write_outputs(
            std::io::BufWriter::new(file),
            &trial.kinematics.time,
            outputs,
        )?;
        Ok((path, torques))
    }

    /// stride.csv and the stride figures.
    fn write_stride(
        &self,
        stride: &Stride,
        trial: &Trial,
        outputs: &[Outputs],
        reference: &Option<Reference>,
        body_mass: Option<f64>,
    ) -> Result<Vec<PathBuf>> {
        let time = &trial.kinematics.time;
        let scale = if self.per_kg {
            1.0 / body_mass
                .context("--per-kg needs the body mass: pass --mass KG or --osim FILE")?
        } else {
            1.0
        };
        let unit = if self.per_kg { "N.m/kg" } else { "N.m" };
        let series = |f: &dyn Fn(&Outputs) -> f64| -> Vec<f64> {
            let v: Vec<f64> = outputs.iter().map(f).collect();
            trial::normalise(stride, time, &v)
        };
        let knee: Vec<f64> = series(&|o| o.tau2 * scale);
        let hip: Vec<f64> = series(&|o| o.tau_hip * scale);
        let angle: Vec<f64> = series(&|o| o.knee_angle.to_degrees());
        let force = trial.force.as_ref().expect("a stride comes from the force");
        let f1 = trial::normalise(stride, time, &force.f1);
        let f2 = trial::normalise(stride, time, &force.f2);
        // The reference's stride, where it covers the frames.
        let reference_stride = |r: &[Option<f64>]| -> Option<Vec<f64>> {
            let (t, v): (Vec<f64>, Vec<f64>) = time
                .iter()
                .zip(r)
                .filter_map(|(t, v)| v.map(|v| (*t, v * scale)))
                .unzip();
            (t.len() >= 2
                && t[0] <= stride.heel_strike
                && t[t.len() - 1] >= stride.next_heel_strike)
                .then(|| trial::normalise(stride, &t, &v))
        };
        let (ref_knee, ref_hip) = match reference {
            Some((k, h)) => (reference_stride(k), reference_stride(h)),
            None => (None, None),
        };
        let path = self.output.join("stride.csv");
        let file = std::fs::File::create(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = std::io::BufWriter::new(file);
        let per = if self.per_kg { "_per_kg" } else { "" };
        write!(
            w,
            "percent,knee_torque{per},hip_torque{per},knee_flexion_deg,F1,F2"
        )?;
        if ref_knee.is_some() {
            write!(w, ",opensim_knee_moment{per},opensim_hip_moment{per}")?;
        }
        writeln!(w)?;
        for p in 0..=100 {
            write!(
                w,
                "{p},{:?},{:?},{:?},{:?},{:?}",
                knee[p], hip[p], angle[p], f1[p], f2[p]
            )?;
            if let (Some(k), Some(h)) = (&ref_knee, &ref_hip) {
                write!(w, ",{:?},{:?}", k[p], h[p])?;
            }
            writeln!(w)?;
        }
        w.flush()?;
        let mut written = vec![path];
        let toe_off = 100.0 * stride.stance_fraction();
        for (name, model, reference, title) in [
            ("knee", knee, ref_knee, "Knee torque (tau2, on the shank)"),
            (
                "hip",
                hip,
                ref_hip,
                "Hip torque (tau_hip = tau1 + tau2, on the thigh)",
            ),
        ] {
            let mut lines = vec![figures::StrideLine {
                label: format!("knee model ({} leg)", Leg::from(self.leg)),
                values: model,
            }];
            if let Some(r) = reference {
                lines.push(figures::StrideLine {
                    label: "OpenSim inverse dynamics".into(),
                    values: r,
                });
            }
            let path = self.output.join(format!("{name}_stride.svg"));
            figures::stride_chart(&path, title, unit, &lines, toe_off)?;
            written.push(path);
        }
        Ok(written)
    }
}
