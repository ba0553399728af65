//! The planners.

pub(crate) mod apf;
pub(crate) mod birrt;
pub(crate) mod hybrid;
pub(crate) mod linear;
pub(crate) mod rrt;
pub(crate) mod rrt_connect;
