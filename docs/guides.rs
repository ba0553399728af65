//! The guides in `docs/`, compiled and run as doc-tests by `cargo test --workspace`
//! (`cargo test -p reach-docs --doc` for these alone), so the guides stay true. This crate
//! is not published.

/// `docs/getting-started.md`: a new robot through all four crates.
#[cfg(doctest)]
#[doc = include_str!("getting-started.md")]
struct GettingStarted;

/// `docs/planning.md`: reach-planning's guide.
#[cfg(doctest)]
#[doc = include_str!("planning.md")]
struct PlanningGuide;

/// `docs/kinematics.md`: reach-kinematics' conventions.
#[cfg(doctest)]
#[doc = include_str!("kinematics.md")]
struct KinematicsGuide;

/// `docs/ik.md`: reach-ik's guide.
#[cfg(doctest)]
#[doc = include_str!("ik.md")]
struct IkGuide;

/// `docs/collision.md`: reach-collision's guide.
#[cfg(doctest)]
#[doc = include_str!("collision.md")]
struct CollisionGuide;
