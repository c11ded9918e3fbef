//! The integration tests of ambit-fusion, one binary (one link step) for all.

mod consistency;
mod slam;
mod walk;
