//! Shared helpers of the collision benchmarks.
