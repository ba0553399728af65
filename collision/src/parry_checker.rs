//! The exact backend: the robot's primitives as parry shapes on their link frames, the
//! world as parry shapes under a bounding-volume hierarchy.

use crate::checker::{Backend, Checker};
use crate::convert;
use crate::error::{CollisionError, non_negative};
use crate::geometry::{ResolvedBody, RobotGeometry};
use crate::scene::Scene;
use nalgebra::IsometryMatrix3;
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Pose;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::SharedShape;
use reach_kinematics::Chain;

/// Options of the parry backend.
///
/// ```
/// use reach_collision::{panda, ParryChecker, ParryOptions, RobotChecker, stacking_scene};
/// use reach_kinematics::robots;
/// let g = panda::geometry(&Default::default())?;
/// let padded = ParryOptions { padding: 0.05, ..Default::default() };
/// let mut c = RobotChecker::<ParryChecker>::new(robots::panda(), g, stacking_scene(), padded)?;
/// let d = c.distance(&robots::PANDA_NEUTRAL)?.unwrap();
/// assert!(d >= 0.0 && d < 0.1);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParryOptions {
    /// Safety margin (m): the robot counts as touching the world when closer than this, and
    /// two of its bodies when closer than twice this (each grows by the padding).
    pub padding: f64,
    /// How the robot's meshes ([`Shape::TriMesh`](crate::Shape::TriMesh)) are checked.
    pub mesh: MeshMode,
}

/// How the parry backend checks a robot's triangle meshes.
///
/// ```
/// use reach_collision::{MeshMode, ParryOptions};
/// assert_eq!(ParryOptions::default().mesh, MeshMode::ConvexHull);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeshMode {
    /// Each mesh as its convex hull: a solid that contains the mesh (conservative: it
    /// reports contact where a concave part's hull reaches), checked by GJK.
    #[default]
    ConvexHull,
    /// Each mesh as a parry triangle mesh: exact on the surface; a closed, consistently
    /// wound mesh is also solid against balls (oriented pseudo-normals), while two meshes
    /// one wholly inside the other do not count as touching.
    TriMesh,
}

/// The parry shape of a robot primitive, and parry's frame in ours; meshes as `mode` says.
pub(crate) fn part_shape(
    shape: &crate::shape::Shape,
    mode: MeshMode,
) -> Option<(SharedShape, nalgebra::Isometry3<f64>)> {
    match (shape, mode) {
        (crate::shape::Shape::TriMesh { vertices, .. }, MeshMode::ConvexHull) => Some((
            SharedShape::new(convert::convex_hull(vertices)?),
            nalgebra::Isometry3::identity(),
        )),
        _ => convert::shared_shape(shape),
    }
}

#[derive(Clone, Debug)]
struct Part {
    shape: SharedShape,
    /// The shape's pose in its body's chain frame.
    frame_from_shape: Pose,
    frame: usize,
    /// For meshes and hulls, the box in the shape's frame: transforming it is O(1) where
    /// parry's `compute_aabb` transforms every vertex (most of a mesh check's cost).
    local_box: Option<Aabb>,
}

#[derive(Clone, Debug)]
struct PartBody {
    parts: std::ops::Range<usize>,
    check_world: bool,
}

/// Exact collision checking and distances with parry3d-f64: capsules, boxes, spheres,
/// cylinders and convex hulls on the link frames against the scene's shapes. World queries
/// go through a BVH of the obstacles' boxes, so their cost grows slowly with the scene;
/// self-collision tests the body pairs the geometry checks, box against box first.
///
/// ```
/// use reach_collision::{panda, stacking_scene, ParryChecker, RobotChecker};
/// use reach_kinematics::robots;
/// let g = panda::geometry(&Default::default())?;
/// let mut c = RobotChecker::<ParryChecker>::new(robots::panda(), g, stacking_scene(), Default::default())?;
/// assert!(c.is_free(&robots::PANDA_NEUTRAL));
/// let d = c.distance(&robots::PANDA_NEUTRAL)?.unwrap();
/// assert!(d > 0.0 && d < 1.0);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug)]
pub struct ParryChecker {
    parts: Vec<Part>,
    bodies: Vec<PartBody>,
    self_pairs: Vec<(usize, usize)>,
    world: Vec<(Pose, SharedShape)>,
    bvh: Bvh,
    enabled: Vec<bool>,
    padding: f64,
    frames_needed: usize,
    // Scratch of one query.
    frame_poses: Vec<Pose>,
    part_poses: Vec<Pose>,
    part_boxes: Vec<Aabb>,
}

fn unsupported(what: &str) -> CollisionError {
    CollisionError::EmptyGeometry {
        what: format!("{what} (parry cannot build this shape)"),
    }
}

impl ParryChecker {
    /// Builds the parry model of `geometry` on `chain` against `scene`.
    ///
    /// ```
    /// use reach_collision::{panda, Checker, ParryChecker, stacking_scene};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let g = panda::geometry(&Default::default())?;
    /// let mut checker = ParryChecker::new(&chain, &g, &stacking_scene(), &Default::default())?;
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
    /// assert!(!checker.in_collision(data.frames()));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn new(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &ParryOptions,
    ) -> Result<ParryChecker, CollisionError> {
        let padding = non_negative(|| "parry padding".into(), options.padding)?;
        let resolved = geometry.resolve(chain)?;
        let (parts, bodies) = robot_parts(&resolved.bodies, options.mesh)?;
        let world = world_shapes(scene)?;
        let boxes: Vec<Aabb> = world
            .iter()
            .map(|(pose, shape)| shape.compute_aabb(pose))
            .collect();
        let frames_needed = parts.iter().map(|p| p.frame + 1).max().unwrap_or(0);
        Ok(ParryChecker {
            bvh: Bvh::from_leaves(BvhBuildStrategy::default(), &boxes),
            enabled: vec![true; world.len()],
            frame_poses: vec![Pose::IDENTITY; frames_needed],
            part_poses: vec![Pose::IDENTITY; parts.len()],
            part_boxes: vec![Aabb::new_invalid(); parts.len()],
            self_pairs: resolved.self_pairs,
            parts,
            bodies,
            world,
            padding,
            frames_needed,
        })
    }

    /// Poses and padded boxes of every part for these frames.
    fn place(&mut self, frames: &[IsometryMatrix3<f64>]) {
        for (pose, frame) in self.frame_poses.iter_mut().zip(frames) {
            *pose = convert::pose_from_matrix(frame);
        }
        for (i, part) in self.parts.iter().enumerate() {
            let pose = self.frame_poses[part.frame] * part.frame_from_shape;
            let bounds = match &part.local_box {
                Some(local) => local.transform_by(&pose),
                None => part.shape.compute_aabb(&pose),
            };
            self.part_boxes[i] = bounds.loosened(self.padding);
            self.part_poses[i] = pose;
        }
    }

    /// Whether two shapes are closer than `margin` (touching counts). A pair parry cannot
    /// test counts as touching.
    fn close(pose1: &Pose, g1: &SharedShape, pose2: &Pose, g2: &SharedShape, margin: f64) -> bool {
        if margin == 0.0 {
            return query::intersection_test(pose1, &**g1, pose2, &**g2)
                .map_or(true, |r| r.intersecting);
        }
        match query::closest_points(pose1, &**g1, pose2, &**g2, margin) {
            Ok(ClosestPoints::Disjoint) => false,
            Ok(_) | Err(_) => true,
        }
    }

    fn world_contact(&self) -> bool {
        for body in self.bodies.iter().filter(|b| b.check_world) {
            for i in body.parts.clone() {
                let (pose, shape) = (&self.part_poses[i], &self.parts[i].shape);
                let mut candidates = self.bvh.intersect_aabb(&self.part_boxes[i]);
                let hit = candidates.any(|leaf| {
                    let o = leaf as usize;
                    self.enabled.get(o).copied().unwrap_or(false) && {
                        let (wpose, wshape) = &self.world[o];
                        Self::close(pose, shape, wpose, wshape, self.padding)
                    }
                });
                if hit {
                    return true;
                }
            }
        }
        false
    }

    fn self_contact(&self) -> bool {
        self.self_pairs.iter().any(|&(a, b)| {
            self.bodies[a].parts.clone().any(|i| {
                self.bodies[b].parts.clone().any(|j| {
                    self.part_boxes[i].intersects(&self.part_boxes[j])
                        && Self::close(
                            &self.part_poses[i],
                            &self.parts[i].shape,
                            &self.part_poses[j],
                            &self.parts[j].shape,
                            2.0 * self.padding,
                        )
                })
            })
        })
    }

    fn distance_between(pose1: &Pose, g1: &SharedShape, pose2: &Pose, g2: &SharedShape) -> f64 {
        query::distance(pose1, &**g1, pose2, &**g2).map_or(0.0, |d| d.distance)
    }
}

/// Every body's primitives as parry shapes posed in the body's chain frame.
fn robot_parts(
    resolved: &[ResolvedBody],
    mesh: MeshMode,
) -> Result<(Vec<Part>, Vec<PartBody>), CollisionError> {
    let (mut parts, mut bodies) = (Vec::new(), Vec::new());
    for body in resolved {
        let start = parts.len();
        for p in &body.primitives {
            let (shape, fix) = part_shape(&p.shape, mesh).ok_or_else(|| unsupported(&body.name))?;
            let many_points = matches!(
                p.shape,
                crate::shape::Shape::TriMesh { .. } | crate::shape::Shape::ConvexHull { .. }
            );
            parts.push(Part {
                local_box: many_points.then(|| shape.compute_local_aabb()),
                shape,
                frame_from_shape: convert::pose(&(p.pose * fix)),
                frame: body.frame,
            });
        }
        bodies.push(PartBody {
            parts: start..parts.len(),
            check_world: body.check_world,
        });
    }
    Ok((parts, bodies))
}

/// The scene's objects as posed parry shapes; a point cloud becomes one compound of balls
/// (parry keeps a tree over its parts).
fn world_shapes(scene: &Scene) -> Result<Vec<(Pose, SharedShape)>, CollisionError> {
    let shape = |(i, object): (usize, &crate::scene::SceneObject)| {
        if let Some(cloud) = scene.cloud(i) {
            return Ok((Pose::IDENTITY, cloud_shape(cloud)));
        }
        let (shape, fix) = convert::shared_shape(&object.primitive.shape)
            .ok_or_else(|| unsupported(&object.name))?;
        Ok((convert::pose(&(object.primitive.pose * fix)), shape))
    };
    scene.objects().iter().enumerate().map(shape).collect()
}

/// A cloud's balls as one parry compound.
fn cloud_shape(cloud: &crate::cloud::PointCloud) -> SharedShape {
    let ball = SharedShape::ball(cloud.radius());
    let parts = cloud
        .points()
        .iter()
        .map(|p| {
            let at = nalgebra::Isometry3::translation(p.x, p.y, p.z);
            (convert::pose(&at), ball.clone())
        })
        .collect();
    SharedShape::compound(parts)
}

impl Checker for ParryChecker {
    fn in_collision(&mut self, frames: &[IsometryMatrix3<f64>]) -> bool {
        if frames.len() < self.frames_needed
            || frames
                .iter()
                .any(|f| !f.translation.vector.iter().all(|v| v.is_finite()))
        {
            return true;
        }
        self.place(frames);
        self.world_contact() || self.self_contact()
    }

    fn distance(&mut self, frames: &[IsometryMatrix3<f64>]) -> Option<f64> {
        if frames.len() < self.frames_needed {
            return Some(0.0);
        }
        self.place(frames);
        let mut best = f64::INFINITY;
        for body in self.bodies.iter().filter(|b| b.check_world) {
            for i in body.parts.clone() {
                for ((wpose, wshape), _) in
                    self.world.iter().zip(&self.enabled).filter(|(_, on)| **on)
                {
                    let d = Self::distance_between(
                        &self.part_poses[i],
                        &self.parts[i].shape,
                        wpose,
                        wshape,
                    );
                    best = best.min(d - self.padding);
                }
            }
        }
        for &(a, b) in &self.self_pairs {
            for i in self.bodies[a].parts.clone() {
                for j in self.bodies[b].parts.clone() {
                    let d = Self::distance_between(
                        &self.part_poses[i],
                        &self.parts[i].shape,
                        &self.part_poses[j],
                        &self.parts[j].shape,
                    );
                    best = best.min(d - 2.0 * self.padding);
                }
            }
        }
        Some(best.max(0.0))
    }
}

impl Backend for ParryChecker {
    type Options = ParryOptions;

    fn build(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &ParryOptions,
    ) -> Result<Self, CollisionError> {
        ParryChecker::new(chain, geometry, scene, options)
    }

    fn set_object_enabled(&mut self, index: usize, enabled: bool) {
        if let Some(slot) = self.enabled.get_mut(index) {
            *slot = enabled;
        }
    }
}
