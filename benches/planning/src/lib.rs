//! Shared helpers of the planning benchmarks.
