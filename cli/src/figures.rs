//! The analogues of the paper's Figures 2–5 and the knee angle over the gait
//! cycle, as SVG (plotters). The output is deterministic, so committed
//! figures can be compared with freshly generated ones.

use plotters::prelude::*;
use std::path::{Path, PathBuf};
use transfemoral_knee::analysis::Coefficients;
use transfemoral_knee::study::{GrfMode, Study, StudyError, Window};
use transfemoral_knee::swing::{SwingRecord, SwingStudy, describe};

const COLORS: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// A labelled set of coefficients.
type Case = (String, Coefficients);

/// One line of a chart.
struct Series {
    label: String,
    points: Vec<(f64, f64)>,
}

/// A vertical marker (gait event).
struct Marker {
    x: f64,
    label: &'static str,
}

fn bounds(series: &[Series]) -> (f64, f64, f64, f64) {
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = 0.05 * (y1 - y0).max(1e-9);
    (x0, x1, y0 - pad, y1 + pad)
}

fn chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    markers: &[Marker],
) -> Result<(), StudyError> {
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = SVGBackend::new(path, (800, 480)).into_drawing_area();
        root.fill(&WHITE)?;
        let (x0, x1, y0, y1) = bounds(series);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for m in markers {
            chart.draw_series(DashedLineSeries::new(
                [(m.x, y0), (m.x, y1)],
                6,
                4,
                RGBColor(120, 120, 120).stroke_width(1),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                m.label,
                (m.x, y1),
                ("sans-serif", 13).into_font().color(&RGBColor(80, 80, 80)),
            )))?;
        }
        for (i, s) in series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    color.stroke_width(2),
                ))?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font(("sans-serif", 13))
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| StudyError::Window(format!("cannot draw {}: {e}", path.display())))
}

/// Heel strike and toe-off markers inside a window, at their times.
fn event_markers(study: &Study, window: Window) -> Result<Vec<Marker>, StudyError> {
    let range = study.range(window)?;
    Ok(study
        .events
        .events
        .iter()
        .filter(|e| range.contains(&e.index))
        .map(|e| Marker {
            x: study.kinematics.time[e.index],
            label: match e.kind {
                transfemoral_knee::gait::EventKind::HeelStrike => "heel strike",
                transfemoral_knee::gait::EventKind::ToeOff => "toe-off",
            },
        })
        .collect())
}

/// τ2(t) of the desired trajectory and of each case, over the window.
fn torque_series(
    study: &Study,
    window: Window,
    grf: GrfMode,
    cases: &[Case],
) -> Result<Vec<Series>, StudyError> {
    let tracking = study.tracking(window, grf)?;
    let time = study.time(window)?;
    let mut out = vec![Series {
        label: "desired (beta2 = F1 = F2 = 0)".into(),
        points: time
            .iter()
            .copied()
            .zip(tracking.desired.iter().copied())
            .collect(),
    }];
    for (label, k) in cases {
        out.push(Series {
            label: label.clone(),
            points: time.iter().copied().zip(tracking.model.tau2(k)).collect(),
        });
    }
    Ok(out)
}

/// Writes every figure into `dir`; returns the paths written.
pub(crate) fn write_all(study: &Study, dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| StudyError::Window(format!("{}: {e}", dir.display())))?;
    let window = Window::Stride;
    let grf = GrfMode::Constant;
    let markers = event_markers(study, window)?;
    let mut written = Vec::new();

    // Figure 2: steady-state knee torque over the stride's θ2 range
    let points: Vec<(f64, f64)> = study
        .steady_state_curve(window, 160.0, 400.0, 201)?
        .into_iter()
        .map(|(t, tau)| (t.to_degrees(), tau))
        .collect();
    let path = dir.join("fig2_steady_state.svg");
    chart(
        &path,
        "Steady-state knee torque, F1 = 160 N, F2 = 400 N (paper Fig. 2)",
        "shank angle theta2 (deg)",
        "tau2,ss (N.m)",
        &[Series {
            label: "tau2,ss = m2 g r2 sin(theta2) - L2 (F1 cos(theta2) + F2 sin(theta2))".into(),
            points,
        }],
        &[],
    )?;
    written.push(path);

    let sweeps: [(&str, &str, Vec<Case>); 3] = [
        (
            "fig3_beta2_sweep.svg",
            "Knee torque for beta2 = 0.3, 0.5, 0.9 (F1 = 200 N, F2 = 400 N; paper Fig. 3)",
            [0.3, 0.5, 0.9]
                .map(|b| {
                    (
                        format!("beta2 = {b}"),
                        Coefficients {
                            beta2: b,
                            f1: 200.0,
                            f2: 400.0,
                        },
                    )
                })
                .to_vec(),
        ),
        (
            "fig4_f2_sweep.svg",
            "Knee torque for F2 = 400, 560, 800 N (F1 = 320 N, beta2 = 0.3; paper Fig. 4)",
            [400.0, 560.0, 800.0]
                .map(|f2| {
                    (
                        format!("F2 = {f2} N"),
                        Coefficients {
                            beta2: 0.3,
                            f1: 320.0,
                            f2,
                        },
                    )
                })
                .to_vec(),
        ),
        (
            "fig5_f1_sweep.svg",
            "Knee torque for F1 = 320, 350, 400 N (F2 = 400 N, beta2 = 0.3; paper Fig. 5)",
            [320.0, 350.0, 400.0]
                .map(|f1| {
                    (
                        format!("F1 = {f1} N"),
                        Coefficients {
                            beta2: 0.3,
                            f1,
                            f2: 400.0,
                        },
                    )
                })
                .to_vec(),
        ),
    ];
    for (file, title, cases) in sweeps {
        let path = dir.join(file);
        chart(
            &path,
            title,
            "time (s), Winter's stride",
            "knee torque tau2 (N.m)",
            &torque_series(study, window, grf, &cases)?,
            &markers,
        )?;
        written.push(path);
    }

    // the knee angle over the record, with the events
    let record = Window::Record;
    let points: Vec<(f64, f64)> = study
        .kinematics
        .time
        .iter()
        .zip(study.kinematics.theta1.iter().zip(&study.kinematics.theta2))
        .map(|(t, (a, b))| (*t, (a - b).to_degrees()))
        .collect();
    let path = dir.join("knee_angle.svg");
    chart(
        &path,
        "Knee flexion angle theta1 - theta2, Winter's record",
        "time (s)",
        "knee flexion (deg)",
        &[Series {
            label: "knee angle".into(),
            points,
        }],
        &event_markers(study, record)?,
    )?;
    written.push(path);
    Ok(written)
}

/// One line of a stride chart: a label and a value per percent of the stride.
pub(crate) struct StrideLine {
    pub label: String,
    pub values: Vec<f64>,
}

/// A chart over 0–100 % of the stride with a toe-off marker.
pub(crate) fn stride_chart(
    path: &Path,
    title: &str,
    y_label: &str,
    lines: &[StrideLine],
    toe_off_percent: f64,
) -> Result<(), StudyError> {
    let series: Vec<Series> = lines
        .iter()
        .map(|l| Series {
            label: l.label.clone(),
            points: l
                .values
                .iter()
                .enumerate()
                .map(|(p, v)| (p as f64, *v))
                .collect(),
        })
        .collect();
    let markers = [Marker {
        x: toe_off_percent,
        label: "toe-off",
    }];
    chart(
        path,
        title,
        "stride, % (heel strike to heel strike)",
        y_label,
        &series,
        &markers,
    )
}

/// The knee angle of each swing of `knee swing` beside the record, over the
/// time after toe-off.
pub(crate) fn swing_chart(
    path: &Path,
    record: &SwingRecord,
    study: &SwingStudy,
) -> Result<(), StudyError> {
    let recorded = Series {
        label: "recorded".into(),
        points: record
            .times()
            .into_iter()
            .zip(record.recorded_flexion())
            .map(|(t, phi)| (t, phi.to_degrees()))
            .collect(),
    };
    let series: Vec<Series> = std::iter::once(recorded)
        .chain(study.swings.iter().map(|s| {
            Series {
                label: describe(&s.knee),
                points: s
                    .trajectory
                    .iter()
                    .map(|&(t, phi)| (t, phi.to_degrees()))
                    .collect(),
            }
        }))
        .collect();
    chart(
        path,
        &format!("passive swing from toe-off: {}", record.source_name),
        "time after toe-off, s",
        "knee flexion, deg",
        &series,
        &[],
    )
}

/// The knee angle in the closed loop (`knee analyze --loop`): the trial's
/// own beside each knee's run, over time, heel strikes marked.
pub(crate) fn loop_chart(
    path: &Path,
    title: &str,
    lines: &[(String, Vec<(f64, f64)>)],
    heel_strikes: &[f64],
) -> Result<(), StudyError> {
    let series: Vec<Series> = lines
        .iter()
        .map(|(label, points)| Series {
            label: label.clone(),
            points: points.clone(),
        })
        .collect();
    let markers: Vec<Marker> = heel_strikes
        .iter()
        .map(|&x| Marker {
            x,
            label: "heel strike",
        })
        .collect();
    chart(
        path,
        title,
        "time, s",
        "knee flexion, deg",
        &series,
        &markers,
    )
}
