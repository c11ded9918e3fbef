//! Type name -> JSON, for tools that meet a topic whose type they learn only at run time
//! (`ambit echo`, the recorder).

use crate::Message;

/// One entry of the registry: a type's stable name and size.
#[derive(Debug, Clone, Copy)]
pub struct TypeInfo {
    /// Stable cross-language name (`ambit::X`).
    pub name: &'static str,
    /// `size_of` the message, bytes.
    pub size: usize,
    /// `align_of` the message, bytes.
    pub align: usize,
}

impl TypeInfo {
    /// The entry for `T`.
    pub const fn of<T: Message>() -> Self {
        Self {
            name: T::TYPE_NAME,
            size: core::mem::size_of::<T>(),
            align: core::mem::align_of::<T>(),
        }
    }
}

/// Calls `visit!(Type)` for every message type the schemas crate defines.
/// Tools use it to dispatch on a type name without a hand-written list.
#[macro_export]
macro_rules! for_each_message_type {
    ($visit:ident) => {
        $visit!($crate::Blob64);
        $visit!($crate::Blob256);
        $visit!($crate::Blob1K);
        $visit!($crate::Blob4K);
        $visit!($crate::Skeleton);
        $visit!($crate::Pose);
        $visit!($crate::Odometry);
        $visit!($crate::HumanState);
        $visit!($crate::WalkCommand);
        $visit!($crate::JointState);
        $visit!($crate::JointTargets);
        $visit!($crate::BalanceTarget);
        $visit!($crate::FuzzyActivation);
        $visit!($crate::LearnerTelemetry);
        $visit!($crate::ContextEvent);
        $visit!($crate::TaskEpisode);
        $visit!($crate::Stability);
        $visit!($crate::RunMetrics);
        $visit!($crate::LandmarkSightings);
        $visit!($crate::BalanceTelemetry);
        $visit!($crate::TickRelease);
        $visit!($crate::TickDone);
        $visit!($crate::ImuState);
        $visit!($crate::FootContacts);
        $visit!($crate::BodyTruth);
    };
}

/// Every message type, with size and alignment.
pub fn all_types() -> Vec<TypeInfo> {
    let mut v = Vec::new();
    macro_rules! push {
        ($t:ty) => {
            v.push(TypeInfo::of::<$t>());
        };
    }
    for_each_message_type!(push);
    v
}

/// The registry entry for a type name, if the schemas crate defines it.
pub fn find(name: &str) -> Option<TypeInfo> {
    all_types().into_iter().find(|t| t.name == name)
}
