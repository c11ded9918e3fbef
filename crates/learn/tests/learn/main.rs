//! The integration tests of ambit-learn, one binary (one link step) for all.

mod envs;
mod fql;
mod persist;
mod q;
