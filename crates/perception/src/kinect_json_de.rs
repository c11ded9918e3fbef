//! The serde plumbing behind [`super::kinect_json::parse_kinect_frame`]: seeded
//! visitors that walk a Kinect JSON frame once and write every joint straight into its
//! slot of a [`BodyFrame`], so a valid frame costs no allocation.
//!
//! Syntax and type errors come from serde_json (with line and column); content errors
//! (a null coordinate, 24 joints, ...) are kept aside while the walk continues, so a
//! syntax error anywhere still wins, and the first content error in document order is
//! reported, checked in the same order as the rules in [`super::kinect_json`]:
//! more than 6 bodies, then a bad `timestamp`, then per body its joint count, then its
//! joints.

use super::body_frame::{BodyFrame, MAX_BODIES, TrackedBody, TrackedJoint};
use super::joint_type::{JOINT_COUNT, JointType, KINECT_JOINT_NAMES, TrackingState};
use super::kinect_json::{
    KinectFrameInfo, KinectJsonError, MAX_COORDINATE, invalid, strip_position,
};
use ambit_geom::glam::{Quat, Vec3};
use core::fmt;
use serde::Deserialize;
use serde::de::{self, DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};

/// Walks `text` into `out` (already zeroed by the caller).
pub(super) fn parse_into(
    text: &str,
    out: &mut BodyFrame,
) -> Result<KinectFrameInfo, KinectJsonError> {
    let mut content = None;
    let mut de = serde_json::Deserializer::from_str(text);
    let parsed = FrameSeed {
        out,
        content: &mut content,
    }
    .deserialize(&mut de)
    .and_then(|info| de.end().map(|()| info));
    let info = parsed.map_err(|e| KinectJsonError::Syntax {
        line: e.line(),
        column: e.column(),
        message: strip_position(&e.to_string()),
    })?;
    match content {
        Some(e) => Err(e),
        None => Ok(info),
    }
}

/// Keeps the first content error.
fn keep(slot: &mut Option<KinectJsonError>, e: KinectJsonError) {
    if slot.is_none() {
        *slot = Some(e);
    }
}

#[derive(Deserialize)]
#[serde(field_identifier, rename_all = "snake_case")]
enum FrameKey {
    Bodies,
    StampNs,
    Timestamp,
    #[serde(other)]
    Other,
}

struct FrameSeed<'a> {
    out: &'a mut BodyFrame,
    content: &'a mut Option<KinectJsonError>,
}

impl<'de> DeserializeSeed<'de> for FrameSeed<'_> {
    type Value = KinectFrameInfo;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for FrameSeed<'_> {
    type Value = KinectFrameInfo;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a Kinect frame object {\"bodies\": [...]}")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut bodies: Option<(usize, Option<KinectJsonError>)> = None;
        let (mut stamp_ns, mut timestamp) = (None::<Option<u64>>, None::<Option<f64>>);
        while let Some(key) = map.next_key::<FrameKey>()? {
            match key {
                FrameKey::Bodies if bodies.is_some() => {
                    return Err(de::Error::duplicate_field("bodies"));
                }
                FrameKey::Bodies => {
                    let mut first = None;
                    let n = map.next_value_seed(BodiesSeed {
                        out: self.out,
                        content: &mut first,
                    })?;
                    bodies = Some((n, first));
                }
                FrameKey::StampNs if stamp_ns.is_some() => {
                    return Err(de::Error::duplicate_field("stamp_ns"));
                }
                FrameKey::StampNs => stamp_ns = Some(map.next_value()?),
                FrameKey::Timestamp if timestamp.is_some() => {
                    return Err(de::Error::duplicate_field("timestamp"));
                }
                FrameKey::Timestamp => timestamp = Some(map.next_value()?),
                FrameKey::Other => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        let (n, body_error) = bodies.ok_or_else(|| de::Error::missing_field("bodies"))?;
        if n > MAX_BODIES {
            keep(
                self.content,
                invalid(
                    "bodies",
                    format!("has {n} bodies, a Kinect v2 tracks at most 6"),
                ),
            );
        }
        let stamp_ns = match (stamp_ns.flatten(), timestamp.flatten()) {
            (Some(ns), _) => Some(ns),
            (None, Some(t)) if t.is_finite() && t >= 0.0 => Some((t * 1e9).round() as u64),
            (None, Some(t)) => {
                keep(
                    self.content,
                    invalid("timestamp", format!("is {t}: send seconds >= 0")),
                );
                None
            }
            (None, None) => None,
        };
        if let Some(e) = body_error {
            keep(self.content, e);
        }
        self.out.body_count = n.min(MAX_BODIES);
        Ok(KinectFrameInfo { stamp_ns })
    }
}

/// The `bodies` array; returns how many it held (also past 6) and its first error.
struct BodiesSeed<'a> {
    out: &'a mut BodyFrame,
    content: &'a mut Option<KinectJsonError>,
}

impl<'de> DeserializeSeed<'de> for BodiesSeed<'_> {
    type Value = usize;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for BodiesSeed<'_> {
    type Value = usize;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a sequence of Kinect bodies")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<usize, A::Error> {
        let mut n = 0;
        // Bodies past the sixth are walked (for syntax) into a scratch slot, unreported:
        // the body count error wins.
        let mut scratch = None::<Box<TrackedBody>>;
        loop {
            let slot = match self.out.bodies.get_mut(n) {
                Some(s) => s,
                None => scratch.get_or_insert_with(Box::default),
            };
            let seed = BodySeed {
                index: n,
                slot,
                content: &mut *self.content,
            };
            if seq.next_element_seed(seed)?.is_none() {
                return Ok(n);
            }
            n += 1;
        }
    }
}

#[derive(Deserialize)]
#[serde(field_identifier)]
enum BodyKey {
    #[serde(rename = "trackingId")]
    TrackingId,
    #[serde(alias = "isTracked")]
    #[serde(rename = "tracked")]
    Tracked,
    #[serde(rename = "joints")]
    Joints,
    #[serde(other)]
    Other,
}

/// `trackingId`: a number, or a decimal string (JavaScript cannot hold 64-bit ids).
struct TrackingId(Option<u64>);

impl<'de> Deserialize<'de> for TrackingId {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = TrackingId;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a non-negative integer trackingId, or one in a decimal string")
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(TrackingId(Some(v)))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                v.parse()
                    .map(|v| TrackingId(Some(v)))
                    .map_err(|_| E::invalid_value(de::Unexpected::Str(v), &self))
            }
            fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
                Ok(TrackingId(None))
            }
        }
        d.deserialize_any(V)
    }
}

struct BodySeed<'a> {
    index: usize,
    slot: &'a mut TrackedBody,
    content: &'a mut Option<KinectJsonError>,
}

impl<'de> DeserializeSeed<'de> for BodySeed<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for BodySeed<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a Kinect body object {\"trackingId\", \"tracked\", \"joints\"}")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let b = self.index;
        let mut tracking_id = None::<TrackingId>;
        let mut tracked = None::<Option<bool>>;
        let mut joints = None::<Option<(usize, Option<KinectJsonError>)>>;
        while let Some(key) = map.next_key::<BodyKey>()? {
            match key {
                BodyKey::TrackingId if tracking_id.is_some() => {
                    return Err(de::Error::duplicate_field("trackingId"));
                }
                BodyKey::TrackingId => tracking_id = Some(map.next_value()?),
                BodyKey::Tracked if tracked.is_some() => {
                    return Err(de::Error::duplicate_field("tracked"));
                }
                BodyKey::Tracked => tracked = Some(map.next_value()?),
                BodyKey::Joints if joints.is_some() => {
                    return Err(de::Error::duplicate_field("joints"));
                }
                BodyKey::Joints => {
                    joints = Some(map.next_value_seed(JointsSeed {
                        body: b,
                        joints: &mut self.slot.joints,
                    })?);
                }
                BodyKey::Other => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        let joints = joints.flatten();
        let is_tracked = tracked.flatten().unwrap_or(joints.is_some());
        self.slot.tracked = is_tracked;
        self.slot.tracking_id = tracking_id.and_then(|t| t.0).unwrap_or(0);
        match joints {
            None if is_tracked => keep(
                self.content,
                invalid(
                    format!("bodies[{b}].joints"),
                    "missing: a tracked body needs its 25 joints",
                ),
            ),
            None => {}
            Some((n, _)) if n != JOINT_COUNT => keep(
                self.content,
                invalid(
                    format!("bodies[{b}].joints"),
                    format!(
                        "expected 25 joints in Kinect JointType order (SpineBase .. ThumbRight), got {n}"
                    ),
                ),
            ),
            Some((_, Some(e))) => keep(self.content, e),
            Some((_, None)) => {}
        }
        Ok(())
    }
}

/// `joints` (null means absent): returns how many it held and the first joint error.
struct JointsSeed<'a> {
    body: usize,
    joints: &'a mut [TrackedJoint; JOINT_COUNT],
}

impl<'de> DeserializeSeed<'de> for JointsSeed<'_> {
    type Value = Option<(usize, Option<KinectJsonError>)>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_option(self)
    }
}

impl<'de> Visitor<'de> for JointsSeed<'_> {
    type Value = Option<(usize, Option<KinectJsonError>)>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a sequence of 25 Kinect joints")
    }
    fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
        Ok(None)
    }
    fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
        Ok(None)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(self)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let (mut n, mut first) = (0, None);
        while let Some(joint) = seq.next_element::<JointJson>()? {
            if let Some(slot) = self.joints.get_mut(n) {
                match check_joint(&joint, self.body, n) {
                    Ok(j) => *slot = j,
                    Err(e) => keep(&mut first, e),
                }
            }
            n += 1;
        }
        Ok(Some((n, first)))
    }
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

const ORIENTATION_KEYS: [&str; 4] = [
    "orientationX",
    "orientationY",
    "orientationZ",
    "orientationW",
];

/// The content rules of one joint at `bodies[b].joints[j]`.
fn check_joint(joint: &JointJson, b: usize, j: usize) -> Result<TrackedJoint, KinectJsonError> {
    let at = |key: &str| format!("bodies[{b}].joints[{j}] ({}).{key}", KINECT_JOINT_NAMES[j]);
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
        let v = v.ok_or_else(|| {
            invalid(
                at(key),
                "missing or null (NaN and infinity become null in JSON): send a finite number, m",
            )
        })?;
        if v.abs() > MAX_COORDINATE {
            return Err(invalid(
                at(key),
                format!("is {v}, outside +-{MAX_COORDINATE} m (Kinect v2 sees 0.5-4.5 m)"),
            ));
        }
        Ok(v as f32)
    };
    let position = Vec3::new(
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
        0 => TrackedJoint::NO_ORIENTATION,
        4 => {
            let mut q = [0f32; 4];
            for (k, (c, key)) in o.iter().zip(ORIENTATION_KEYS).enumerate() {
                let v = c.unwrap_or_default();
                if v.abs() > 1.0001 {
                    return Err(invalid(
                        at(key),
                        format!("is {v}, outside [-1, 1]: send a unit quaternion"),
                    ));
                }
                q[k] = v as f32;
            }
            Quat::from_xyzw(q[0], q[1], q[2], q[3])
        }
        _ => {
            let key = ORIENTATION_KEYS[o.iter().position(Option::is_none).unwrap_or(0)];
            return Err(invalid(
                at(key),
                "missing or null: send all four orientation components or none",
            ));
        }
    };
    Ok(TrackedJoint {
        position,
        orientation,
        tracking: joint.tracking_state.unwrap_or(TrackingState::Tracked),
    })
}
