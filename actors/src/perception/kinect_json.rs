//! The usual Kinect v2 JSON shape, parsed strictly into a [`Skeleton`] and written
//! back:
//!
//! ```json
//! {"stamp_ns": 123, "bodies": [{"trackingId": 72057594037927936, "tracked": true,
//!   "joints": [{"cameraX": 0.1, "cameraY": 0.2, "cameraZ": 2.0,
//!               "orientationX": 0, "orientationY": 0, "orientationZ": 0, "orientationW": 1,
//!               "trackingState": 2}, ... 25 joints in JointType order]}]}
//! ```
//!
//! Accepted variants: `trackingId` as a number or a decimal string (JavaScript cannot
//! hold 64-bit ids); `isTracked` for `tracked`; `trackingState` as 0/1/2 or
//! `"NotTracked"`/`"Inferred"`/`"Tracked"`, and absent means Tracked (exporters that
//! write only tracked joints omit it); the four `orientation*` keys all present or all
//! absent (absent = zeros, Kinect's "no orientation"); an optional `jointType` (index
//! or name) that must match the joint's position; an untracked body may omit `joints`.
//! `stamp_ns` (ns) or `timestamp` (s) are optional. Other keys are ignored.
//!
//! Refused, with the place named (`1:17: ...` for syntax, `bodies[0].joints[3]
//! (Head).cameraZ: ...` for content): malformed JSON, wrong types, more than 6 bodies,
//! other than 25 joints, missing or null coordinates (NaN and infinity become null in
//! JavaScript; Python's `NaN` literal is a syntax error), coordinates beyond 10 m, and
//! orientation components beyond 1.

use ambit_schemas::{
    Frame, JOINT_COUNT, JointType, KINECT_JOINT_NAMES, MAX_BODIES, Quatf, Skeleton, TrackingState,
    Vec3f,
};
use core::fmt::{self, Write as _};
use serde::Deserialize;
use serde::de::{self, Deserializer, Visitor};

/// Largest |coordinate| accepted, m (Kinect v2 sees at most 4.5 m away).
pub const MAX_COORDINATE: f64 = 10.0;

/// Why a Kinect JSON frame was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinectJsonError {
    /// Not JSON, or a value of the wrong type, at `line:column` of the text.
    #[error("{line}:{column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser expected.
        message: String,
    },
    /// Well-formed JSON whose content is wrong, at `path`.
    #[error("{path}: {problem}")]
    Invalid {
        /// Where, e.g. `bodies[0].joints[3] (Head).cameraZ`.
        path: String,
        /// What is wrong and what to send instead.
        problem: String,
    },
}

impl KinectJsonError {
    /// A short machine-friendly reason (`syntax`, `missing_joint`, `non_finite`, ...),
    /// for error counters.
    pub fn reason(&self) -> &'static str {
        match self {
            Self::Syntax { .. } => "syntax",
            Self::Invalid { problem, .. } if problem.starts_with("expected 25 joints") => {
                "missing_joint"
            }
            Self::Invalid { problem, .. } if problem.starts_with("missing or null") => "non_finite",
            Self::Invalid { problem, .. }
                if problem.starts_with("is ") && problem.contains("outside") =>
            {
                "out_of_range"
            }
            Self::Invalid { .. } => "invalid",
        }
    }
}

#[derive(Deserialize)]
struct FrameJson {
    bodies: Vec<BodyJson>,
    #[serde(default)]
    stamp_ns: Option<u64>,
    #[serde(default)]
    timestamp: Option<f64>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct BodyJson {
    #[serde(default, deserialize_with = "tracking_id")]
    tracking_id: Option<u64>,
    #[serde(default, alias = "isTracked")]
    tracked: Option<bool>,
    #[serde(default)]
    joints: Option<Vec<JointJson>>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct JointJson {
    camera_x: Option<f64>,
    camera_y: Option<f64>,
    camera_z: Option<f64>,
    orientation_x: Option<f64>,
    orientation_y: Option<f64>,
    orientation_z: Option<f64>,
    orientation_w: Option<f64>,
    #[serde(default, deserialize_with = "tracking_state")]
    tracking_state: Option<TrackingState>,
    #[serde(default, deserialize_with = "joint_type")]
    joint_type: Option<JointType>,
}

/// A number or a decimal string.
fn tracking_id<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u64>, D::Error> {
    struct V;
    impl Visitor<'_> for V {
        type Value = Option<u64>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a non-negative integer trackingId, or one in a decimal string")
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
            Ok(Some(v))
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
            v.parse()
                .map(Some)
                .map_err(|_| E::invalid_value(de::Unexpected::Str(v), &self))
        }
        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }
    }
    d.deserialize_any(V)
}

/// 0/1/2 or the state's name.
fn tracking_state<'de, D: Deserializer<'de>>(d: D) -> Result<Option<TrackingState>, D::Error> {
    struct V;
    impl Visitor<'_> for V {
        type Value = Option<TrackingState>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("trackingState 0, 1, 2 or \"NotTracked\", \"Inferred\", \"Tracked\"")
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
            u32::try_from(v)
                .ok()
                .and_then(TrackingState::from_u32)
                .map(Some)
                .ok_or_else(|| E::invalid_value(de::Unexpected::Unsigned(v), &self))
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
            Err(E::invalid_value(de::Unexpected::Signed(v), &self))
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
            match v {
                "NotTracked" => Ok(Some(TrackingState::NotTracked)),
                "Inferred" => Ok(Some(TrackingState::Inferred)),
                "Tracked" => Ok(Some(TrackingState::Tracked)),
                _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
            }
        }
    }
    d.deserialize_any(V)
}

/// An index 0..25 or Microsoft's joint name.
fn joint_type<'de, D: Deserializer<'de>>(d: D) -> Result<Option<JointType>, D::Error> {
    struct V;
    impl Visitor<'_> for V {
        type Value = Option<JointType>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("jointType 0..=24 or a Kinect joint name such as \"SpineBase\"")
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
            JointType::from_index(v as usize)
                .map(Some)
                .ok_or_else(|| E::invalid_value(de::Unexpected::Unsigned(v), &self))
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
            JointType::from_name(v)
                .map(Some)
                .ok_or_else(|| E::invalid_value(de::Unexpected::Str(v), &self))
        }
    }
    d.deserialize_any(V)
}

/// Time stamp a frame carried, if any.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct KinectFrameInfo {
    /// `stamp_ns`, or `timestamp` converted from s, ns.
    pub stamp_ns: Option<u64>,
}

fn invalid(path: impl Into<String>, problem: impl Into<String>) -> KinectJsonError {
    KinectJsonError::Invalid {
        path: path.into(),
        problem: problem.into(),
    }
}

/// Parses one Kinect JSON frame into `out` (its header's `frame` set to Kinect; `seq`
/// and `stamp_ns` left for the caller). On error `out` is left zeroed-but-valid.
pub fn parse_kinect_frame(
    text: &str,
    out: &mut Skeleton,
) -> Result<KinectFrameInfo, KinectJsonError> {
    let header = out.header;
    *out = Skeleton {
        header,
        ..Skeleton::default()
    };
    out.header.frame = Frame::Kinect as u32;
    let frame: FrameJson = serde_json::from_str(text).map_err(|e| KinectJsonError::Syntax {
        line: e.line(),
        column: e.column(),
        message: strip_position(&e.to_string()),
    })?;
    if frame.bodies.len() > MAX_BODIES {
        return Err(invalid(
            "bodies",
            format!(
                "has {} bodies, a Kinect v2 tracks at most 6",
                frame.bodies.len()
            ),
        ));
    }
    let stamp_ns = match (frame.stamp_ns, frame.timestamp) {
        (Some(ns), _) => Some(ns),
        (None, Some(t)) if t.is_finite() && t >= 0.0 => Some((t * 1e9).round() as u64),
        (None, Some(t)) => return Err(invalid("timestamp", format!("is {t}: send seconds >= 0"))),
        (None, None) => None,
    };
    for (b, body) in frame.bodies.iter().enumerate() {
        let slot = &mut out.bodies[b];
        let tracked = body.tracked.unwrap_or(body.joints.is_some());
        slot.tracked = u32::from(tracked);
        slot.tracking_id = body.tracking_id.unwrap_or(0);
        let Some(joints) = &body.joints else {
            if tracked {
                return Err(invalid(
                    format!("bodies[{b}].joints"),
                    "missing: a tracked body needs its 25 joints",
                ));
            }
            continue;
        };
        if joints.len() != JOINT_COUNT {
            return Err(invalid(
                format!("bodies[{b}].joints"),
                format!(
                    "expected 25 joints in Kinect JointType order (SpineBase .. ThumbRight), got {}",
                    joints.len()
                ),
            ));
        }
        for (j, joint) in joints.iter().enumerate() {
            let at =
                |key: &str| format!("bodies[{b}].joints[{j}] ({}).{key}", KINECT_JOINT_NAMES[j]);
            if let Some(t) = joint.joint_type
                && t.index() != j
            {
                return Err(invalid(
                    at("jointType"),
                    format!(
                        "is {} but this is position {j}: list joints in JointType order",
                        t.name()
                    ),
                ));
            }
            let coord = |v: Option<f64>, key: &str| -> Result<f32, KinectJsonError> {
                let v = v.ok_or_else(|| invalid(at(key), "missing or null (NaN and infinity become null in JSON): send a finite number, m"))?;
                if v.abs() > MAX_COORDINATE {
                    return Err(invalid(
                        at(key),
                        format!("is {v}, outside +-{MAX_COORDINATE} m (Kinect v2 sees 0.5-4.5 m)"),
                    ));
                }
                Ok(v as f32)
            };
            let position = Vec3f::new(
                coord(joint.camera_x, "cameraX")?,
                coord(joint.camera_y, "cameraY")?,
                coord(joint.camera_z, "cameraZ")?,
            );
            let o = [
                joint.orientation_x,
                joint.orientation_y,
                joint.orientation_z,
                joint.orientation_w,
            ];
            let orientation = match o.iter().filter(|c| c.is_some()).count() {
                0 => Quatf::default(),
                4 => {
                    let mut q = [0f32; 4];
                    for (k, (c, key)) in o
                        .iter()
                        .zip([
                            "orientationX",
                            "orientationY",
                            "orientationZ",
                            "orientationW",
                        ])
                        .enumerate()
                    {
                        let v = c.unwrap_or_default();
                        if v.abs() > 1.0001 {
                            return Err(invalid(
                                at(key),
                                format!("is {v}, outside [-1, 1]: send a unit quaternion"),
                            ));
                        }
                        q[k] = v as f32;
                    }
                    Quatf::new(q[0], q[1], q[2], q[3])
                }
                _ => {
                    let key = [
                        "orientationX",
                        "orientationY",
                        "orientationZ",
                        "orientationW",
                    ][o.iter().position(Option::is_none).unwrap_or(0)];
                    return Err(invalid(
                        at(key),
                        "missing or null: send all four orientation components or none",
                    ));
                }
            };
            let state = joint.tracking_state.unwrap_or(TrackingState::Tracked);
            slot.joints[j] = ambit_schemas::Joint {
                position,
                orientation,
                tracking: state as u32,
            };
        }
    }
    out.body_count = frame.bodies.len() as u32;
    Ok(KinectFrameInfo { stamp_ns })
}

/// serde_json appends " at line L column C"; the position is in the error's fields.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// Writes `s` in the Kinect JSON shape (all `body_count` bodies, 25 joints each, with
/// `trackingState` as a number and `stamp_ns` from the header) into `out`, which is
/// cleared first. The parser reads it back to the identical `Skeleton`.
pub fn write_kinect_frame(s: &Skeleton, out: &mut String) {
    out.clear();
    // Writing to a String cannot fail.
    let _ = write!(out, "{{\"stamp_ns\":{},\"bodies\":[", s.header.stamp_ns);
    for (b, body) in s.bodies().iter().enumerate() {
        if b > 0 {
            out.push(',');
        }
        let _ = write!(
            out,
            "{{\"trackingId\":{},\"tracked\":{},\"joints\":[",
            body.tracking_id,
            body.is_tracked()
        );
        for (j, joint) in body.joints.iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            let (p, q) = (joint.position, joint.orientation);
            let _ = write!(
                out,
                "{{\"cameraX\":{},\"cameraY\":{},\"cameraZ\":{},\"orientationX\":{},\"orientationY\":{},\"orientationZ\":{},\"orientationW\":{},\"trackingState\":{}}}",
                p.x, p.y, p.z, q.x, q.y, q.z, q.w, joint.tracking
            );
        }
        out.push_str("]}");
    }
    out.push_str("]}");
}

#[cfg(test)]
#[path = "kinect_json_tests.rs"]
mod tests;
