"""ctypes mirrors of Ambit's message types (crate ambit-schemas).

Each class has the same fields as the Rust `#[repr(C)]` struct, padding included, in
the same order, and a `type_name()` staticmethod returning the Rust
`#[type_name("ambit::X")]`, which is what iceoryx2 matches when a Python process opens a
service that a Rust process created (name, size and alignment must all agree).

Layout changes are pinned on the Rust side by crates/schemas/tests/schemas/layout.rs, and
tests/schemas_python_interop.rs checks that `python3 -m ambit.messages --layout` prints
the same names, sizes, alignments, offsets and layout hashes as Rust's, for every type
of Rust's registry (so a Rust type without a mirror fails too). Run it to see them.
"""

import ctypes
import json
import sys

c_u8 = ctypes.c_uint8
c_u32 = ctypes.c_uint32
c_u64 = ctypes.c_uint64
c_f32 = ctypes.c_float
c_f64 = ctypes.c_double

JOINT_COUNT = 25
MAX_BODIES = 6
NAO_JOINT_COUNT = 26
MAX_RULES = 128
CONTEXT_CAPACITY = 4096
MAX_SIGHTINGS = 16

# Microsoft's Kinect v2 JointType order.
KINECT_JOINT_NAMES = [
    "SpineBase", "SpineMid", "Neck", "Head", "ShoulderLeft", "ElbowLeft", "WristLeft",
    "HandLeft", "ShoulderRight", "ElbowRight", "WristRight", "HandRight", "HipLeft",
    "KneeLeft", "AnkleLeft", "FootLeft", "HipRight", "KneeRight", "AnkleRight",
    "FootRight", "SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
]

# Frame ids of Header.frame.
FRAME_NONE, FRAME_MAP, FRAME_KINECT, FRAME_ROBOT, FRAME_ODOM, FRAME_HEAD_CAMERA = range(6)
# Joint.tracking values.
NOT_TRACKED, INFERRED, TRACKED = 0, 1, 2


class _Ambit(ctypes.Structure):
    """Base: JSON form identical to the Rust serde form (padding fields left out)."""

    _skip = ("reserved",)

    def to_json(self):
        return {name: _to_json(getattr(self, name))
                for name, _ in self._fields_ if name not in self._skip}


def _to_json(v):
    if isinstance(v, _Ambit):
        return v.to_json()
    if isinstance(v, ctypes.Array):
        return [_to_json(x) for x in v]
    return v


def _ambit(name):
    """Class decorator adding the `type_name()` staticmethod iceoryx2 looks for."""
    def wrap(cls):
        cls.type_name = staticmethod(lambda: name)
        return cls
    return wrap


@_ambit("ambit::Header")
class Header(_Ambit):
    """seq (from 1), stamp_ns (ns), frame (FRAME_*), explicit padding."""
    _fields_ = [("seq", c_u64), ("stamp_ns", c_u64), ("frame", c_u32), ("reserved", c_u32)]


@_ambit("ambit::Vec3")
class Vec3(_Ambit):
    _fields_ = [("x", c_f64), ("y", c_f64), ("z", c_f64)]


@_ambit("ambit::Quat")
class Quat(_Ambit):
    """Scalar last."""
    _fields_ = [("x", c_f64), ("y", c_f64), ("z", c_f64), ("w", c_f64)]


@_ambit("ambit::Vec3f")
class Vec3f(_Ambit):
    _fields_ = [("x", c_f32), ("y", c_f32), ("z", c_f32)]


@_ambit("ambit::Quatf")
class Quatf(_Ambit):
    _fields_ = [("x", c_f32), ("y", c_f32), ("z", c_f32), ("w", c_f32)]


@_ambit("ambit::Joint")
class Joint(_Ambit):
    """position m (camera frame), orientation, tracking (NOT_TRACKED/INFERRED/TRACKED)."""
    _fields_ = [("position", Vec3f), ("orientation", Quatf), ("tracking", c_u32)]


@_ambit("ambit::Body")
class Body(_Ambit):
    _fields_ = [("tracking_id", c_u64), ("tracked", c_u32), ("reserved", c_u32),
                ("joints", Joint * JOINT_COUNT)]


@_ambit("ambit::Skeleton")
class Skeleton(_Ambit):
    """Kinect v2 frame: bodies[:body_count] are meaningful."""
    _fields_ = [("header", Header), ("body_count", c_u32), ("reserved", c_u32),
                ("bodies", Body * MAX_BODIES)]


@_ambit("ambit::Pose")
class Pose(_Ambit):
    """position m, unit quaternion, 6x6 row-major covariance (x y z rx ry rz)."""
    _fields_ = [("header", Header), ("position", Vec3), ("orientation", Quat),
                ("covariance", c_f64 * 36)]


@_ambit("ambit::Odometry")
class Odometry(_Ambit):
    _fields_ = [("header", Header), ("position", Vec3), ("orientation", Quat),
                ("linear_velocity", Vec3), ("angular_velocity", Vec3),
                ("covariance", c_f64 * 36)]


@_ambit("ambit::HumanState")
class HumanState(_Ambit):
    """Map-frame human: heading rad, distance m and bearing rad from the robot."""
    _fields_ = [("header", Header), ("tracking_id", c_u64), ("position", Vec3),
                ("heading", c_f64), ("distance", c_f64), ("bearing", c_f64),
                ("position_covariance", c_f64 * 9), ("heading_variance", c_f64),
                ("visible", c_u32), ("reserved", c_u32)]


@_ambit("ambit::WalkCommand")
class WalkCommand(_Ambit):
    """vx, vy m/s, vtheta rad/s, step_frequency in [0, 1]."""
    _fields_ = [("header", Header), ("vx", c_f64), ("vy", c_f64), ("vtheta", c_f64),
                ("step_frequency", c_f64)]


@_ambit("ambit::JointState")
class JointState(_Ambit):
    _fields_ = [("header", Header), ("position", c_f64 * NAO_JOINT_COUNT),
                ("velocity", c_f64 * NAO_JOINT_COUNT), ("effort", c_f64 * NAO_JOINT_COUNT)]


@_ambit("ambit::JointTargets")
class JointTargets(_Ambit):
    _fields_ = [("header", Header), ("position", c_f64 * NAO_JOINT_COUNT),
                ("velocity", c_f64 * NAO_JOINT_COUNT), ("stiffness", c_f64 * NAO_JOINT_COUNT)]


@_ambit("ambit::FootState")
class FootState(_Ambit):
    _fields_ = [("position", Vec3), ("orientation", Quat), ("contact", c_u32),
                ("reserved", c_u32)]


@_ambit("ambit::BalanceTarget")
class BalanceTarget(_Ambit):
    _fields_ = [("header", Header), ("torso_position", Vec3), ("torso_orientation", Quat),
                ("com", Vec3), ("left_foot", FootState), ("right_foot", FootState)]


@_ambit("ambit::FuzzyActivation")
class FuzzyActivation(_Ambit):
    """strengths[:count] are the rule firing strengths."""
    _fields_ = [("header", Header), ("count", c_u32), ("reserved", c_u32),
                ("strengths", c_f64 * MAX_RULES)]

    def to_json(self):
        n = min(self.count, MAX_RULES)
        return {"header": self.header.to_json(), "strengths": list(self.strengths[:n])}


@_ambit("ambit::LearnerTelemetry")
class LearnerTelemetry(_Ambit):
    _fields_ = [("header", Header), ("episode", c_u64), ("step", c_u64), ("reward", c_f64),
                ("episode_return", c_f64), ("td_error", c_f64), ("q", c_f64),
                ("v_next", c_f64), ("epsilon", c_f64), ("done", c_u32), ("reserved", c_u32)]


@_ambit("ambit::ContextEvent")
class ContextEvent(_Ambit):
    """A UTF-8 JSON-LD document in data[:len]."""
    _fields_ = [("header", Header), ("len", c_u32), ("reserved", c_u32),
                ("data", c_u8 * CONTEXT_CAPACITY)]

    def document(self):
        """The document text; raises ValueError on a bad length or bad UTF-8."""
        if self.len > CONTEXT_CAPACITY:
            raise ValueError(f"len {self.len} exceeds {CONTEXT_CAPACITY}")
        return bytes(self.data[: self.len]).decode("utf-8")

    def set_document(self, text):
        raw = text.encode("utf-8")
        if len(raw) > CONTEXT_CAPACITY:
            raise ValueError(f"document is {len(raw)} bytes, at most {CONTEXT_CAPACITY}")
        ctypes.memset(ctypes.addressof(self.data), 0, CONTEXT_CAPACITY)
        ctypes.memmove(ctypes.addressof(self.data), raw, len(raw))
        self.len = len(raw)

    def to_json(self):
        return {"header": self.header.to_json(), "document": self.document()}


@_ambit("ambit::Stability")
class Stability(_Ambit):
    """A ZMP (source 0) or CoM (source 1) support-polygon margin, m (+ inside), or a
    body's fall detector (source 2: margin 0 upright, -1 fallen)."""
    ZMP, COM, FALL = 0, 1, 2
    _fields_ = [("header", Header), ("margin_m", c_f64), ("outside", c_u32), ("source", c_u32)]


@_ambit("ambit::TaskEpisode")
class TaskEpisode(_Ambit):
    """A task's episode start (phase 0) or end (phase 1, with the outcome)."""
    _fields_ = [("header", Header), ("episode", c_u64), ("budget", c_u64),
                ("episodes_to_criterion", c_u64), ("phase", c_u32), ("termination", c_u32),
                ("success", c_u32), ("moving_human", c_u32), ("time_s", c_f64),
                ("optimal_s", c_f64), ("time_limit_s", c_f64), ("episode_return", c_f64),
                ("window_success_rate", c_f64), ("start_x", c_f64), ("start_y", c_f64),
                ("start_yaw", c_f64)]


METRICS_NAME = 48
METRICS_ACTORS = 32
METRICS_TOPICS = 32


@_ambit("ambit::ActorMetrics")
class ActorMetrics(_Ambit):
    """One actor's live metrics (name NUL-padded)."""
    _fields_ = [("name", c_u8 * METRICS_NAME), ("ticks", c_u64), ("deadline_misses", c_u64),
                ("tick_p50_ns", c_u64), ("tick_p99_ns", c_u64),
                ("jitter_p50_ns", c_u64), ("jitter_p99_ns", c_u64), ("restarts", c_u64)]


@_ambit("ambit::TopicMetrics")
class TopicMetrics(_Ambit):
    """One topic's live counters (name NUL-padded)."""
    _fields_ = [("name", c_u8 * METRICS_NAME), ("published", c_u64), ("received", c_u64),
                ("lost", c_u64)]


@_ambit("ambit::RunMetrics")
class RunMetrics(_Ambit):
    """A process's live metrics, published once a second on `_metrics/<process>`."""
    _fields_ = [("header", Header), ("process", c_u8 * METRICS_NAME), ("actor_count", c_u32),
                ("topic_count", c_u32), ("uptime_ns", c_u64),
                ("actors", ActorMetrics * METRICS_ACTORS), ("topics", TopicMetrics * METRICS_TOPICS)]


@_ambit("ambit::LandmarkSighting")
class LandmarkSighting(_Ambit):
    """One landmark seen by the robot's camera: range m, bearing rad (0 ahead, + left)."""
    _fields_ = [("id", c_u32), ("reserved", c_u32), ("range", c_f64), ("bearing", c_f64),
                ("range_sigma", c_f64), ("bearing_sigma", c_f64)]


@_ambit("ambit::LandmarkSightings")
class LandmarkSightings(_Ambit):
    """The landmarks one camera frame saw (first `count` of `sightings`)."""
    _fields_ = [("header", Header), ("count", c_u32), ("reserved", c_u32),
                ("sightings", LandmarkSighting * MAX_SIGHTINGS)]


@_ambit("ambit::BalanceTelemetry")
class BalanceTelemetry(_Ambit):
    """One balancer cycle: solve time (ns), CoM margin (m), errors, status 0-3, stance bits."""
    _fields_ = [("header", Header), ("solve_ns", c_u64), ("com_margin_m", c_f64),
                ("com_margin_next_m", c_f64), ("torso_error_m", c_f64),
                ("torso_error_rad", c_f64), ("com_error_m", c_f64), ("swing_error_m", c_f64),
                ("max_joint_speed_ratio", c_f64), ("status", c_u32), ("iterations", c_u32),
                ("solves", c_u32), ("stance", c_u32), ("limit_rows", c_u32),
                ("safe_mode", c_u32)]


def _blob(name, n):
    """An opaque fixed-size payload `ambit::<name>` (counters, benchmarks)."""
    cls = type(name, (_Ambit,), {
        "__doc__": f"Opaque payload: data[:len] of at most {n} bytes.",
        "_fields_": [("header", Header), ("len", c_u32), ("reserved", c_u32), ("data", c_u8 * n)],
    })
    return _ambit(f"ambit::{name}")(cls)


Blob64 = _blob("Blob64", 64)
Blob256 = _blob("Blob256", 256)
Blob1K = _blob("Blob1K", 1024)
Blob4K = _blob("Blob4K", 4096)

TICK_TEXT_CAPACITY = 16384


@_ambit("ambit::TickRelease")
class TickRelease(_Ambit):
    """The scheduler releases tick `tick` at `now_ns` (command TICK) or asks for a stop."""
    TICK, STOP = 0, 1
    _fields_ = [("header", Header), ("tick", c_u64), ("now_ns", c_u64), ("command", c_u32),
                ("safe_mode", c_u32)]


@_ambit("ambit::TickDone")
class TickDone(_Ambit):
    """A Python actor's answer: status, request flags and a UTF-8 text in text[:len]."""
    OK, ERROR, READY, STOPPED = 0, 1, 2, 3
    FLAG_STOP_RUN, FLAG_SAFE_MODE = 1, 2
    _fields_ = [("header", Header), ("tick", c_u64), ("status", c_u32), ("flags", c_u32),
                ("len", c_u32), ("reserved", c_u32), ("text", c_u8 * TICK_TEXT_CAPACITY)]

    def set_text(self, text: str) -> None:
        """Stores `text` (UTF-8), keeping its end when it is longer than the capacity."""
        raw = text.encode("utf-8")[-TICK_TEXT_CAPACITY:]
        ctypes.memmove(ctypes.addressof(self.text), raw, len(raw))
        self.len = len(raw)


@_ambit("ambit::ImuState")
class ImuState(_Ambit):
    """Torso IMU: accelerometer m/s^2, gyrometer rad/s (torso frame), roll and pitch rad."""
    _fields_ = [("header", Header), ("accelerometer", Vec3), ("gyrometer", Vec3),
                ("angle", c_f64 * 2)]


@_ambit("ambit::FootContacts")
class FootContacts(_Ambit):
    """NAO's eight FSRs (N), CoP per foot in its sole frame (m), normal forces (N)."""
    _fields_ = [("header", Header), ("fsr", c_f64 * 8), ("cop", c_f64 * 4),
                ("normal_force", c_f64 * 2), ("total_normal_force", c_f64),
                ("loaded", c_u32 * 2)]


@_ambit("ambit::BodyTruth")
class BodyTruth(_Ambit):
    """A simulator's truth: torso pose, CoM, ZMP (m), floor force (N), fallen."""
    _fields_ = [("header", Header), ("base_position", Vec3), ("base_orientation", Quat),
                ("com", Vec3), ("zmp", c_f64 * 2), ("floor_normal_force", c_f64),
                ("zmp_valid", c_u32), ("fallen", c_u32)]


# Value types first, then messages in the Rust registry's order (for_each_message_type!).
VALUE_TYPES = [Header, Vec3, Quat, Vec3f, Quatf, Joint, Body, FootState, ActorMetrics,
               TopicMetrics, LandmarkSighting]
MESSAGE_TYPES = [Blob64, Blob256, Blob1K, Blob4K, Skeleton, Pose, Odometry, HumanState,
                 WalkCommand, JointState, JointTargets, BalanceTarget, FuzzyActivation,
                 LearnerTelemetry, ContextEvent, TaskEpisode, Stability, RunMetrics,
                 LandmarkSightings, BalanceTelemetry, TickRelease, TickDone, ImuState,
                 FootContacts, BodyTruth]
ALL_TYPES = VALUE_TYPES + MESSAGE_TYPES
MESSAGES = {t.__name__: t for t in MESSAGE_TYPES}
"""Message classes by short name (`"WalkCommand"`), as a manifest's port `type` names them."""


def message_type(name: str) -> type:
    """The message class for `WalkCommand` or `ambit::WalkCommand`; KeyError names the known ones."""
    short = name[len("ambit::"):] if name.startswith("ambit::") else name
    try:
        return MESSAGES[short]
    except KeyError:
        raise KeyError(f"unknown message type `{name}` (known: {', '.join(sorted(MESSAGES))})") from None


def layout_hash(t: type) -> int:
    """FNV-1a 64 over the type name, then size and alignment as little-endian u64: Rust's
    `ambit_schemas::wire::layout_hash`."""
    h = 0xcbf29ce484222325
    data = t.type_name().encode("utf-8") + ctypes.sizeof(t).to_bytes(8, "little") \
        + ctypes.alignment(t).to_bytes(8, "little")
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def layout():
    """{type_name: {"size", "align", "hash", "fields": [[name, offset], ...]}} for every type."""
    return {
        t.type_name(): {
            "size": ctypes.sizeof(t),
            "align": ctypes.alignment(t),
            "hash": layout_hash(t),
            "fields": [[name, getattr(t, name).offset] for name, _ in t._fields_],
        }
        for t in ALL_TYPES
    }


if __name__ == "__main__":
    if sys.argv[1:] == ["--layout"]:
        print(json.dumps(layout(), indent=1))
    else:
        print("usage: python3 -m ambit.messages --layout", file=sys.stderr)
        sys.exit(2)
