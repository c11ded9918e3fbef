//! `bench pipeline` on a graph with `sim.mujoco` (feature `mujoco`): MuJoCo's own
//! stepping as the baseline, measured in the same run.
//!
//! A walking robot's physics depends on what the controller sends, so the fair raw
//! baseline is the same control sequence through bare `mj_step`: the observed run gets
//! one more actor, a tap (`bench.mujoco_tap`) that records what the body received each
//! tick (episode starts, joint targets) and the torso position it published; the replay
//! then feeds those set-points to a bare `MjData` (the same MJCF, reset to the same
//! keyframe, the same push if the body has one), ten `mj_step` calls per tick and
//! nothing else, three times, the fastest kept. Its final torso position is compared
//! with the body's: equal bit for bit when the replay did the body's physics exactly.
//!
//! Every number covers the same window, the ticks after the warm-up. Thread CPU: the
//! replay's (raw); in a run of the graph with the tap and a `physics` span inside the
//! body's tick (the tapped run; the clock's own cost taken off each span), the body
//! actor's ticks (`sim.mujoco`: MuJoCo's stepping plus the binding: set-points, fall
//! judgement, observation, four publications), the `physics` spans in them (its
//! `mj_step` calls alone) and the other actors' ticks (the controller: walk, balancer,
//! learner, ...). From a plain run after it (no tap, no tracing), the scheduler's own
//! [`ambit_runtime::heap_probe::WindowTime`]: its window's wall time less its ticks'
//! durations is the run loop outside all ticks (the scheduler and the bus between
//! ticks), measured where nothing else is.
//!
//! `body_binding_overhead_cpu` = body ticks / raw - 1 (the binding's code, and MuJoCo
//! running slower in the graph than alone, `physics_in_graph_over_raw`);
//! `ambit_overhead_cpu` = that + outside ticks / raw: what the graph spends that is
//! neither MuJoCo's stepping alone nor the control algorithms, relative to MuJoCo's
//! stepping.

use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use ambit_balance::nao_joints::{NAO_JOINT_COUNT, nao_joint_index};
use ambit_mujoco::mjcf::{NAO_H25_V50_MJCF, STAND_KEY};
use ambit_mujoco::{NaoMjcf, nao::TIMESTEP};
use ambit_runtime::clock::thread_cpu_ns;
use ambit_runtime::heap_probe::WindowTime;
use ambit_runtime::manifest::ActorSpec;
use ambit_runtime::{Actor, ActorError, CheckedManifest, Context, Manifest, Ports, Registry, Sub};
use ambit_schemas::{BodyTruth, JointTargets, TaskEpisode};
use anyhow::{Result, anyhow, bail};
use mujoco_rs::prelude::*;
use serde::Deserialize;
use serde_json::{Value, json};

/// The tap's actor kind and its name in the observed run.
pub const TAP_KIND: &str = "bench.mujoco_tap";
/// The tap's name in the observed run (its ticks are left out of the cycle sums).
pub const TAP_NAME: &str = "bench_mujoco_tap";

/// One tick of the body as the tap saw it.
struct TapTick {
    /// An episode START reached the body (it reset to its keyframe).
    reset: bool,
    /// New joint targets (NAO's slots, rad), if any arrived.
    position: Option<[f64; NAO_JOINT_COUNT]>,
}

/// What the tap recorded.
struct Tape {
    ticks: Vec<TapTick>,
    /// Targets with a stiffness other than 1 (the replay sets the servos at stiffness 1).
    soft_targets: u64,
    /// The torso position the body published last, m.
    last_base: Option<[f64; 3]>,
}

static TAPE: Mutex<Tape> = Mutex::new(Tape {
    ticks: Vec::new(),
    soft_targets: 0,
    last_base: None,
});

/// Config of the tap (none).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TapConfig {}

/// Records the body's inputs each tick (it subscribes the body's own topics, so it
/// sees what the body sees in the same cycle).
struct TapActor {
    targets: Sub<JointTargets>,
    episode: Sub<TaskEpisode>,
    truth: Sub<BodyTruth>,
}

impl Actor for TapActor {
    const KIND: &'static str = TAP_KIND;
    type Config = TapConfig;

    fn new(_: TapConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        Ok(Self {
            targets: ports.subscribe("targets")?,
            episode: ports.subscribe("episode")?,
            truth: ports.subscribe("truth")?,
        })
    }

    fn tick(&mut self, _: &mut Context) -> Result<(), ActorError> {
        // As sim.mujoco reads them: the latest episode message, then the latest targets.
        let reset = self
            .episode
            .latest()?
            .is_some_and(|e| e.phase == TaskEpisode::START);
        let mut soft = false;
        let position = self.targets.latest()?.map(|t| {
            soft = t.stiffness.iter().any(|&s| s != 1.0);
            t.position
        });
        let base = self.truth.latest()?.map(|t| {
            let p = t.base_position;
            [p.x, p.y, p.z]
        });
        let mut tape = TAPE
            .lock()
            .map_err(|_| ActorError::other("tape poisoned"))?;
        tape.ticks.push(TapTick { reset, position });
        tape.soft_targets += u64::from(soft);
        if base.is_some() {
            tape.last_base = base;
        }
        Ok(())
    }
}

/// Registers the tap's kind.
pub fn register(r: &mut Registry) {
    r.register::<TapActor>();
}

/// The body's push, from its config (`push = { start_s, duration_s, force_n }`).
#[derive(Debug, Clone, Copy)]
struct Push {
    start_s: f64,
    duration_s: f64,
    force_n: [f64; 3],
}

/// The graph's `sim.mujoco` actor, if it has one.
pub fn mujoco_body(checked: &CheckedManifest) -> Option<&ActorSpec> {
    checked
        .manifest
        .actors
        .iter()
        .find(|a| a.kind == "sim.mujoco")
}

/// The manifest at `path` with the tap beside its `sim.mujoco` actor, checked; `None`
/// when the graph has no `sim.mujoco`.
pub fn tapped(
    checked: &CheckedManifest,
    path: &Path,
    registry: &Registry,
) -> Result<Option<CheckedManifest>> {
    let Some(body) = mujoco_body(checked) else {
        return Ok(None);
    };
    if body
        .feedback
        .iter()
        .any(|p| p == "targets" || p == "episode")
    {
        bail!(
            "{}: `{}` reads its targets or episode as feedback; the replay baseline needs them in the cycle they are published",
            path.display(),
            body.name
        );
    }
    let mut ports = Vec::new();
    for (port, topic) in [
        ("targets", body.subscribe.get("targets")),
        ("episode", body.subscribe.get("episode")),
        ("truth", body.publish.get("truth")),
    ] {
        if let Some(t) = topic {
            ports.push(format!("{port} = {t:?}"));
        }
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow!("cannot read {}: {e}", path.display()))?;
    let text = format!(
        "{text}\n[[actor]]\nname = \"{TAP_NAME}\"\nkind = \"{TAP_KIND}\"\nrate_hz = {}\nsubscribe = {{ {} }}\n",
        body.rate_hz,
        ports.join(", ")
    );
    let file = path.display().to_string();
    let m = Manifest::parse(&file, &text)
        .and_then(|m| m.check(registry))
        .map_err(|d| anyhow!("{d}"))?;
    Ok(Some(m))
}

/// The body's push settings (`config.push`), if any.
fn body_push(checked: &CheckedManifest) -> Result<Option<Push>> {
    let Some(body) = mujoco_body(checked) else {
        return Ok(None);
    };
    let Some(p) = body.config.get("push") else {
        return Ok(None);
    };
    let num = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
    let f = |k: &str| p.get(k).and_then(num);
    let force: Vec<f64> = p
        .get("force_n")
        .and_then(|v| v.as_array())
        .map(|a| a.iter().filter_map(num).collect())
        .unwrap_or_default();
    match (f("start_s"), f("duration_s"), force.as_slice()) {
        (Some(start_s), Some(duration_s), &[x, y, z]) => Ok(Some(Push {
            start_s,
            duration_s,
            force_n: [x, y, z],
        })),
        _ => bail!("`{}`: cannot read its push {p:?} for the replay", body.name),
    }
}

/// Clears the tape before the observed run.
pub fn clear_tape() -> Result<()> {
    let mut t = TAPE.lock().map_err(|_| anyhow!("tape poisoned"))?;
    t.ticks.clear();
    t.soft_targets = 0;
    t.last_base = None;
    Ok(())
}

/// Replays the tape through bare `mj_step` and returns the baseline's JSON. All sides
/// cover the same window, the ticks after the first `warmup`: the tick sums (body,
/// controller; s of thread CPU) are the tapped run's, `window` a plain run's scheduler
/// times, and the replay times its steps of those ticks only (the ones before run
/// untimed, so the physics is the graph's).
pub fn replay_baseline(
    checked: &CheckedManifest,
    period_s: f64,
    warmup: usize,
    body_ticks_s: f64,
    controller_ticks_s: f64,
    window: Option<WindowTime>,
) -> Result<Value> {
    let push = body_push(checked)?;
    let tape = TAPE.lock().map_err(|_| anyhow!("tape poisoned"))?;
    if tape.soft_targets > 0 {
        bail!(
            "the body got {} targets with a stiffness other than 1; the replay sets stiff servos only",
            tape.soft_targets
        );
    }
    let mjcf = NaoMjcf::nao_h25().map_err(|e| anyhow!("{e}"))?;
    let model =
        MjModel::from_xml_string(NAO_H25_V50_MJCF).map_err(|e| anyhow!("the NAO MJCF: {e}"))?;
    let id = |kind, name: &str| {
        model
            .name_to_id(kind, name)
            .ok_or_else(|| anyhow!("the NAO MJCF has no `{name}`"))
    };
    let key = id(MjtObjBase::mjOBJ_KEY, STAND_KEY)?;
    let torso = id(MjtObjBase::mjOBJ_BODY, "torso")?;
    // Actuators in joint order (the generator's layout), each a slot's position servo.
    let mut servo = Vec::new(); // (slot, lower, upper, qpos address)
    for j in mjcf.joints.iter().filter(|j| j.mimic.is_none()) {
        let a = id(MjtObjBase::mjOBJ_ACTUATOR, &j.name)?;
        if a != servo.len() {
            bail!("actuator `{}` is number {a}, not {}", j.name, servo.len());
        }
        let slot = nao_joint_index(&j.name).ok_or_else(|| anyhow!("no NAO slot `{}`", j.name))?;
        let jid = id(MjtObjBase::mjOBJ_JOINT, &j.name)?;
        servo.push((slot, j.lower, j.upper, model.jnt_qposadr()[jid] as usize));
    }
    // The set-points of each tick, computed before the timed loops (the body clamps to
    // the joint range as MuJoCo's ctrlrange would).
    let ctrl: Vec<Option<Vec<f64>>> = tape
        .ticks
        .iter()
        .map(|t| {
            t.position.map(|p| {
                servo
                    .iter()
                    .map(|&(s, lo, hi, _)| p[s].clamp(lo, hi))
                    .collect()
            })
        })
        .collect();
    let n = (period_s / TIMESTEP).round() as usize;
    let resets = tape.ticks.iter().filter(|t| t.reset).count();
    // Returns the final torso position and the thread CPU of the window's ticks, s.
    let run = || {
        let mut data = MjData::new(&model);
        let to_key = |data: &mut MjData<&MjModel>| -> Result<Vec<f64>> {
            data.reset_keyframe(key)
                .map_err(|e| anyhow!("keyframe `{STAND_KEY}`: {e}"))?;
            Ok(servo.iter().map(|s| data.qpos()[s.3]).collect())
        };
        let mut set = to_key(&mut data)?;
        let mut window_start = None;
        for (i, (t, c)) in tape.ticks.iter().zip(&ctrl).enumerate() {
            if i == warmup {
                window_start = Some(thread_cpu_ns());
            }
            if t.reset {
                set = to_key(&mut data)?;
            }
            if let Some(c) = c {
                set.copy_from_slice(c);
            }
            data.ctrl_mut()[..set.len()].copy_from_slice(&set);
            for _ in 0..n {
                if let Some(p) = push {
                    let time = data.time();
                    let on = time >= p.start_s - 1e-9 && time < p.start_s + p.duration_s - 1e-9;
                    let [x, y, z] = if on { p.force_n } else { [0.0; 3] };
                    data.xfrc_applied_mut()[torso] = [x, y, z, 0.0, 0.0, 0.0];
                }
                data.step();
            }
        }
        let start = window_start.ok_or_else(|| {
            anyhow!(
                "the tape has {} ticks, none after the {warmup}-tick warm-up",
                tape.ticks.len()
            )
        })?;
        let cpu_s = (thread_cpu_ns() - start) as f64 * 1e-9;
        Ok::<_, anyhow::Error>((data.xpos()[torso], cpu_s))
    };
    let (mut wall_s, mut cpu_s, mut base) = (f64::INFINITY, f64::INFINITY, [0.0; 3]);
    let mut cpu_runs = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        let (b, c) = run()?;
        base = b;
        wall_s = wall_s.min(t.elapsed().as_secs_f64());
        cpu_runs.push(c);
        cpu_s = cpu_s.min(c);
    }
    let diff = tape.last_base.map(|b| {
        (0..3)
            .map(|i| (b[i] - base[i]).abs())
            .fold(0.0f64, f64::max)
    });
    let raw = cpu_s;
    let outside_s = window.map(|w| w.wall_ns.saturating_sub(w.ticks_ns) as f64 * 1e-9);
    Ok(json!({
        "baseline": "the graph's control sequence replayed through bare mj_step (same MJCF, keyframe resets, push)",
        "ticks": tape.ticks.len(),
        "steps": tape.ticks.len() * n,
        "resets": resets,
        "window_ticks": tape.ticks.len().saturating_sub(warmup),
        "wall_seconds_min": wall_s,
        "cpu_seconds_min": cpu_s,
        "cpu_seconds_runs": cpu_runs,
        "final_torso_position_m": base,
        "replay_identical_to_graph": diff.map(|d| d == 0.0),
        "replay_final_torso_difference_m": diff,
        "body_tick_seconds": body_ticks_s,
        "controller_tick_seconds": controller_ticks_s,
        "body_binding_overhead_cpu": body_ticks_s / raw - 1.0,
        "outside_ticks_seconds": outside_s,
        "window_graph_cpu_seconds": window.map(|w| w.cpu_ns as f64 * 1e-9),
        "window_graph_wall_seconds": window.map(|w| w.wall_ns as f64 * 1e-9),
        "ambit_overhead_cpu": outside_s.map(|o| (body_ticks_s + o) / raw - 1.0),
        "graph_over_raw_cpu": window.map(|w| w.cpu_ns as f64 * 1e-9 / raw),
    }))
}
