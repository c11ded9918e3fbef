//! `walk.lipm`: binds [`WalkEngine`] to the bus. A [`WalkCommand`] in, a
//! [`BalanceTarget`] (CoM, torso, feet and their contacts) out, every tick.

use ambit_runtime::{Actor, ActorError, Context, Ports, Pub, Sub};
use ambit_schemas::{BalanceTarget, FootState, Frame, Quat, Vec3, WalkCommand};
use nalgebra::UnitQuaternion;

use super::{SupportPhase, VelocityCommand, WalkConfig, WalkEngine};

/// Config of `walk.lipm`: the engine's settings, plus how old a command may get.
#[derive(Debug, Clone, serde::Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct WalkActorConfig {
    /// Settable gait parameters (paper Table I).
    pub gait: super::GaitConfig,
    /// Preview controller settings.
    pub preview: super::PreviewConfig,
    /// Support-phase timing.
    pub timing: super::engine::TimingConfig,
    /// A command older than this stops the walk (s); 0 means 0.5 s.
    pub command_timeout_s: f64,
}

/// The walk actor. Commands with non-finite fields are refused and counted (the last
/// valid command stays in force); a stale command decays to standing.
pub struct WalkActor {
    command: Sub<WalkCommand>,
    target: Pub<BalanceTarget>,
    engine: WalkEngine,
    current: VelocityCommand,
    last_command_ns: Option<u64>,
    timeout_ns: u64,
    rejected: u64,
    falls: u64,
    min_margin_m: f64,
}

impl Actor for WalkActor {
    const KIND: &'static str = "walk.lipm";
    type Config = WalkActorConfig;

    fn new(c: WalkActorConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        let engine = WalkEngine::new(&WalkConfig {
            gait: c.gait,
            preview: c.preview,
            timing: c.timing,
        })
        .map_err(|e| ActorError::Config(e.to_string()))?;
        if !(c.command_timeout_s >= 0.0 && c.command_timeout_s.is_finite()) {
            return Err(ActorError::Config(format!(
                "command_timeout_s = {} must be >= 0 s",
                c.command_timeout_s
            )));
        }
        let timeout_s = if c.command_timeout_s == 0.0 {
            0.5
        } else {
            c.command_timeout_s
        };
        let mut target = ports.publish("target")?;
        target.set_frame(Frame::Odom);
        Ok(Self {
            command: ports.subscribe("command")?,
            target,
            engine,
            current: VelocityCommand::default(),
            last_command_ns: None,
            timeout_ns: (timeout_s * 1e9) as u64,
            rejected: 0,
            falls: 0,
            min_margin_m: f64::INFINITY,
        })
    }

    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let dt = self.engine.dt();
        if (ctx.period_s() - dt).abs() > 1e-9 {
            return Err(ActorError::Config(format!(
                "the walk's preview period is {dt} s but the actor ticks every {} s: set rate_hz = {} or preview.period = {}",
                ctx.period_s(),
                1.0 / dt,
                ctx.period_s()
            )));
        }
        Ok(())
    }

    fn tick(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        let now = ctx.now_ns();
        let (mut fresh, mut rejected) = (None, 0);
        self.command.drain(|c| {
            if [c.vx, c.vy, c.vtheta, c.step_frequency]
                .iter()
                .all(|v| v.is_finite())
            {
                fresh = Some(VelocityCommand {
                    vx: c.vx,
                    vy: c.vy,
                    vtheta: c.vtheta,
                    frequency: c.step_frequency.clamp(0.0, 1.0),
                });
            } else {
                rejected += 1;
            }
        })?;
        if rejected > 0 {
            self.rejected += rejected;
            tracing::warn!(
                rejected = self.rejected,
                "walk command with a non-finite field refused; the last valid command stays"
            );
        }
        if let Some(c) = fresh {
            self.current = c;
            self.last_command_ns = Some(now);
        }
        if self
            .last_command_ns
            .is_none_or(|t| now.saturating_sub(t) > self.timeout_ns)
        {
            self.current = VelocityCommand::default();
        }
        let s = self
            .engine
            .tick(&self.current)
            .map_err(|e| ActorError::other(e.to_string()))?;
        if s.falling {
            self.falls += 1;
        }
        self.min_margin_m = self.min_margin_m.min(s.support_margin);
        let q = UnitQuaternion::from_euler_angles(s.torso.roll, s.torso.pitch, s.torso.yaw);
        let foot = |f: &super::FootPose, contact: bool| {
            let fq = UnitQuaternion::from_euler_angles(0.0, 0.0, f.pose.theta);
            FootState {
                position: Vec3 {
                    x: f.pose.x,
                    y: f.pose.y,
                    z: f.z,
                },
                orientation: Quat {
                    x: fq.i,
                    y: fq.j,
                    z: fq.k,
                    w: fq.w,
                },
                contact: contact as u32,
                reserved: 0,
            }
        };
        let (left_down, right_down) = match s.phase {
            SupportPhase::Double => (true, true),
            SupportPhase::Left => (true, false),
            SupportPhase::Right => (false, true),
        };
        let msg = BalanceTarget {
            torso_position: Vec3 {
                x: s.torso.position[0],
                y: s.torso.position[1],
                z: s.torso.position[2],
            },
            torso_orientation: Quat {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
            com: Vec3 {
                x: s.com[0],
                y: s.com[1],
                z: s.com[2],
            },
            left_foot: foot(&s.left, left_down),
            right_foot: foot(&s.right, right_down),
            ..Default::default()
        };
        self.target.publish(&msg)
    }

    fn results(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "walk": {
            "rejected_commands": self.rejected,
            "zmp_outside_ticks": self.falls,
            "min_support_margin_m": if self.min_margin_m.is_finite() { self.min_margin_m } else { 0.0 },
        }}))
    }
}
