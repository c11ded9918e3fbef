//! The integration tests of ambit-perception, one binary (one link step) for all.

mod ingress;
mod ingress_ack;
mod jsonld;
