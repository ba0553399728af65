//! Shared helpers of the kinematics benchmarks.
