#![doc = include_str!("../README.md")]

mod checker;
mod circles;
mod cloud;
mod convert;
mod description;
mod error;
mod geometry;
pub mod panda;
mod parry_checker;
#[cfg(feature = "planning")]
mod planning;
mod robot;
mod scene;
mod segments;
mod shape;
mod spheres;
mod stacking;

pub use checker::{Backend, Checker, RobotChecker, coarse_to_fine};
pub use circles::{BlockCircle, Circle, GripperCircles};
pub use cloud::PointCloud;
pub use description::ObjectDescription;
pub use error::CollisionError;
pub use geometry::{Body, BodyDescription, BodyKind, GeometryDescription, RobotGeometry};
pub use parry_checker::{MeshMode, ParryChecker, ParryOptions};
pub use robot::{
    DisableReason, DisabledCollision, EndEffector, GroupState, LinkSphereApproximation,
    LoadOptions, MatrixOptions, PackageMap, RobotModel, Srdf, SrdfGroup, SrdfSphere,
};
pub use scene::{Scene, SceneDescription, SceneObject};
pub use segments::{
    AxisBox, SegmentChecker, SegmentOptions, load_map, load_map_file, segment_hits_box,
};
pub use shape::{Primitive, Shape};
pub use spheres::{
    FitShape, FittedSpheres, LinkSphereReport, LinkSpheres, RobotSpheres, SphereChecker,
    SphereFitOptions, SphereFitTarget, SphereOptions, SpherePairs, fit_spheres, measure_spheres,
};
pub use stacking::{StackingFrame, StackingWorld, stacking_scene};

/// The linear-algebra crate whose types appear in this crate's signatures (poses, points).
pub use nalgebra;
/// The kinematics crate whose [`Chain`](reach_kinematics::Chain) and
/// [`ChainData`](reach_kinematics::ChainData) a [`RobotChecker`] owns and a [`Backend`] reads.
pub use reach_kinematics;
/// The planning crate whose [`StateValidityChecker`](reach_planning::StateValidityChecker)
/// [`RobotChecker`] implements (feature `planning`).
#[cfg(feature = "planning")]
pub use reach_planning;
