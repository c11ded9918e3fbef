//! Kinect v2's joint vocabulary: the 25 joints in Microsoft's `JointType` order and the
//! per-joint `TrackingState`.

/// Joints per Kinect v2 body.
pub const JOINT_COUNT: usize = 25;

/// Kinect v2 joint names, indexed by [`JointType`] (Microsoft's `JointType` order).
pub const KINECT_JOINT_NAMES: [&str; JOINT_COUNT] = [
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
];

/// Kinect v2 joints, with Microsoft's `JointType` values (the index into a body's
/// joints).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum JointType {
    SpineBase = 0,
    SpineMid = 1,
    Neck = 2,
    Head = 3,
    ShoulderLeft = 4,
    ElbowLeft = 5,
    WristLeft = 6,
    HandLeft = 7,
    ShoulderRight = 8,
    ElbowRight = 9,
    WristRight = 10,
    HandRight = 11,
    HipLeft = 12,
    KneeLeft = 13,
    AnkleLeft = 14,
    FootLeft = 15,
    HipRight = 16,
    KneeRight = 17,
    AnkleRight = 18,
    FootRight = 19,
    SpineShoulder = 20,
    HandTipLeft = 21,
    ThumbLeft = 22,
    HandTipRight = 23,
    ThumbRight = 24,
}

impl JointType {
    /// Every joint, in index order.
    pub const ALL: [JointType; JOINT_COUNT] = {
        use JointType::*;
        [
            SpineBase,
            SpineMid,
            Neck,
            Head,
            ShoulderLeft,
            ElbowLeft,
            WristLeft,
            HandLeft,
            ShoulderRight,
            ElbowRight,
            WristRight,
            HandRight,
            HipLeft,
            KneeLeft,
            AnkleLeft,
            FootLeft,
            HipRight,
            KneeRight,
            AnkleRight,
            FootRight,
            SpineShoulder,
            HandTipLeft,
            ThumbLeft,
            HandTipRight,
            ThumbRight,
        ]
    };

    /// Index into a body's joints.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Microsoft's name for the joint (`"SpineBase"`).
    pub const fn name(self) -> &'static str {
        KINECT_JOINT_NAMES[self as usize]
    }

    /// The joint for an index, `None` past 24.
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    /// The joint for Microsoft's name, `None` if unknown.
    pub fn from_name(name: &str) -> Option<Self> {
        KINECT_JOINT_NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
    }
}

/// Kinect's per-joint tracking state, with Microsoft's `TrackingState` values.
#[repr(u32)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum TrackingState {
    /// Not seen and not estimated (the position is meaningless).
    #[default]
    NotTracked = 0,
    /// Not seen (occluded) but estimated from neighbouring joints.
    Inferred = 1,
    /// Seen.
    Tracked = 2,
}

impl TrackingState {
    /// The state for Microsoft's value, `None` if unknown.
    pub const fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::NotTracked),
            1 => Some(Self::Inferred),
            2 => Some(Self::Tracked),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_indices_and_states_round_trip() {
        for (i, j) in JointType::ALL.iter().enumerate() {
            assert_eq!(j.index(), i);
            assert_eq!(JointType::from_index(i), Some(*j));
            assert_eq!(JointType::from_name(j.name()), Some(*j));
        }
        assert_eq!(JointType::from_index(25), None);
        assert_eq!(JointType::from_name("Tail"), None);
        assert_eq!(JointType::ThumbRight.name(), "ThumbRight");
        for s in [
            TrackingState::NotTracked,
            TrackingState::Inferred,
            TrackingState::Tracked,
        ] {
            assert_eq!(TrackingState::from_u32(s as u32), Some(s));
        }
        assert_eq!(TrackingState::from_u32(3), None);
    }
}
