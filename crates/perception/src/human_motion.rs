//! What the simulated demonstrator does: stand, walk to a point, beckon ("come to
//! me"), or demonstrate the hula-hoop torso motion. A stateful, deterministic motion
//! model stepped at the sensor rate.

use super::body_model::{ArmPose, BodyPose, BodyProportions, LegPose};
use ambit_geom::wrap_angle;
use core::f64::consts::{PI, TAU};
use serde::Deserialize;

/// One activity of the demonstrator.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "activity", rename_all = "snake_case", deny_unknown_fields)]
pub enum Activity {
    /// Stand still, arms hanging.
    Stand,
    /// Walk to `target` (map x, y, m) at `speed` m/s, turning first if needed, then stand.
    WalkTo {
        /// Destination on the ground, m.
        target: [f64; 2],
        /// Walking speed, m/s (people walk at 1.0-1.4).
        #[serde(default = "default_speed")]
        speed: f64,
    },
    /// Beckon with the right hand: arm forward, forearm curling toward the body at
    /// `rate_hz`.
    Beckon {
        /// Curls per second.
        #[serde(default = "default_beckon_rate")]
        rate_hz: f64,
    },
    /// The hula-hoop torso demonstration: the pelvis circles with `radius` m at
    /// `rate_hz` while the torso leans against it (pelvis forward, torso back; pelvis
    /// right, torso left; ...), the checkpoints of NAO's hula-hoop example.
    HulaHoop {
        /// Pelvis circle radius, m.
        #[serde(default = "default_hula_radius")]
        radius: f64,
        /// Circles per second.
        #[serde(default = "default_hula_rate")]
        rate_hz: f64,
    },
}

fn default_speed() -> f64 {
    1.0
}
fn default_beckon_rate() -> f64 {
    1.5
}
fn default_hula_radius() -> f64 {
    0.05
}
fn default_hula_rate() -> f64 {
    0.5
}

/// A step of a script: do `activity` for `duration_s` s (a walk ends early when it
/// arrives).
///
/// JSON/TOML form: `{"duration_s": 2.0, "activity": "walk_to", "target": [1, 0]}`.
/// Unknown keys are refused by the activity (serde's `flatten` cannot deny them here).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct ScriptStep {
    /// How long, s.
    pub duration_s: f64,
    /// What.
    #[serde(flatten)]
    pub activity: Activity,
}

/// Largest turning rate of a walking person, rad/s.
const TURN_RATE: f64 = 2.0;
/// Distance at which a walk counts as arrived, m.
const ARRIVED: f64 = 0.05;

/// A demonstrator: body proportions, where they are, and what they are doing.
#[derive(Debug, Clone)]
pub struct HumanMotion {
    /// Body proportions.
    pub proportions: BodyProportions,
    position: [f64; 2],
    heading: f64,
    gait_phase: f64,
    activity: Activity,
    activity_time: f64,
    script: Vec<ScriptStep>,
    script_index: usize,
}

impl HumanMotion {
    /// A person of `height` m standing at `position` facing `heading` rad.
    pub fn new(height: f64, position: [f64; 2], heading: f64) -> Self {
        Self {
            proportions: BodyProportions::from_height(height),
            position,
            heading,
            gait_phase: 0.0,
            activity: Activity::Stand,
            activity_time: 0.0,
            script: Vec::new(),
            script_index: 0,
        }
    }

    /// Follows `script` from its first step (an empty script stands).
    pub fn with_script(mut self, script: Vec<ScriptStep>) -> Self {
        self.activity = script.first().map_or(Activity::Stand, |s| s.activity);
        self.script = script;
        self
    }

    /// Switches to `activity` now.
    pub fn set_activity(&mut self, activity: Activity) {
        self.activity = activity;
        self.activity_time = 0.0;
    }

    /// The current activity.
    pub fn activity(&self) -> Activity {
        self.activity
    }

    /// Puts the person at `position` (m) facing `heading` (rad), e.g. where a task's
    /// ground truth says they are; the activity carries on.
    pub fn place(&mut self, position: [f64; 2], heading: f64) {
        self.position = position;
        self.heading = wrap_angle(heading);
    }

    /// Ground position, m.
    pub fn position(&self) -> [f64; 2] {
        self.position
    }

    /// Facing direction, rad.
    pub fn heading(&self) -> f64 {
        self.heading
    }

    /// Advances `dt` s and returns the posture at the new time.
    pub fn step(&mut self, dt: f64) -> BodyPose {
        self.activity_time += dt;
        if let Some(s) = self.script.get(self.script_index)
            && self.activity_time >= s.duration_s
        {
            self.script_index += 1;
            let next = self
                .script
                .get(self.script_index)
                .map_or(Activity::Stand, |s| s.activity);
            self.set_activity(next);
        }
        let mut pose = BodyPose {
            position: self.position,
            heading: self.heading,
            ..Default::default()
        };
        // Relaxed arms hang slightly away from the thighs.
        pose.left_arm = ArmPose {
            flexion: 0.0,
            abduction: 0.08,
            elbow: 0.15,
        };
        pose.right_arm = pose.left_arm;
        match self.activity {
            Activity::Stand => self.gait_phase = 0.0,
            Activity::WalkTo { target, speed } => self.walk(target, speed, dt, &mut pose),
            Activity::Beckon { rate_hz } => {
                let curl = 0.5 - 0.5 * (TAU * rate_hz * self.activity_time).cos();
                pose.right_arm = ArmPose {
                    flexion: 1.2,
                    abduction: 0.15,
                    elbow: 0.3 + 1.2 * curl,
                };
            }
            Activity::HulaHoop { radius, rate_hz } => {
                let a = TAU * rate_hz * self.activity_time;
                let (dx, dy) = (radius * a.cos(), -radius * a.sin()); // forward, right, back, left
                pose.pelvis_shift = [dx, dy];
                let b = &self.proportions;
                let lever = b.torso() + b.neck + b.head;
                // Lean against the pelvis so the head stays over the feet.
                pose.torso_pitch = -(dx / lever).atan();
                pose.torso_roll = -(dy / lever).atan();
                // Arms raised sideways, as people do to keep a hoop free.
                pose.left_arm = ArmPose {
                    flexion: 0.3,
                    abduction: 1.2,
                    elbow: 0.6,
                };
                pose.right_arm = pose.left_arm;
                pose.left_leg = LegPose {
                    hip: 0.05,
                    knee: 0.12,
                };
                pose.right_leg = pose.left_leg;
            }
        }
        pose
    }

    fn walk(&mut self, target: [f64; 2], speed: f64, dt: f64, pose: &mut BodyPose) {
        let (dx, dy) = (target[0] - self.position[0], target[1] - self.position[1]);
        let dist = dx.hypot(dy);
        if dist < ARRIVED {
            self.set_activity(Activity::Stand);
            self.gait_phase = 0.0;
            return;
        }
        let err = wrap_angle(dy.atan2(dx) - self.heading);
        self.heading = wrap_angle(self.heading + err.clamp(-TURN_RATE * dt, TURN_RATE * dt));
        let v = if err.abs() < 0.5 {
            speed.min(dist / dt)
        } else {
            0.0
        };
        self.position[0] += v * dt * self.heading.cos();
        self.position[1] += v * dt * self.heading.sin();
        // Stride length about 0.83 H; one gait cycle per stride.
        let stride = 0.83 * self.proportions.height;
        let moving = if v > 0.0 { v } else { 0.4 }; // stepping on the spot while turning
        self.gait_phase = (self.gait_phase + TAU * moving / stride * dt) % TAU;
        let s = self.gait_phase.sin();
        let swing = |phase: f64| 0.1 + 0.55 * (phase + 0.6).sin().max(0.0);
        pose.position = self.position;
        pose.heading = self.heading;
        pose.left_leg = LegPose {
            hip: 0.35 * s,
            knee: swing(self.gait_phase),
        };
        pose.right_leg = LegPose {
            hip: -0.35 * s,
            knee: swing(self.gait_phase + PI),
        };
        // Arms swing against the legs.
        pose.left_arm.flexion = -0.3 * s;
        pose.right_arm.flexion = 0.3 * s;
    }
}

#[cfg(test)]
mod tests {
    use super::super::body_model::pose_body;
    use super::*;
    use crate::joint_type::JointType as J;

    #[test]
    fn walks_to_the_target_at_its_speed_and_stops() {
        let mut h = HumanMotion::new(1.75, [0.0, 0.0], 0.0);
        h.set_activity(Activity::WalkTo {
            target: [3.0, 0.0],
            speed: 1.0,
        });
        let dt = 1.0 / 30.0;
        for _ in 0..30 {
            h.step(dt);
        }
        assert!(
            (h.position()[0] - 1.0).abs() < 1e-9,
            "1 s at 1 m/s: {:?}",
            h.position()
        );
        for _ in 0..90 {
            h.step(dt);
        }
        assert!(
            (h.position()[0] - 3.0).abs() < ARRIVED,
            "{:?}",
            h.position()
        );
        assert_eq!(h.activity(), Activity::Stand);
    }

    #[test]
    fn turns_before_walking() {
        let mut h = HumanMotion::new(1.75, [0.0, 0.0], 0.0);
        h.set_activity(Activity::WalkTo {
            target: [0.0, -2.0],
            speed: 1.2,
        });
        h.step(0.1);
        assert_eq!(h.position(), [0.0, 0.0], "a 90 deg turn comes first");
        assert!((h.heading() + 0.2).abs() < 1e-12, "turns at 2 rad/s");
        for _ in 0..100 {
            h.step(0.05);
        }
        assert!((h.position()[1] + 2.0).abs() < ARRIVED && h.position()[0].abs() < 0.05);
    }

    #[test]
    fn beckoning_curls_the_right_forearm() {
        let mut h = HumanMotion::new(1.75, [0.0, 0.0], 0.0);
        h.set_activity(Activity::Beckon { rate_hz: 1.0 });
        let props = h.proportions;
        let open = pose_body(&props, &h.step(0.0001));
        let curled = pose_body(&props, &h.step(0.5));
        let hand = |b: &super::super::body_model::PosedBody| b.positions[J::HandRight as usize];
        // Arm raised forward: the hand is ahead of the body and high.
        assert!(
            hand(&open).x > 0.4 && hand(&open).z > 1.2,
            "{:?}",
            hand(&open)
        );
        // Curled: the hand comes back toward the shoulder.
        let shoulder = curled.positions[J::ShoulderRight as usize];
        assert!((hand(&curled) - shoulder).length() < (hand(&open) - shoulder).length() - 0.1);
        assert!(hand(&curled).x < hand(&open).x);
    }

    #[test]
    fn hula_hoop_leans_against_the_pelvis() {
        let mut h = HumanMotion::new(1.75, [0.0, 0.0], 0.0);
        h.set_activity(Activity::HulaHoop {
            radius: 0.05,
            rate_hz: 0.5,
        });
        // t = 0: pelvis forward, torso bends backward (NAO's first checkpoint).
        let p = h.step(1e-9);
        assert!((p.pelvis_shift[0] - 0.05).abs() < 1e-9 && p.torso_pitch < -0.07);
        // t = 0.5 s (quarter circle at 0.5 Hz): pelvis right, torso bends left.
        let p = h.step(0.5);
        assert!(
            (p.pelvis_shift[1] + 0.05).abs() < 1e-6 && p.torso_roll > 0.07,
            "{p:?}"
        );
        // Head stays over the feet within 1 cm while the pelvis moves 5 cm.
        let b = pose_body(&h.proportions, &p);
        assert!(b.positions[J::Head as usize].y.abs() < 0.01);
        assert!((b.positions[J::SpineBase as usize].y + 0.05).abs() < 1e-6);
    }

    #[test]
    fn script_runs_its_steps_in_order() {
        let script: Vec<ScriptStep> = serde_json::from_str(
            r#"[{"duration_s":0.5,"activity":"beckon"},{"duration_s":10,"activity":"walk_to","target":[1,0]}]"#,
        )
        .unwrap();
        let bad = serde_json::from_str::<Vec<ScriptStep>>(
            r#"[{"duration_s":1,"activity":"beckon","rate":2}]"#,
        );
        assert!(
            bad.unwrap_err()
                .to_string()
                .contains("unknown field `rate`")
        );
        let mut h = HumanMotion::new(1.75, [0.0, 0.0], 0.0).with_script(script);
        assert!(matches!(h.activity(), Activity::Beckon { .. }));
        for _ in 0..20 {
            h.step(0.05);
        }
        assert!(matches!(h.activity(), Activity::WalkTo { .. }));
        for _ in 0..40 {
            h.step(0.05);
        }
        assert!((h.position()[0] - 1.0).abs() < ARRIVED);
    }
}
