//! What the MuJoCo NAO reports: joint state, IMU, foot contacts (NAO's eight FSRs, the
//! CoP per foot as NAO computes it from them, total normal force) and the ground truth
//! (base pose, CoM, ZMP from the contact forces).

use ambit_balance::nao_joints::NAO_JOINT_COUNT;
use mujoco_rs::prelude::*;

use crate::body::MujocoBody;
use crate::error::MujocoError;
use crate::nao::{FSR_LEFT, FSR_NAMES, FSR_RIGHT};

/// Addresses of the model's sensors in `sensordata`.
#[derive(Debug, Clone)]
pub(crate) struct Sensors {
    accel: usize,
    gyro: usize,
    /// Left foot's four FSRs, then the right's, in [`FSR_NAMES`] order.
    fsr: [usize; 8],
}

impl Sensors {
    pub(crate) fn locate(model: &MjModel) -> Result<Self, MujocoError> {
        let adr = |name: &str| {
            model
                .name_to_id(MjtObjBase::mjOBJ_SENSOR, name)
                .map(|id| model.sensor_adr()[id] as usize)
                .ok_or_else(|| MujocoError::Missing {
                    kind: "sensor",
                    name: name.to_string(),
                })
        };
        let mut fsr = [0; 8];
        for (f, foot) in ["LFoot", "RFoot"].iter().enumerate() {
            for (i, n) in FSR_NAMES.iter().enumerate() {
                fsr[4 * f + i] = adr(&format!("{foot}/FSR/{n}"))?;
            }
        }
        Ok(Self {
            accel: adr("accelerometer")?,
            gyro: adr("gyrometer")?,
            fsr,
        })
    }
}

/// One foot's contact as NAO senses it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FootContact {
    /// The four FSR forces, N, in [`FSR_NAMES`] order.
    pub fsr: [f64; 4],
    /// Sum of the four, N.
    pub normal_force: f64,
    /// CoP in the sole frame from the FSRs (force-weighted FSR positions), m; `None`
    /// when the foot carries under 1 N.
    pub cop: Option<[f64; 2]>,
}

/// The torso IMU.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Imu {
    /// Specific force in the torso frame, m/s^2 (about +9.81 on z standing still).
    pub accelerometer: [f64; 3],
    /// Angular velocity in the torso frame, rad/s.
    pub gyrometer: [f64; 3],
    /// Torso roll and pitch, rad (NAO's AngleX, AngleY).
    pub angle: [f64; 2],
}

/// Ground truth from the simulator (world frame: z up, floor at z = 0).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GroundTruth {
    /// Torso origin, m.
    pub base_position: [f64; 3],
    /// Torso orientation, quaternion (w, x, y, z).
    pub base_quaternion: [f64; 4],
    /// Whole-body centre of mass, m.
    pub com: [f64; 3],
    /// ZMP on the floor from the floor contact forces (their CoP), m; `None` when the
    /// robot carries under 1 N on the floor.
    pub zmp: Option<[f64; 2]>,
    /// Total normal force of the floor on the robot, N.
    pub floor_normal_force: f64,
}

/// Everything the body reports after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyObservation {
    /// Simulated time since the last reset, s.
    pub time_s: f64,
    /// Joint positions, rad, NAO's 26 slots.
    pub position: [f64; NAO_JOINT_COUNT],
    /// Joint velocities, rad/s.
    pub velocity: [f64; NAO_JOINT_COUNT],
    /// Actuator torques on the joints, N m.
    pub effort: [f64; NAO_JOINT_COUNT],
    /// The torso IMU.
    pub imu: Imu,
    /// Left and right foot.
    pub feet: [FootContact; 2],
    /// Sum of the eight FSRs, N.
    pub fsr_total_n: f64,
    /// Simulator truth.
    pub truth: GroundTruth,
}

/// Below this load a CoP is not defined, N.
const MIN_LOAD_N: f64 = 1.0;

pub(crate) fn observe(body: &MujocoBody) -> BodyObservation {
    let d = &body.data;
    let s = &body.sensors;
    let sd = d.sensordata();
    let mut position = [0.0; NAO_JOINT_COUNT];
    let mut velocity = [0.0; NAO_JOINT_COUNT];
    let mut effort = [0.0; NAO_JOINT_COUNT];
    for slot in 0..NAO_JOINT_COUNT {
        let k = body.slot_joint(slot);
        let dof = body.joint_dof[k];
        position[slot] = d.qpos()[body.joint_qpos[k]];
        velocity[slot] = d.qvel()[dof];
        effort[slot] = d.qfrc_actuator()[dof];
    }
    let mut feet = [FootContact::default(); 2];
    for (f, fsr_pos) in [FSR_LEFT, FSR_RIGHT].iter().enumerate() {
        let foot = &mut feet[f];
        for i in 0..4 {
            foot.fsr[i] = sd[s.fsr[4 * f + i]];
        }
        foot.normal_force = foot.fsr.iter().sum();
        if foot.normal_force >= MIN_LOAD_N {
            let mut c = [0.0; 2];
            for (force, at) in foot.fsr.iter().zip(fsr_pos) {
                c[0] += force * at[0];
                c[1] += force * at[1];
            }
            foot.cop = Some([c[0] / foot.normal_force, c[1] / foot.normal_force]);
        }
    }
    let q = d.xquat()[body.torso];
    let (roll, pitch) = roll_pitch(q);
    let imu = Imu {
        accelerometer: [sd[s.accel], sd[s.accel + 1], sd[s.accel + 2]],
        gyrometer: [sd[s.gyro], sd[s.gyro + 1], sd[s.gyro + 2]],
        angle: [roll, pitch],
    };
    let truth = GroundTruth {
        base_position: d.xpos()[body.torso],
        base_quaternion: q,
        com: d.subtree_com()[body.torso],
        ..floor_cop(body)
    };
    BodyObservation {
        time_s: d.time(),
        position,
        velocity,
        effort,
        imu,
        fsr_total_n: feet[0].normal_force + feet[1].normal_force,
        feet,
        truth,
    }
}

/// The CoP of the floor contacts' normal forces (the ZMP on flat ground).
fn floor_cop(body: &MujocoBody) -> GroundTruth {
    let d = &body.data;
    let (mut fz, mut mx, mut my) = (0.0, 0.0, 0.0);
    for (i, c) in d.contact().iter().enumerate() {
        if c.geom[0] as usize != body.floor_geom() && c.geom[1] as usize != body.floor_geom() {
            continue;
        }
        // Contact frame: first row is the normal; the force's first component is along it.
        let f = d.contact_force(i);
        let n = f[0] * c.frame[2].abs();
        fz += n;
        mx += n * c.pos[0];
        my += n * c.pos[1];
    }
    GroundTruth {
        zmp: (fz >= MIN_LOAD_N).then(|| [mx / fz, my / fz]),
        floor_normal_force: fz,
        ..GroundTruth::default()
    }
}

/// Roll and pitch (rad) of a quaternion (w, x, y, z), ZYX convention.
fn roll_pitch(q: [f64; 4]) -> (f64, f64) {
    let [w, x, y, z] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}
