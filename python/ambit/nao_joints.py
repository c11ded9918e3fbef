"""NAO H25 V5.0 joints: the 26 slots of `JointState` / `JointTargets`, copied from
`NAO_JOINTS` in crates/schemas/src/nao_joints.rs (the BSD-licensed `nao_description` V5.0
URDF). `tests/naoqi_bridge.rs` checks the two tables are the same."""

from typing import NamedTuple


class JointSpec(NamedTuple):
    """One joint: NAOqi name, position limits (rad; hands: opening 0..1), speed limit
    (rad/s), and the slot it mimics (RHipYawPitch follows LHipYawPitch) or None."""
    name: str
    lower: float
    upper: float
    max_velocity: float
    mimic: object


JOINTS = [
    JointSpec("HeadYaw", -2.08567, 2.08567, 8.26797, None),
    JointSpec("HeadPitch", -0.671952, 0.514872, 7.19407, None),
    JointSpec("LHipYawPitch", -1.14529, 0.740718, 4.16174, None),
    JointSpec("LHipRoll", -0.379435, 0.79046, 4.16174, None),
    JointSpec("LHipPitch", -1.53589, 0.48398, 6.40239, None),
    JointSpec("LKneePitch", -0.0923279, 2.11255, 6.40239, None),
    JointSpec("LAnklePitch", -1.18944, 0.922581, 6.40239, None),
    JointSpec("LAnkleRoll", -0.397761, 0.768992, 4.16174, None),
    JointSpec("RHipYawPitch", -1.14529, 0.740718, 4.16174, 2),
    JointSpec("RHipRoll", -0.79046, 0.379435, 4.16174, None),
    JointSpec("RHipPitch", -1.53589, 0.48398, 6.40239, None),
    JointSpec("RKneePitch", -0.0923279, 2.11255, 6.40239, None),
    JointSpec("RAnklePitch", -1.1863, 0.932006, 6.40239, None),
    JointSpec("RAnkleRoll", -0.768992, 0.397761, 4.16174, None),
    JointSpec("LShoulderPitch", -2.08567, 2.08567, 8.26797, None),
    JointSpec("LShoulderRoll", -0.314159, 1.32645, 7.19407, None),
    JointSpec("LElbowYaw", -2.08567, 2.08567, 8.26797, None),
    JointSpec("LElbowRoll", -1.54462, -0.0349066, 7.19407, None),
    JointSpec("LWristYaw", -1.82387, 1.82387, 24.6229, None),
    JointSpec("LHand", 0.0, 1.0, 8.33, None),
    JointSpec("RShoulderPitch", -2.08567, 2.08567, 8.26797, None),
    JointSpec("RShoulderRoll", -1.32645, 0.314159, 7.19407, None),
    JointSpec("RElbowYaw", -2.08567, 2.08567, 8.26797, None),
    JointSpec("RElbowRoll", 0.0349066, 1.54462, 7.19407, None),
    JointSpec("RWristYaw", -1.82387, 1.82387, 24.6229, None),
    JointSpec("RHand", 0.0, 1.0, 8.33, None),
]
JOINT_COUNT = len(JOINTS)
NAMES = [j.name for j in JOINTS]
