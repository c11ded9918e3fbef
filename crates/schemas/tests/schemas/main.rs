//! The integration tests of ambit-schemas, one binary (one link step) for all.

mod json;
mod layout;
