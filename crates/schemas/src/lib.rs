//! # ambit-schemas
//!
//! Every message that travels on Ambit's bus. Each type is `#[repr(C)]`, fixed-size,
//! `ZeroCopySend` with a stable `#[type_name("ambit::X")]` (so Python, C and C++ iceoryx2
//! clients can read it), leads with a [`Header`], and has a JSON form through serde.
//! `Default` is the all-zero message. Layouts are pinned by `crates/schemas/tests/schemas/layout.rs`;
//! the Python mirrors live in `python/ambit/messages.py`.
//!
//! Where things are:
//! - [`header`]: [`Header`] (seq, stamp, frame) and [`Frame`] ids.
//! - [`message`]: the [`Message`] trait the bus is generic over.
//! - [`geometry`]: [`Vec3`], [`Quat`] (f64) and [`Vec3f`], [`Quatf`] (f32).
//! - [`skeleton`]: Kinect v2 bodies ([`Skeleton`], [`JointType`], [`TrackingState`]).
//! - [`pose`], [`odometry`]: [`Pose`] with covariance, [`Odometry`].
//! - [`human_state`]: [`HumanState`], the person in the map and relative to the robot.
//! - [`landmark_sightings`]: [`LandmarkSightings`], landmarks the robot's camera sees.
//! - [`walk_command`]: [`WalkCommand`]; [`balance_target`]: [`BalanceTarget`].
//! - [`balance_telemetry`]: [`BalanceTelemetry`], the balancer's solve and its outcome.
//! - [`nao_joints`]: the [`NAO_JOINTS`] table, [`JointState`], [`JointTargets`].
//! - [`fuzzy_activation`]: [`FuzzyActivation`]; [`learner_telemetry`]: [`LearnerTelemetry`].
//! - [`body_sensors`]: [`ImuState`], [`FootContacts`] (NAO's FSRs), [`BodyTruth`] (a
//!   simulator's base pose, CoM, ZMP, fall).
//! - [`stability`]: [`Stability`], a ZMP or CoM support-polygon margin (falls).
//! - [`task_episode`]: [`TaskEpisode`], a task's episode start / end (outcome, progress).
//! - [`python_tick`]: [`TickRelease`], [`TickDone`], the scheduler's tick protocol with a
//!   Python actor's process.
//! - [`context_event`]: [`ContextEvent`], a bounded JSON-LD document.
//! - [`validate`]: [`Validate`] for messages from outside, [`ValidationError`].
//! - [`blob`]: opaque fixed-size payloads for counters and benchmarks.
//! - [`run_metrics`]: [`RunMetrics`], the live per-thread metrics `ambit top` reads.
//! - [`registry`]: type name -> size, for `ambit echo` and recorders.
//! - [`wire`]: C layout byte views and layout hashes for transports beyond the bus.

pub mod balance_target;
pub mod balance_telemetry;
pub mod blob;
pub mod body_sensors;
pub mod context_event;
pub mod fuzzy_activation;
pub mod geometry;
pub mod header;
pub mod human_state;
pub mod landmark_sightings;
pub mod learner_telemetry;
pub mod message;
pub mod nao_joints;
pub mod odometry;
pub mod pose;
pub mod python_tick;
pub mod registry;
pub mod run_metrics;
pub(crate) mod serde_array;
pub mod skeleton;
pub mod stability;
pub mod task_episode;
pub mod validate;
pub mod walk_command;
pub mod wire;

pub use balance_target::{BalanceTarget, FootState};
pub use balance_telemetry::BalanceTelemetry;
pub use blob::{Blob, Blob1K, Blob4K, Blob64, Blob256};
pub use body_sensors::{BodyTruth, FootContacts, ImuState};
pub use context_event::{AMBIT_CONTEXT_IRI, AMBIT_JSONLD_CONTEXT, CONTEXT_CAPACITY, ContextEvent};
pub use fuzzy_activation::{FuzzyActivation, MAX_RULES};
pub use geometry::{Quat, Quatf, Vec3, Vec3f};
pub use header::{Frame, Header};
pub use human_state::HumanState;
pub use landmark_sightings::{LandmarkSighting, LandmarkSightings, MAX_SIGHTINGS};
pub use learner_telemetry::LearnerTelemetry;
pub use message::Message;
pub use nao_joints::{
    JointState, JointTargets, NAO_JOINT_COUNT, NAO_JOINTS, NaoJointSpec, nao_joint_index,
};
pub use odometry::Odometry;
pub use pose::Pose;
pub use python_tick::{TICK_TEXT_CAPACITY, TickDone, TickRelease};
pub use run_metrics::{
    ActorMetrics, METRICS_ACTORS, METRICS_NAME, METRICS_TOPICS, RunMetrics, TopicMetrics,
};
pub use skeleton::{
    Body, JOINT_COUNT, Joint, JointType, KINECT_JOINT_NAMES, MAX_BODIES, Skeleton, TrackingState,
};
pub use stability::Stability;
pub use task_episode::TaskEpisode;
pub use validate::{Validate, ValidationError};
pub use walk_command::WalkCommand;
