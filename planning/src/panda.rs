//! The Franka Panda's joint limits, for examples, tests and benchmarks.
//!
//! The planning crate is generic and takes limits as slices; these constants save every
//! caller from retyping the datasheet. Robot code should take them from its robot model.
//!
//! ```
//! use reach_planning::panda;
//! assert_eq!(panda::MAX_VELOCITY[6], 2.61);
//! assert!(panda::LOWER.iter().zip(&panda::UPPER).all(|(l, u)| l < u));
//! ```

/// Lower joint limits (rad).
pub const LOWER: [f64; 7] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];

/// Upper joint limits (rad).
pub const UPPER: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];

/// Joint velocity limits (rad/s).
pub const MAX_VELOCITY: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];

/// Joint acceleration limits (rad/s^2).
pub const MAX_ACCELERATION: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];

/// The neutral pose (rad).
pub const NEUTRAL: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
