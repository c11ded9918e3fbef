//! A kinematic human body: segment lengths in realistic proportions of the stature
//! (Drillis & Contini's anthropometric ratios, as tabulated by Winter) and forward
//! kinematics from a few posture angles to Kinect v2's 25 joints.

use super::joint_type::{JOINT_COUNT, JointType as J};
use ambit_geom::Frame3;
use ambit_geom::glam::{DQuat, DVec3};

/// Segment lengths and offsets of one person, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyProportions {
    /// Stature, m.
    pub height: f64,
    /// Ground to hip joint (SpineBase height when standing), m: 0.530 H.
    pub pelvis_height: f64,
    /// SpineBase to SpineMid, m.
    pub lower_spine: f64,
    /// SpineMid to SpineShoulder, m.
    pub upper_spine: f64,
    /// SpineShoulder to Neck, m.
    pub neck: f64,
    /// Neck to head centre, m.
    pub head: f64,
    /// Half the shoulder width (SpineShoulder to each shoulder joint), m: 0.129 H.
    pub half_shoulder_width: f64,
    /// Half the hip width (SpineBase to each hip joint), m.
    pub half_hip_width: f64,
    /// Upper arm, m: 0.186 H.
    pub upper_arm: f64,
    /// Forearm, m: 0.146 H.
    pub forearm: f64,
    /// Wrist to hand centre (Kinect's Hand joint), m.
    pub palm: f64,
    /// Wrist to finger tips, m: 0.108 H.
    pub hand: f64,
    /// Thigh, m: 0.245 H.
    pub thigh: f64,
    /// Shank, m: 0.246 H.
    pub shank: f64,
    /// Ground to ankle joint, m: 0.039 H.
    pub ankle_height: f64,
    /// Ankle to Kinect's Foot joint (ball of the foot), horizontally, m.
    pub foot: f64,
}

impl BodyProportions {
    /// Proportions of a person of stature `height` m.
    pub fn from_height(height: f64) -> Self {
        let h = height;
        Self {
            height: h,
            pelvis_height: 0.530 * h,
            lower_spine: 0.100 * h,
            upper_spine: 0.188 * h,
            neck: 0.040 * h,
            head: 0.060 * h,
            half_shoulder_width: 0.129 * h,
            half_hip_width: 0.051 * h,
            upper_arm: 0.186 * h,
            forearm: 0.146 * h,
            palm: 0.045 * h,
            hand: 0.108 * h,
            thigh: 0.245 * h,
            shank: 0.246 * h,
            ankle_height: 0.039 * h,
            foot: 0.100 * h,
        }
    }

    /// SpineBase to SpineShoulder, m.
    pub fn torso(&self) -> f64 {
        self.lower_spine + self.upper_spine
    }
}

/// One arm's posture, rad.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ArmPose {
    /// Shoulder flexion: raise forward (0 = hanging, pi/2 = pointing ahead).
    pub flexion: f64,
    /// Shoulder abduction: raise sideways, outward positive.
    pub abduction: f64,
    /// Elbow flexion: forearm curls forward/up relative to the upper arm.
    pub elbow: f64,
}

/// One leg's posture, rad.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LegPose {
    /// Hip flexion: thigh forward positive.
    pub hip: f64,
    /// Knee flexion: shank backward relative to the thigh, >= 0.
    pub knee: f64,
}

/// A whole-body posture and where the person stands.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyPose {
    /// Ground position (map x, y), m.
    pub position: [f64; 2],
    /// Direction the person faces, rad about +z from map +x.
    pub heading: f64,
    /// Pelvis shift in the person's frame (x forward, y left), m: the hula-hoop motion.
    pub pelvis_shift: [f64; 2],
    /// Torso lean forward, rad (about the person's left axis).
    pub torso_pitch: f64,
    /// Torso lean to the left, rad.
    pub torso_roll: f64,
    /// Left arm.
    pub left_arm: ArmPose,
    /// Right arm.
    pub right_arm: ArmPose,
    /// Left leg.
    pub left_leg: LegPose,
    /// Right leg.
    pub right_leg: LegPose,
}

/// The 25 joints of a posed body in the map frame (x forward, y left, z up), m, with
/// Kinect-style absolute orientations (y axis along the bone to the child joint, z axis
/// toward the person's front; leaf joints have none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosedBody {
    /// Joint positions, [`J`] (`JointType`) order, m.
    pub positions: [DVec3; JOINT_COUNT],
    /// Joint orientations (unit quaternions, joint axes in the map); `None` for the leaf
    /// joints (Head, hand tips, thumbs, feet).
    pub orientations: [Option<DQuat>; JOINT_COUNT],
}

/// The child whose direction gives a joint's bone axis (Kinect's hierarchy).
const fn child(j: usize) -> Option<usize> {
    let c = match j {
        0 => J::SpineMid,
        1 => J::SpineShoulder,
        20 => J::Neck,
        2 => J::Head,
        4 => J::ElbowLeft,
        5 => J::WristLeft,
        6 => J::HandLeft,
        7 => J::HandTipLeft,
        8 => J::ElbowRight,
        9 => J::WristRight,
        10 => J::HandRight,
        11 => J::HandTipRight,
        12 => J::KneeLeft,
        13 => J::AnkleLeft,
        14 => J::FootLeft,
        16 => J::KneeRight,
        17 => J::AnkleRight,
        18 => J::FootRight,
        _ => return None,
    };
    Some(c as usize)
}

fn rot_x(a: f64) -> DQuat {
    Frame3::rotation_x(a).rotation
}
fn rot_y(a: f64) -> DQuat {
    Frame3::rotation_y(a).rotation
}

/// Forward kinematics: the posture's 25 joints in the map frame.
///
/// The pelvis height follows from the legs, so that the lower ankle stays at ankle
/// height (feet on the ground while walking or crouching).
pub fn pose_body(p: &BodyProportions, pose: &BodyPose) -> PosedBody {
    let down = DVec3::new(0.0, 0.0, -1.0);
    let mut local = [DVec3::ZERO; JOINT_COUNT];
    let set = |local: &mut [DVec3; JOINT_COUNT], j: J, v: DVec3| local[j as usize] = v;

    // Legs first, relative to a pelvis at the origin, to find the pelvis height.
    let pelvis_xy = DVec3::new(pose.pelvis_shift[0], pose.pelvis_shift[1], 0.0);
    let mut leg = |side: f64, l: &LegPose, hip_j: J, knee_j: J, ankle_j: J, foot_j: J| {
        let hip = pelvis_xy + DVec3::new(0.0, side * p.half_hip_width, -0.02 * p.height);
        let knee = hip + rot_y(-l.hip) * down * p.thigh;
        let ankle = knee + rot_y(-(l.hip - l.knee)) * down * p.shank;
        let foot = ankle + DVec3::new(p.foot, 0.0, -0.5 * p.ankle_height);
        set(&mut local, hip_j, hip);
        set(&mut local, knee_j, knee);
        set(&mut local, ankle_j, ankle);
        set(&mut local, foot_j, foot);
    };
    leg(
        1.0,
        &pose.left_leg,
        J::HipLeft,
        J::KneeLeft,
        J::AnkleLeft,
        J::FootLeft,
    );
    leg(
        -1.0,
        &pose.right_leg,
        J::HipRight,
        J::KneeRight,
        J::AnkleRight,
        J::FootRight,
    );
    let lowest_ankle = local[J::AnkleLeft as usize]
        .z
        .min(local[J::AnkleRight as usize].z);
    let lift = DVec3::new(0.0, 0.0, p.ankle_height - lowest_ankle);
    for j in [
        J::HipLeft,
        J::KneeLeft,
        J::AnkleLeft,
        J::FootLeft,
        J::HipRight,
        J::KneeRight,
        J::AnkleRight,
        J::FootRight,
    ] {
        local[j as usize] += lift;
    }
    let base = pelvis_xy + lift;

    // Torso, leaning about the pelvis.
    let torso = rot_x(-pose.torso_roll) * rot_y(pose.torso_pitch);
    let up = DVec3::new(0.0, 0.0, 1.0);
    let spine_mid = base + torso * up * p.lower_spine;
    let spine_shoulder = base + torso * up * p.torso();
    let neck = spine_shoulder + torso * up * p.neck;
    let head = neck + torso * up * p.head;
    set(&mut local, J::SpineBase, base);
    set(&mut local, J::SpineMid, spine_mid);
    set(&mut local, J::SpineShoulder, spine_shoulder);
    set(&mut local, J::Neck, neck);
    set(&mut local, J::Head, head);

    // Arms, in the torso frame.
    let mut arm = |side: f64, a: &ArmPose, js: [J; 6]| {
        let shoulder = spine_shoulder
            + torso * DVec3::new(0.0, side * p.half_shoulder_width, -0.01 * p.height);
        let out = rot_x(side * a.abduction);
        let upper = torso * out * rot_y(-a.flexion) * down;
        let fore = torso * out * rot_y(-(a.flexion + a.elbow)) * down;
        let elbow = shoulder + upper * p.upper_arm;
        let wrist = elbow + fore * p.forearm;
        let hand = wrist + fore * p.palm;
        let tip = wrist + fore * p.hand;
        // Palm faces the body's midline, so the thumb points forward of the hand.
        let thumb_dir = torso * out * rot_y(-(a.flexion + a.elbow)) * DVec3::X;
        let thumb =
            hand + thumb_dir * (0.025 * p.height) - side * (torso * DVec3::Y) * (0.01 * p.height);
        for (j, v) in js
            .into_iter()
            .zip([shoulder, elbow, wrist, hand, tip, thumb])
        {
            set(&mut local, j, v);
        }
    };
    arm(
        1.0,
        &pose.left_arm,
        [
            J::ShoulderLeft,
            J::ElbowLeft,
            J::WristLeft,
            J::HandLeft,
            J::HandTipLeft,
            J::ThumbLeft,
        ],
    );
    arm(
        -1.0,
        &pose.right_arm,
        [
            J::ShoulderRight,
            J::ElbowRight,
            J::WristRight,
            J::HandRight,
            J::HandTipRight,
            J::ThumbRight,
        ],
    );

    // Into the map frame.
    let map_from_person = Frame3::new(
        Frame3::rotation_z(pose.heading).rotation,
        DVec3::new(pose.position[0], pose.position[1], 0.0),
    );
    let positions = local.map(|v| map_from_person.transform_point(v));
    let front = map_from_person.rotation * torso * DVec3::X;
    let mut orientations = [None; JOINT_COUNT];
    for (j, o) in orientations.iter_mut().enumerate() {
        if let Some(c) = child(j) {
            let y = (positions[c] - positions[j]).normalize();
            let z = front - y * front.dot(y);
            // A bone pointing straight ahead (arm raised) has no well-defined front: use up.
            let z = if z.length() > 1e-6 {
                z.normalize()
            } else {
                (DVec3::Z - y * y.z).normalize()
            };
            let x = y.cross(z);
            *o = Some(Frame3::from_axes(x, y, z, positions[j]).rotation);
        }
    }
    PosedBody {
        positions,
        orientations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn standing() -> PosedBody {
        pose_body(&BodyProportions::from_height(1.75), &BodyPose::default())
    }

    #[test]
    fn standing_proportions_are_human() {
        let b = standing();
        let z = |j: J| b.positions[j as usize].z;
        // Winter's ratios: hip 0.530 H, shoulder ~0.818 H, head centre ~0.936 H of 1.75 m.
        assert!(
            (z(J::HipLeft) - 0.530 * 1.75).abs() < 1e-9,
            "{}",
            z(J::HipLeft)
        );
        assert!(
            (z(J::SpineBase) - 0.550 * 1.75).abs() < 1e-9,
            "{}",
            z(J::SpineBase)
        );
        assert!((z(J::AnkleLeft) - 0.06825).abs() < 1e-9);
        let shoulder = z(J::ShoulderLeft);
        assert!((shoulder / 1.75 - 0.818).abs() < 0.015, "{shoulder}");
        let head = z(J::Head);
        assert!((head / 1.75 - 0.936).abs() < 0.01, "{head}");
        // Hands hang at about 0.48 H (hand centre), tips lower.
        assert!(
            z(J::HandLeft) < 0.9 && z(J::HandLeft) > 0.7,
            "{}",
            z(J::HandLeft)
        );
        assert!(z(J::HandTipLeft) < z(J::HandLeft));
        // Left is +y.
        assert!(b.positions[J::ShoulderLeft as usize].y > 0.2);
        assert!(b.positions[J::HipRight as usize].y < 0.0);
        // Bone lengths are the segment lengths.
        let d = |a: J, c: J| (b.positions[a as usize] - b.positions[c as usize]).length();
        assert!((d(J::ShoulderLeft, J::ElbowLeft) - 0.186 * 1.75).abs() < 1e-9);
        assert!((d(J::KneeRight, J::AnkleRight) - 0.246 * 1.75).abs() < 1e-9);
    }

    #[test]
    fn orientations_point_bones_along_y() {
        let b = standing();
        let q = b.orientations[J::SpineBase as usize].unwrap();
        // The spine points up: the joint's y axis is map +z; its z axis (front) map +x.
        assert!((q * DVec3::Y - DVec3::Z).length() < 1e-9);
        assert!((q * DVec3::Z - DVec3::X).length() < 1e-9);
        assert!(b.orientations[J::Head as usize].is_none());
        assert!(b.orientations[J::ThumbRight as usize].is_none());
    }

    #[test]
    fn heading_and_position_move_the_body_rigidly() {
        let p = BodyProportions::from_height(1.6);
        let a = pose_body(&p, &BodyPose::default());
        let pose = BodyPose {
            position: [2.0, -1.0],
            heading: core::f64::consts::FRAC_PI_2,
            ..Default::default()
        };
        let b = pose_body(&p, &pose);
        for j in 0..JOINT_COUNT {
            let v = a.positions[j];
            let expect = DVec3::new(2.0 - v.y, -1.0 + v.x, v.z);
            assert!((b.positions[j] - expect).length() < 1e-12, "joint {j}");
        }
    }

    #[test]
    fn flexed_legs_keep_a_foot_on_the_ground() {
        let p = BodyProportions::from_height(1.75);
        let pose = BodyPose {
            left_leg: LegPose {
                hip: 0.4,
                knee: 0.8,
            },
            right_leg: LegPose {
                hip: -0.2,
                knee: 0.1,
            },
            ..Default::default()
        };
        let b = pose_body(&p, &pose);
        let low = b.positions[J::AnkleLeft as usize]
            .z
            .min(b.positions[J::AnkleRight as usize].z);
        assert!((low - p.ankle_height).abs() < 1e-12);
        let standing = pose_body(&p, &BodyPose::default());
        assert!(
            b.positions[J::SpineBase as usize].z
                < standing.positions[J::SpineBase as usize].z - 0.02,
            "pelvis drops"
        );
    }
}
