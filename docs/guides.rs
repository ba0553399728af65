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
