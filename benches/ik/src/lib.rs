//! Shared helpers of the ik benchmarks.
