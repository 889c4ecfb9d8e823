//! A scaled OpenSim model (`.osim`, OpenSim 4 format) as the knee model's
//! segment parameters: the thigh is the body a joint `hip_r` (or `hip_l`)
//! carries, the shank is the body the next joint carries together with every
//! body below it (talus, calcaneus, toes: the locked ankle), all in their
//! default pose (every joint coordinate 0). Masses, centres of mass and
//! inertias are the model's; the planar values are taken in the thigh's and
//! the shank's x–y plane (OpenSim's sagittal plane: x forward, y up, z to the
//! right), the inertia about z.

use nalgebra::{Matrix3, Rotation3, Vector3};
use quick_xml::Reader;
use quick_xml::events::Event;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What went wrong reading a model file.
#[derive(Debug, Error)]
pub enum OsimError {
    #[error("{file}: {source}")]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}: {message} (OpenSim .osim model)")]
    Model { file: PathBuf, message: String },
}

/// One element of the XML tree: the name, its `name` attribute, its text
/// and its children.
#[derive(Debug, Default)]
struct Element {
    tag: String,
    name: String,
    text: String,
    children: Vec<Element>,
}

impl Element {
    fn child(&self, tag: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.tag == tag)
    }
}

fn parse_tree(text: &str) -> Result<Element, String> {
    let mut reader = Reader::from_str(text);
    let mut stack = vec![Element::default()];
    loop {
        let event = reader.read_event().map_err(|e| {
            format!(
                "not well-formed XML at byte {}: {e}",
                reader.buffer_position()
            )
        })?;
        let open = |start: &quick_xml::events::BytesStart| Element {
            tag: start.name().as_ref().to_owned(),
            name: start
                .attributes()
                .flatten()
                .find(|a| a.key.as_ref() == "name")
                .map(|a| a.value.to_string())
                .unwrap_or_default(),
            ..Element::default()
        };
        match event {
            Event::Eof => break,
            Event::Start(start) => stack.push(open(&start)),
            Event::Empty(start) => {
                let e = open(&start);
                stack.last_mut().expect("root").children.push(e);
            }
            Event::Text(t) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(t.as_ref());
                }
            }
            Event::End(_) => {
                let done = stack.pop().expect("balanced by the reader");
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => return Err("unbalanced XML".into()),
                }
            }
            _ => {}
        }
    }
    match stack.pop() {
        Some(root) if stack.is_empty() => Ok(root),
        _ => Err("the XML ends inside an element".into()),
    }
}

/// One body of the model, in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub name: String,
    /// kg
    pub mass: f64,
    /// m, in the body's frame
    pub mass_center: Vector3<f64>,
    /// kg·m², about the centre of mass, in the body's frame
    pub inertia: Matrix3<f64>,
}

/// A frame fixed on a body: where it sits and how it is turned.
#[derive(Debug, Clone, PartialEq)]
struct Frame {
    body: String,
    translation: Vector3<f64>,
    rotation: Rotation3<f64>,
}

/// One joint: the frame on its parent body, the one on its child body, and
/// its translation at every coordinate 0 (rotations there must be none).
#[derive(Debug, Clone, PartialEq)]
struct Joint {
    name: String,
    parent: Frame,
    child: Frame,
    translation_at_zero: Vector3<f64>,
    /// The largest rotation of the joint at coordinate 0 (rad) and the
    /// axis that has it: the planar model takes a joint of its chain as
    /// unrotated in the default pose, which only the chain's joints must be.
    rotation_at_zero: (f64, String),
}

/// The largest rotation at coordinate 0 a joint of the leg's chain may have
/// and still be taken as unrotated: 0.01 rad (0.57°) turns a segment's
/// planar length by less than 5e-5 of itself.
pub(crate) const ROTATION_TOLERANCE: f64 = 0.01;

/// The bodies and joints of a model file.
#[derive(Debug, Clone, PartialEq)]
pub struct OsimModel {
    pub file: PathBuf,
    pub name: String,
    pub bodies: Vec<Body>,
    joints: Vec<Joint>,
    /// Each coordinate's name and range (rad or m), in file order.
    coordinates: Vec<(String, [f64; 2])>,
}

/// Which way a joint's coordinate turns the distal segment, seen from the
/// side the model's planar angles are seen from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flexion {
    /// The coordinate grows in flexion (Rajagopal2016's `knee_angle_r`).
    Positive,
    /// The coordinate grows in extension (gait2354's `knee_angle_r`).
    Negative,
}

/// The planar segment values of one leg (the knee model's Params fields).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegSegments {
    /// Thigh mass, kg.
    pub m1: f64,
    /// Hip to thigh centre of mass along the hip–knee line, m.
    pub r1: f64,
    /// Thigh inertia about its centre of mass (sagittal axis), kg·m².
    pub i1: f64,
    /// Hip to knee joint centre in the model, m.
    pub l1: f64,
    /// Shank + foot mass (the bodies below the knee), kg.
    pub m2: f64,
    /// Knee to the shank + foot centre of mass along the knee–ankle line, m.
    pub r2: f64,
    /// Shank + foot inertia about their common centre of mass, kg·m².
    pub i2: f64,
    /// Knee to ankle joint centre in the model, m.
    pub l2: f64,
    /// The whole model's mass, kg.
    pub body_mass: f64,
}

fn numbers<const N: usize>(e: &Element, what: &str) -> Result<[f64; N], String> {
    let values: Vec<f64> = e
        .text
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{what}: {:?} is not {N} numbers", e.text.trim()))?;
    values
        .try_into()
        .map_err(|v: Vec<f64>| format!("{what}: {} numbers where {N} are expected", v.len()))
}

fn field<const N: usize>(e: &Element, tag: &str, what: &str) -> Result<[f64; N], String> {
    let c = e
        .child(tag)
        .ok_or_else(|| format!("{what} has no <{tag}>"))?;
    numbers::<N>(c, &format!("<{tag}> of {what}"))
}

/// OpenSim's frame orientation: body-fixed X, then Y, then Z rotations.
fn body_fixed_xyz(a: [f64; 3]) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a[0])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), a[1])
        * Rotation3::from_axis_angle(&Vector3::z_axis(), a[2])
}

/// The value of an OpenSim function of a coordinate at coordinate 0.
fn function_at_zero(f: &Element, what: &str) -> Result<f64, String> {
    let knots = |f: &Element| -> Result<f64, String> {
        let list = |tag: &str| -> Result<Vec<f64>, String> {
            f.child(tag)
                .ok_or_else(|| format!("{what}: {} without <{tag}>", f.tag))?
                .text
                .split_whitespace()
                .map(|s| s.parse().map_err(|_| format!("{what}: {s:?} in <{tag}>")))
                .collect()
        };
        let (x, y) = (list("x")?, list("y")?);
        if x.len() != y.len() || x.is_empty() {
            return Err(format!("{what}: {} with unequal <x> and <y>", f.tag));
        }
        // Between the two knots around 0: the splines of OpenSim's models
        // are smooth there on the scale of 0.1 mm (gait2354's knee).
        let k = x.partition_point(|&v| v < 0.0);
        Ok(match k {
            0 => y[0],
            k if k == x.len() => y[k - 1],
            k if x[k] == 0.0 => y[k],
            k => y[k - 1] + (y[k] - y[k - 1]) * (0.0 - x[k - 1]) / (x[k] - x[k - 1]),
        })
    };
    match f.tag.as_str() {
        "Constant" => Ok(field::<1>(f, "value", what)?[0]),
        "LinearFunction" => Ok(field::<2>(f, "coefficients", what)?[1]),
        "MultiplierFunction" => {
            let inner = f
                .child("function")
                .and_then(|g| g.children.first())
                .ok_or_else(|| format!("{what}: MultiplierFunction without <function>"))?;
            let scale = f
                .child("scale")
                .map(|s| numbers::<1>(s, what))
                .transpose()?
                .map_or(1.0, |s| s[0]);
            Ok(scale * function_at_zero(inner, what)?)
        }
        "SimmSpline" | "NaturalCubicSpline" | "GCVSpline" | "PiecewiseLinearFunction" => knots(f),
        other => Err(format!("{what}: function type {other} is not supported")),
    }
}

impl OsimModel {
    pub fn read(path: &Path) -> Result<Self, OsimError> {
        let text = std::fs::read_to_string(path).map_err(|source| OsimError::Io {
            file: path.to_owned(),
            source,
        })?;
        Self::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Self, OsimError> {
        let bad = |message: String| OsimError::Model {
            file: path.to_owned(),
            message,
        };
        let root = parse_tree(text).map_err(bad)?;
        let model = root
            .child("OpenSimDocument")
            .and_then(|d| d.child("Model"))
            .ok_or_else(|| bad("no <OpenSimDocument><Model>".into()))?;
        let body_set = model
            .child("BodySet")
            .and_then(|s| s.child("objects"))
            .ok_or_else(|| bad("no <BodySet> (an OpenSim 4 model is expected)".into()))?;
        let mut bodies = Vec::new();
        for b in body_set.children.iter().filter(|c| c.tag == "Body") {
            let what = format!("body {}", b.name);
            let mass = field::<1>(b, "mass", &what).map_err(bad)?[0];
            let c = field::<3>(b, "mass_center", &what).map_err(bad)?;
            let i = field::<6>(b, "inertia", &what).map_err(bad)?;
            bodies.push(Body {
                name: b.name.clone(),
                mass,
                mass_center: Vector3::from(c),
                inertia: Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2]),
            });
        }
        let mut joints = Vec::new();
        let joint_set = model
            .child("JointSet")
            .and_then(|s| s.child("objects"))
            .ok_or_else(|| bad("no <JointSet> (an OpenSim 4 model is expected)".into()))?;
        let mut coordinates = Vec::new();
        for j in &joint_set.children {
            joints.push(Self::joint(j).map_err(bad)?);
            let listed = j.child("coordinates").map_or(&[][..], |c| &c.children[..]);
            for c in listed.iter().filter(|c| c.tag == "Coordinate") {
                if let Some(range) = c.child("range") {
                    let what = format!("coordinate {}", c.name);
                    coordinates.push((c.name.clone(), numbers::<2>(range, &what).map_err(bad)?));
                }
            }
        }
        Ok(Self {
            file: path.to_owned(),
            name: model.name.clone(),
            bodies,
            joints,
            coordinates,
        })
    }

    /// The range of a coordinate, if the model has it.
    pub(crate) fn coordinate_range(&self, name: &str) -> Option<[f64; 2]> {
        self.coordinates
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, range)| *range)
    }

    /// Which way a flexion–extension coordinate (a knee or hip angle) grows
    /// in flexion, from its range: joints flex far more than they
    /// hyperextend, so the end of the range that is farther from 0 is
    /// flexion (gait2354's knee: −120° to 10°; Rajagopal2016's walker knee:
    /// 0° to 120°; both hips: −30° to 120°). None when the model has no such
    /// coordinate or its range is symmetric.
    pub fn flexion(&self, coordinate: &str) -> Option<Flexion> {
        let [low, high] = self.coordinate_range(coordinate)?;
        match high.abs().partial_cmp(&low.abs())? {
            std::cmp::Ordering::Greater => Some(Flexion::Positive),
            std::cmp::Ordering::Less => Some(Flexion::Negative),
            std::cmp::Ordering::Equal => None,
        }
    }

    fn joint(j: &Element) -> Result<Joint, String> {
        let what = format!("joint {}", j.name);
        let frames: HashMap<&str, &Element> = j
            .child("frames")
            .map(|f| f.children.iter().map(|c| (c.name.as_str(), c)).collect())
            .unwrap_or_default();
        let frame = |socket: &str| -> Result<Frame, String> {
            let target = j
                .child(socket)
                .map(|s| s.text.trim())
                .ok_or_else(|| format!("{what} has no <{socket}>"))?;
            let body_path = |p: &str| p.rsplit('/').next().unwrap_or(p).to_owned();
            match frames.get(target) {
                Some(f) => Ok(Frame {
                    body: body_path(
                        f.child("socket_parent")
                            .map(|s| s.text.trim())
                            .ok_or_else(|| format!("{what}: frame {target} has no parent"))?,
                    ),
                    translation: Vector3::from(field::<3>(f, "translation", &what)?),
                    rotation: body_fixed_xyz(field::<3>(f, "orientation", &what)?),
                }),
                // A socket naming a body directly.
                None => Ok(Frame {
                    body: body_path(target),
                    translation: Vector3::zeros(),
                    rotation: Rotation3::identity(),
                }),
            }
        };
        let mut translation = Vector3::zeros();
        let mut rotation_at_zero = (0.0, String::new());
        if let Some(transform) = j.child("SpatialTransform") {
            for axis in &transform.children {
                let f = axis
                    .children
                    .iter()
                    .find(|c| c.name == "function" || c.tag.ends_with("Function"))
                    .or_else(|| {
                        axis.children
                            .iter()
                            .find(|c| c.tag != "coordinates" && c.tag != "axis")
                    })
                    .ok_or_else(|| format!("{what}: {} has no function", axis.name))?;
                let value = function_at_zero(f, &format!("{what}, {}", axis.name))?;
                let direction = Vector3::from(field::<3>(axis, "axis", &what)?);
                if axis.name.starts_with("rotation") {
                    if value.abs() > rotation_at_zero.0 {
                        rotation_at_zero = (value.abs(), axis.name.clone());
                    }
                } else {
                    translation += value * direction;
                }
            }
        }
        Ok(Joint {
            name: j.name.clone(),
            parent: frame("socket_parent_frame")?,
            child: frame("socket_child_frame")?,
            translation_at_zero: translation,
            rotation_at_zero,
        })
    }

    /// The joint, if the planar model can take it as unrotated in the
    /// default pose ([`ROTATION_TOLERANCE`]).
    fn unrotated(joint: &Joint) -> Result<&Joint, String> {
        let (angle, axis) = &joint.rotation_at_zero;
        if *angle > ROTATION_TOLERANCE {
            return Err(format!(
                "joint {}: {axis} is {angle} rad at coordinate 0, over the {ROTATION_TOLERANCE} rad the planar model can take as no rotation in the default pose; give the segments from the body mass or as values instead",
                joint.name
            ));
        }
        Ok(joint)
    }

    fn body(&self, name: &str) -> Result<&Body, String> {
        self.bodies
            .iter()
            .find(|b| b.name == name)
            .ok_or_else(|| format!("no body {name}"))
    }

    /// Where the child body's frame sits in the parent body's frame, in the
    /// default pose: parent offset, the joint's translation at 0, child
    /// offset undone.
    fn child_in_parent(joint: &Joint) -> (Vector3<f64>, Rotation3<f64>) {
        let p = &joint.parent;
        let c = &joint.child;
        let rotation = p.rotation * c.rotation.inverse();
        let origin =
            p.translation + p.rotation * joint.translation_at_zero - rotation * c.translation;
        (origin, rotation)
    }

    /// The knee model's segment values of one leg (`side` = "r" or "l").
    pub fn leg(&self, side: &str) -> Result<LegSegments, OsimError> {
        self.leg_inner(side).map_err(|message| OsimError::Model {
            file: self.file.clone(),
            message,
        })
    }

    fn leg_inner(&self, side: &str) -> Result<LegSegments, String> {
        let hip_name = format!("hip_{side}");
        let hip = self
            .joints
            .iter()
            .find(|j| j.name == hip_name)
            .ok_or_else(|| {
                format!(
                    "no joint {hip_name} (the joints are {})",
                    self.joints
                        .iter()
                        .map(|j| j.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
        let hip = Self::unrotated(hip)?;
        let thigh = self.body(&hip.child.body)?;
        // The knee: the joint below the thigh whose body has a joint below
        // it in turn (the ankle); others below the thigh, such as a
        // patellofemoral joint, end there and carry no segment of the leg.
        let has_joint_below = |body: &str| self.joints.iter().any(|j| j.parent.body == body);
        let knee = (self.joints.iter())
            .find(|j| j.parent.body == thigh.name && has_joint_below(&j.child.body))
            .ok_or_else(|| {
                format!(
                    "no joint below body {} with a joint below it (the knee, above the ankle)",
                    thigh.name
                )
            })?;
        let knee = Self::unrotated(knee)?;
        // The hip and knee joint centres in the thigh's frame.
        let hip_in_thigh = hip.child.translation;
        let (shank_origin, shank_rotation) = Self::child_in_parent(knee);
        let knee_in_thigh = shank_origin + shank_rotation * knee.child.translation;
        // Every body below the knee, placed in the shank's frame.
        let shank_name = knee.child.body.clone();
        let mut placed: Vec<(String, Vector3<f64>, Rotation3<f64>)> =
            vec![(shank_name.clone(), Vector3::zeros(), Rotation3::identity())];
        let mut k = 0;
        while k < placed.len() {
            let (parent, origin, rotation) = placed[k].clone();
            for j in self.joints.iter().filter(|j| j.parent.body == parent) {
                let j = Self::unrotated(j)?;
                let (o, r) = Self::child_in_parent(j);
                placed.push((j.child.body.clone(), origin + rotation * o, rotation * r));
            }
            k += 1;
        }
        let ankle = self
            .joints
            .iter()
            .find(|j| j.parent.body == shank_name)
            .ok_or_else(|| format!("no joint below body {shank_name}"))?;
        let knee_in_shank = knee.child.translation;
        let ankle_in_shank = ankle.parent.translation;
        // Planar values: positions in the x–y plane, inertia about z.
        let planar = |v: Vector3<f64>| nalgebra::Vector2::new(v.x, v.y);
        let thigh_axis = planar(knee_in_thigh - hip_in_thigh);
        let l1 = thigh_axis.norm();
        let r1 = planar(thigh.mass_center - hip_in_thigh).dot(&thigh_axis) / l1;
        let mut m2 = 0.0;
        let mut moment = Vector3::zeros();
        for (name, origin, rotation) in &placed {
            let b = self.body(name)?;
            m2 += b.mass;
            moment += b.mass * (origin + rotation * b.mass_center);
        }
        if m2 <= 0.0 {
            return Err(format!(
                "the bodies below the knee ({shank_name}, ...) have no mass"
            ));
        }
        let centre = moment / m2;
        let mut i2 = 0.0;
        for (name, origin, rotation) in &placed {
            let b = self.body(name)?;
            let r = rotation.matrix();
            let offset = planar(origin + rotation * b.mass_center - centre);
            i2 += (r * b.inertia * r.transpose())[(2, 2)] + b.mass * offset.norm_squared();
        }
        let shank_axis = planar(ankle_in_shank - knee_in_shank);
        let l2 = shank_axis.norm();
        let r2 = planar(centre - knee_in_shank).dot(&shank_axis) / l2;
        Ok(LegSegments {
            m1: thigh.mass,
            r1,
            i1: thigh.inertia[(2, 2)],
            l1,
            m2,
            r2,
            i2,
            l2,
            body_mass: self.bodies.iter().map(|b| b.mass).sum(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(text: &str) -> Element {
        parse_tree(text).unwrap()
    }

    #[test]
    fn functions_at_coordinate_zero() {
        let f = tree("<LinearFunction><coefficients>2 0.5</coefficients></LinearFunction>");
        assert_eq!(function_at_zero(&f.children[0], "t").unwrap(), 0.5);
        let f = tree(
            "<MultiplierFunction><function><SimmSpline><x>-1 1</x><y>0 2</y></SimmSpline></function><scale>3</scale></MultiplierFunction>",
        );
        assert_eq!(function_at_zero(&f.children[0], "t").unwrap(), 3.0);
        let f = tree("<Sine><amplitude>1</amplitude></Sine>");
        let err = function_at_zero(&f.children[0], "knee").unwrap_err();
        assert!(
            err.contains("Sine") && err.contains("not supported"),
            "{err}"
        );
    }

    #[test]
    fn frames_turn_in_opensims_body_fixed_order() {
        // X by 90°, then Z by 90° about the turned axes: x → y → z.
        let r = body_fixed_xyz([
            std::f64::consts::FRAC_PI_2,
            0.0,
            std::f64::consts::FRAC_PI_2,
        ]);
        let e = r * Vector3::x();
        assert!((e - Vector3::z()).norm() < 1e-12, "{e}");
    }
}
