"""The hand-written come-to-me expert (crates/come-to-me: `task.expert`, `ExpertPolicy`)
as a Python actor, in the learner's place on the come-to-me graph
(manifests/come-to-me-expert-python.toml).

It reads `belief` (HumanState, robot frame; `visible` 0 visible, 1 never seen, 2 lost
left, 3 lost right) and `episode` (TaskEpisode; phase 0 starts one) and publishes
`command` (WalkCommand): turn toward the human, walk, stop when close; search toward
the side the human was last seen on. The command is slew-limited to the body's
acceleration. The logic and its floating-point operations are the Rust expert's, so
on the same seed the run's results are equal (tests/python_come_to_me.rs).
"""

import math

from ambit.actor import Context, Ports
from ambit.messages import HumanState

VISIBLE, NEVER_SEEN, LOST_LEFT, LOST_RIGHT = 0, 1, 2, 3

# Gait constants of NAO's walk (crates/come-to-me/src/gait.rs, paper Table I).
MIN_STEP_PERIOD = 0.42
MAX_STEP_PERIOD = 0.6
MIN_STEP_X = -0.04
FOOT_SEPARATION = 0.1


def clamp(x: float, lo: float, hi: float) -> float:
    """Rust's f64::clamp for finite bounds."""
    return lo if x < lo else hi if x > hi else x


class Expert:
    """Config: the Rust `ExpertConfig` fields (same defaults), and the world's `gait`
    (max_step_x, max_step_y, max_step_theta, step_frequency), `accel_time_s` (s) and
    `dt_s` (s), from which the velocity and slew limits follow as in Rust."""

    def __init__(self, config: dict, ports: Ports) -> None:
        c = config
        self.walk_cone_rad = c.get("walk_cone_rad", 0.2)
        self.stop_distance_m = c.get("stop_distance_m", 0.25)
        self.yaw_gain = c.get("yaw_gain", 3.0)
        self.facing_deadband_rad = c.get("facing_deadband_rad", 0.15)
        self.coast_s = c.get("coast_s", 1.0)
        self.behind_rad = c.get("behind_rad", 2.6)
        gait = c.get("gait", {})
        max_step_x = gait.get("max_step_x", 0.04)
        max_step_y = gait.get("max_step_y", 0.14)
        max_step_theta = gait.get("max_step_theta", 0.349)
        step_frequency = gait.get("step_frequency", 1.0)
        t = MAX_STEP_PERIOD - step_frequency * (MAX_STEP_PERIOD - MIN_STEP_PERIOD)
        self.vx_max = max_step_x / t
        vy_max = (max_step_y - FOOT_SEPARATION) / (2.0 * t)
        self.w_max = max_step_theta / (2.0 * t)
        a = c.get("accel_time_s", 0.42)
        dt = c.get("dt_s", 0.02)
        self.max_delta = (self.vx_max / a * dt, vy_max / a * dt, self.w_max / a * dt)
        self.belief = ports.subscribe("belief")
        self.episode = ports.subscribe("episode")
        self.command = ports.publish("command")
        self.last_belief = None
        self.episode_start_ns = 0
        self.seen_at_s = None
        self.refused = 0
        self.reset()

    def reset(self) -> None:
        """Forgets the episode."""
        self.last = (0.0, 0.0, 0.0)
        self.turn_dir = 1.0

    def target(self, visibility: int, distance: float, bearing: float, since_seen_s: float):
        """The unslewed command (vx, vy, vtheta) for an observation."""
        w_max = self.w_max
        if visibility == VISIBLE:
            usable = True
        elif visibility in (LOST_LEFT, LOST_RIGHT):
            usable = since_seen_s <= self.coast_s
        else:
            usable = False
        if not usable:
            self.turn_dir = -1.0 if visibility == LOST_RIGHT else 1.0
            return (0.0, 0.0, self.turn_dir * w_max)
        d, b = distance, bearing
        if d <= self.stop_distance_m:
            w = clamp(self.yaw_gain * b, -w_max, w_max) if abs(b) > self.facing_deadband_rad else 0.0
            return (0.0, 0.0, w)
        if abs(b) > self.walk_cone_rad:
            if abs(b) < self.behind_rad:
                self.turn_dir = math.copysign(1.0, b)
            if abs(b) >= self.behind_rad:
                w = self.turn_dir * w_max
            else:
                w = clamp(self.yaw_gain * b, -w_max, w_max)
            return (0.0, 0.0, w)
        return (self.vx_max, 0.0, clamp(self.yaw_gain * b, -w_max, w_max))

    def tick(self, ctx: Context) -> None:
        if any(e.phase == 0 for e in self.episode.drain()):
            self.reset()
            self.last_belief = None
            self.episode_start_ns = ctx.now_ns
            self.seen_at_s = None
        t = max(ctx.now_ns - self.episode_start_ns, 0) * 1e-9
        b = self.belief.latest()
        if b is not None:
            if b.visible <= 3 and math.isfinite(b.distance) and math.isfinite(b.bearing):
                self.last_belief = b
            else:
                self.refused += 1
        lb: HumanState = self.last_belief
        if lb is None:
            obs = (NEVER_SEEN, 0.0, 0.0, t)
        else:
            if lb.visible == VISIBLE:
                self.seen_at_s = t
            since = t if self.seen_at_s is None else t - self.seen_at_s
            obs = (lb.visible, lb.distance, lb.bearing, since)
        want = self.target(*obs)
        self.last = tuple(last + clamp(w - last, -d, d)
                          for last, w, d in zip(self.last, want, self.max_delta))
        with self.command.loan() as m:
            m.vx, m.vy, m.vtheta = self.last

    def results(self) -> dict:
        return {"expert": {"refused_beliefs": self.refused}}
