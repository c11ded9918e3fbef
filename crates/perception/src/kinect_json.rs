//! The usual Kinect v2 JSON shape, parsed strictly into a [`BodyFrame`] and written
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

use super::body_frame::BodyFrame;
use super::kinect_json_de::parse_into;
use core::fmt::Write as _;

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

/// Time stamp a frame carried, if any.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct KinectFrameInfo {
    /// `stamp_ns`, or `timestamp` converted from s, ns.
    pub stamp_ns: Option<u64>,
}

pub(super) fn invalid(path: impl Into<String>, problem: impl Into<String>) -> KinectJsonError {
    KinectJsonError::Invalid {
        path: path.into(),
        problem: problem.into(),
    }
}

/// Parses one Kinect JSON frame into `out` (its `stamp_ns` left for the caller: the
/// frame's own is in the returned info). On error `out` is left empty but valid.
///
/// Allocation-free on success: the JSON is walked once by seeded visitors that write
/// each joint straight into its slot of `out` (no intermediate `Vec`s), so the
/// ingress's per-frame cost is the number parsing itself.
pub fn parse_kinect_frame(
    text: &str,
    out: &mut BodyFrame,
) -> Result<KinectFrameInfo, KinectJsonError> {
    let empty = BodyFrame {
        stamp_ns: out.stamp_ns,
        ..BodyFrame::default()
    };
    *out = empty;
    let result = parse_into(text, out);
    if result.is_err() {
        *out = empty;
    }
    result
}

/// serde_json appends " at line L column C"; the position is in the error's fields.
pub(super) fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// Writes `s` in the Kinect JSON shape (all `body_count` bodies, 25 joints each, with
/// `trackingState` as a number and `stamp_ns`) into `out`, which is cleared first. The
/// parser reads it back to the identical `BodyFrame`.
pub fn write_kinect_frame(s: &BodyFrame, out: &mut String) {
    out.clear();
    // Writing to a String cannot fail.
    let _ = write!(out, "{{\"stamp_ns\":{},\"bodies\":[", s.stamp_ns);
    for (b, body) in s.bodies().iter().enumerate() {
        if b > 0 {
            out.push(',');
        }
        let _ = write!(
            out,
            "{{\"trackingId\":{},\"tracked\":{},\"joints\":[",
            body.tracking_id, body.tracked
        );
        for (j, joint) in body.joints.iter().enumerate() {
            if j > 0 {
                out.push(',');
            }
            let (p, q) = (joint.position, joint.orientation);
            let _ = write!(
                out,
                "{{\"cameraX\":{},\"cameraY\":{},\"cameraZ\":{},\"orientationX\":{},\"orientationY\":{},\"orientationZ\":{},\"orientationW\":{},\"trackingState\":{}}}",
                p.x, p.y, p.z, q.x, q.y, q.z, q.w, joint.tracking as u32
            );
        }
        out.push_str("]}");
    }
    out.push_str("]}");
}

#[cfg(test)]
#[path = "kinect_json_tests.rs"]
mod tests;
