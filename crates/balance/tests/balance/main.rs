//! The integration tests of ambit-balance, one binary (one link step) for all.

mod balancer;
mod hula;
mod model;
mod qp;
mod se3;
mod unconstrained;
