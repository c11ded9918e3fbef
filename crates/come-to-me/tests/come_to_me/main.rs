//! The integration tests of ambit-come-to-me, one binary (one link step) for all.

mod criterion;
mod expert;
mod expert_legged;
mod expert_manifests;
mod graph;
mod landmarks;
mod learn;
mod placement;
mod props;
mod walk_commit_horizon;
mod world;
mod world_sensing;
