"""`robot.naoqi`: the bridge to a real NAO over NAOqi 2.x's own protocol (PyPI's `qi`,
libqi's Python bindings), as a Python actor (`kind = "python"`, `class = "NaoqiBridge"`).

Every tick it queues one cycle for its I/O thread: the joint targets (clamped), a walk
command if NAO's own walk is used, then one `ALMemory.getListData` of the sensor keys
and one `ALMotion.getRobotPosition(True)`; the answers come back on a second bounded
queue and are published on the next tick that finds them. The tick never waits on the
network: a full queue drops (counted). See docs/naoqi.md.

Ports: publish `joints` (JointState) and `odom` (Odometry); subscribe `targets`
(JointTargets, optional) and `walk` (WalkCommand, when `walk = "naoqi"`).

Config: `url` (required, `tcp://<robot>:9559`), `walk` (`"ambit"`: joint targets only,
default; `"naoqi"`: WalkCommand -> `ALMotion.moveToward`), `fraction_max_speed` (the
setAngles speed fraction, default 1.0: the bridge already clamps each cycle's step to
the URDF speed limit), `hold_cycles` (3), `max_walk_speed` ([vx m/s, vy m/s, vtheta
rad/s] that `moveToward`'s 1.0 means, default [0.1, 0.07, 0.5]), `fall_angle_rad` (1.0:
|AngleX| or |AngleY| beyond it is a fall), `wake_up` (true: `wakeUp()` on connect),
`sent_log` (a path: every setAngles sent is written there as JSON at stop).
"""

import atexit
import json
import math
import queue
import threading
import time
from typing import Any, Dict, List, Optional

from ambit.actor import Context, Ports
from ambit.nao_joints import JOINTS

#: The joints commanded through setAngles: all but RHipYawPitch (it follows LHipYawPitch).
COMMANDED = [i for i, j in enumerate(JOINTS) if j.mimic is None]
IMU_NAMES = ["AngleX", "AngleY", "AngleZ", "GyroscopeX", "GyroscopeY", "GyroscopeZ",
             "AccelerometerX", "AccelerometerY", "AccelerometerZ"]
FSR_NAMES = [(f, s) for f in ("LFoot", "RFoot")
             for s in ("FrontLeft", "FrontRight", "RearLeft", "RearRight")]
#: The ALMemory keys read every cycle, in this order: joints, IMU, FSRs, battery.
SENSOR_KEYS = ([f"Device/SubDeviceList/{j.name}/Position/Sensor/Value" for j in JOINTS]
               + [f"Device/SubDeviceList/InertialSensor/{n}/Sensor/Value" for n in IMU_NAMES]
               + [f"Device/SubDeviceList/{f}/FSR/{s}/Sensor/Value" for f, s in FSR_NAMES]
               + ["Device/SubDeviceList/Battery/Charge/Sensor/Value"])
IMU_AT = len(JOINTS)
FSR_AT = IMU_AT + len(IMU_NAMES)
BATTERY_AT = FSR_AT + len(FSR_NAMES)
QUEUE_DEPTH = 2
#: The reconnection backoff doubles from 50 ms up to this, s.
MAX_BACKOFF_S = 0.5


class Cycle:
    """One tick's request to the I/O thread."""

    def __init__(self, angles: Optional[List[float]], stiffness: Optional[List[float]],
                 move: Optional[List[float]]) -> None:
        self.angles, self.stiffness, self.move = angles, stiffness, move


class Link:
    """The I/O thread: owns the qi session, reconnects with backoff, never seen by ticks
    except through its two bounded queues and its counters."""

    def __init__(self, url: str, fraction: float, wake_up: bool) -> None:
        self.url, self.fraction, self.wake_up = url, fraction, wake_up
        self.out: "queue.Queue[Cycle]" = queue.Queue(QUEUE_DEPTH)
        self.back: "queue.Queue[tuple]" = queue.Queue(QUEUE_DEPTH)
        self.stop = threading.Event()
        self.rest_wanted = threading.Event()
        self.generation = 0  # connections made so far
        self.connected = False
        self.reply_drops = 0
        self.errors: List[str] = []
        self.rests = 0
        self.motion: Any = None
        self.names = [JOINTS[i].name for i in COMMANDED]
        self.thread = threading.Thread(target=self.run, name="naoqi-io", daemon=True)

    def run(self) -> None:
        backoff = 0.05
        while not self.stop.is_set():
            try:
                import qi
                session = qi.Session()
                session.connect(self.url)
                self.motion = session.service("ALMotion")
                memory = session.service("ALMemory")
                if self.generation == 0 and self.wake_up:
                    self.motion.wakeUp()
                elif self.generation > 0:  # the link was lost: rest until an operator
                    self.motion.rest()     # restarts the run (safe mode holds)
                    self.rests += 1
                self.generation += 1
                while not self.out.empty():  # commands queued while the link was down
                    self.out.get_nowait()
                self.connected, backoff = True, 0.05
                self.serve(memory)
                session.close()
            except Exception as e:  # a lost or refused connection: retry with backoff
                self.errors.append(f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}")
                del self.errors[:-20]
            self.connected = False
            self.stop.wait(backoff)
            backoff = min(backoff * 2, MAX_BACKOFF_S)
        self.rest()

    def serve(self, memory: Any) -> None:
        while not self.stop.is_set():
            if self.rest_wanted.is_set():
                self.motion.rest()
                self.rests += 1
                self.rest_wanted.clear()
            try:
                c = self.out.get(timeout=0.05)
            except queue.Empty:
                continue
            if self.generation == 1:  # after a lost link, no motion until a new run
                if c.stiffness is not None:
                    self.motion.setStiffnesses(self.names, c.stiffness)
                if c.angles is not None:
                    self.motion.setAngles(self.names, c.angles, self.fraction)
                if c.move is not None:
                    self.motion.moveToward(*c.move)
            values = memory.getListData(SENSOR_KEYS)
            pose = self.motion.getRobotPosition(True)
            reply = (self.generation, time.monotonic(), list(values), list(pose))
            try:
                self.back.put_nowait(reply)
            except queue.Full:  # the ticks fell behind: keep the newest
                try:
                    self.back.get_nowait()
                except queue.Empty:
                    pass
                self.reply_drops += 1
                self.back.put_nowait(reply)

    def rest(self) -> None:
        """ALMotion.rest() on the current connection, or on a fresh one (2 s at most)."""
        try:
            if self.motion is None or not self.connected:
                import qi
                s = qi.Session()
                s.connect(self.url)
                self.motion = s.service("ALMotion")
            self.motion.rest()
            self.rests += 1
        except Exception as e:
            self.errors.append(f"rest failed: {type(e).__name__}: {e}")


class NaoqiBridge:
    """The robot.naoqi actor: see the module's doc."""

    def __init__(self, config: Dict[str, Any], ports: Ports) -> None:
        url = config.get("url")
        if not isinstance(url, str) or not url.startswith("tcp://"):
            raise ValueError(f"robot.naoqi: config.url = {url!r}: give the robot's endpoint, "
                             "url = \"tcp://<robot>:9559\" (or \"${NAO_URL:-tcp://nao.local:9559}\")")
        self.walk_mode = config.get("walk", "ambit")
        if self.walk_mode not in ("ambit", "naoqi"):
            raise ValueError(f"robot.naoqi: config.walk = {self.walk_mode!r}: use \"ambit\" "
                             "(joint targets from Ambit's walk and balancer) or \"naoqi\" (NAO's walk)")
        self.fraction = float(config.get("fraction_max_speed", 1.0))
        if not 0.0 < self.fraction <= 1.0:
            raise ValueError(f"robot.naoqi: config.fraction_max_speed = {self.fraction}: must be in (0, 1]")
        self.hold_cycles = int(config.get("hold_cycles", 3))
        self.max_walk = [float(v) for v in config.get("max_walk_speed", [0.1, 0.07, 0.5])]
        self.fall_angle = float(config.get("fall_angle_rad", 1.0))
        self.joints = ports.publish("joints")
        self.odom = ports.publish("odom")
        try:
            self.targets = ports.subscribe("targets")
        except KeyError:  # no joint targets: sensors (and NAO's walk) only
            self.targets = None
        self.walk = ports.subscribe("walk") if self.walk_mode == "naoqi" else None
        self.link = Link(url, self.fraction, bool(config.get("wake_up", True)))
        self.last_sent: Optional[List[float]] = None  # per COMMANDED joint, rad
        self.last_stiffness: Optional[List[float]] = None
        self.generation = 0
        self.prev: Optional[tuple] = None
        self.stale = 0
        self.safe = False  # a fall or a lost link seen by this bridge
        self.walk_stale = 0
        self.walking = False  # the last moveToward queued was not a stop
        self.n = {"ticks": 0, "sent": 0, "clamped_position": 0, "clamped_speed": 0,
                  "refused_nan": 0, "held_cycles": 0, "command_drops": 0, "published": 0,
                  "falls": 0, "waiting_for_sensors": 0, "moves": 0, "walk_stops": 0}
        self.sent_log = config.get("sent_log")
        if self.sent_log is not None and not isinstance(self.sent_log, str):
            raise ValueError(f"robot.naoqi: config.sent_log = {self.sent_log!r}: give a file path")
        self.sent: List[List[float]] = []  # kept only with sent_log
        self.battery = float("nan")
        self.name = ""

    def start(self, ctx: Context) -> None:
        self.name = ctx.name
        atexit.register(self.link.rest)  # an exception that ends the process still rests
        self.link.thread.start()

    def tick(self, ctx: Context) -> None:
        self.n["ticks"] += 1
        period = ctx.period_s
        while True:
            try:
                self.publish(ctx, self.link.back.get_nowait())
            except queue.Empty:
                break
        angles = stiffness = move = None
        t = self.targets.latest() if self.targets is not None else None
        # Safe mode requested by this bridge applies from this tick on (the run's after it).
        safe = ctx.safe_mode() or self.safe
        if safe:
            self.stale = 0
        elif t is not None:
            self.stale = 0
            angles, stiffness = self.clamp(t, period)
        else:
            self.stale += 1
            if self.stale >= self.hold_cycles:
                self.n["held_cycles"] += 1  # nothing sent: the robot holds its last target
        if self.walk is not None:
            w = self.walk.latest()
            if w is not None and not safe:
                move = [max(-1.0, min(1.0, v / m))
                        for v, m in zip((w.vx, w.vy, w.vtheta), self.max_walk)]
                self.walk_stale = 0
                self.n["moves"] += 1
            else:  # NAO's walk keeps going on its last command: stop it once
                self.walk_stale += 1
                if self.walking and (safe or self.walk_stale >= self.hold_cycles):
                    move = [0.0, 0.0, 0.0]
                    self.n["walk_stops"] += 1
            if move is not None:
                self.walking = any(v != 0.0 for v in move)
        try:
            self.link.out.put_nowait(Cycle(angles, stiffness, move))
            if angles is not None:
                self.last_sent = angles
                self.n["sent"] += 1
                if self.sent_log is not None:
                    self.sent.append(angles)
        except queue.Full:
            self.n["command_drops"] += 1

    def clamp(self, t: Any, period: float):
        """The targets for setAngles, or (None, None) when refused or not yet possible."""
        pos = [t.position[i] for i in COMMANDED]
        if not all(math.isfinite(p) for p in pos):
            self.n["refused_nan"] += 1
            return None, None
        if self.last_sent is None:  # a speed limit needs where the joints are
            self.n["waiting_for_sensors"] += 1
            return None, None
        out = []
        for k, i in enumerate(COMMANDED):
            j = JOINTS[i]
            p = pos[k]
            if p < j.lower or p > j.upper:
                p = min(max(p, j.lower), j.upper)
                self.n["clamped_position"] += 1
            step = j.max_velocity * period
            d = p - self.last_sent[k]
            if abs(d) > step:
                p = self.last_sent[k] + math.copysign(step, d)
                self.n["clamped_speed"] += 1
            out.append(p)
        stiff = [min(max(t.stiffness[i], 0.0), 1.0) if math.isfinite(t.stiffness[i]) else 0.0
                 for i in COMMANDED]
        if stiff == self.last_stiffness:
            stiff = None
        else:
            self.last_stiffness = stiff
        return out, stiff

    def publish(self, ctx: Context, reply: tuple) -> None:
        gen, at, values, pose = reply
        if gen != self.generation:  # a new connection: resynchronise from the sensors
            self.generation, self.prev = gen, None
            self.last_sent, self.last_stiffness = [values[i] for i in COMMANDED], None
            if gen > 1:
                self.safe = True
                ctx.enter_safe_mode()  # the link was lost: hold safe mode
        elif self.last_sent is None:
            self.last_sent = [values[i] for i in COMMANDED]
        imu = values[IMU_AT:FSR_AT]
        if abs(imu[0]) > self.fall_angle or abs(imu[1]) > self.fall_angle:
            if not self.safe:
                self.n["falls"] += 1
                self.link.rest_wanted.set()
            self.safe = True
            ctx.enter_safe_mode()
        self.battery = values[BATTERY_AT]
        dt = at - self.prev[0] if self.prev else 0.0
        with self.joints.loan() as m:
            for i in range(len(JOINTS)):
                m.position[i] = values[i]
                if self.prev and dt > 0:
                    m.velocity[i] = (values[i] - self.prev[1][i]) / dt
        with self.odom.loan() as o:
            o.position.x, o.position.y = pose[0], pose[1]
            o.orientation.w, o.orientation.z = math.cos(pose[2] / 2), math.sin(pose[2] / 2)
            if self.prev and dt > 0:
                vx, vy = (pose[0] - self.prev[2][0]) / dt, (pose[1] - self.prev[2][1]) / dt
                c, s = math.cos(pose[2]), math.sin(pose[2])
                o.linear_velocity.x, o.linear_velocity.y = c * vx + s * vy, -s * vx + c * vy
                o.angular_velocity.z = math.remainder(pose[2] - self.prev[2][2], math.tau) / dt
        self.prev = (at, values, pose)
        self.n["published"] += 1

    def stop(self, ctx: Context) -> None:
        self.link.stop.set()  # the I/O thread rests the robot on its way out
        self.link.thread.join(5.0)
        atexit.unregister(self.link.rest)
        if self.sent_log is not None:
            with open(self.sent_log, "w") as f:
                json.dump({"names": self.link.names, "angles": self.sent}, f)

    def results(self) -> dict:
        r = dict(self.n)
        r.update(reply_drops=self.link.reply_drops, connections=self.link.generation,
                 rests=self.link.rests, errors=self.link.errors[-3:],
                 battery=self.battery if math.isfinite(self.battery) else None)
        return {self.name: r}
