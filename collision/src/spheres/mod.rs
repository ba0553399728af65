//! The sphere model: every body covered by spheres, the world as boxes, spheres, capsules and
//! cylinders; the fastest backend, with a SIMD batch query for whole edges.

#[cfg(target_arch = "x86_64")]
mod avx;
mod batch;
mod cover;
mod fit;
mod lanes;
mod model;
mod sweep;
mod world;

use crate::checker::{Backend, Checker};
use crate::error::CollisionError;
use crate::geometry::RobotGeometry;
use crate::scene::Scene;
use batch::Batch;
pub use fit::{
    FitShape, FittedSpheres, LinkSphereReport, LinkSpheres, RobotSpheres, SphereFitOptions,
    SphereFitTarget, SpherePairs, fit_spheres, measure_spheres,
};
use model::{Model, Poses, Stop};
use nalgebra::{IsometryMatrix3, Point3};
use reach_kinematics::{Chain, ChainData};

/// How the sphere model is built.
///
/// ```
/// use reach_collision::{panda, RobotChecker, Scene, SphereChecker, SphereOptions};
/// let g = panda::geometry(&Default::default())?;
/// let fine = SphereOptions { overshoot: 0.002, ..Default::default() };
/// let coarse = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g.clone(), Scene::new(), Default::default())?;
/// let fine = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, Scene::new(), fine)?;
/// assert!(fine.backend().sphere_count() > coarse.backend().sphere_count());
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SphereOptions {
    /// Added to every robot sphere's radius (m): a safety margin.
    pub padding: f64,
    /// How far a cover sphere may reach beyond the primitive it covers (m); smaller means
    /// more spheres.
    pub overshoot: f64,
    /// Most spheres for one primitive; past it, spheres grow instead (still covering).
    pub max_spheres_per_shape: usize,
    /// Spheres to use for the bodies they name (a model fitted with [`RobotSpheres::fit`]
    /// or read from SRDF), in place of the primitives' covers; `padding` is added to them
    /// too. Bodies it does not name are covered as usual.
    pub spheres: Option<RobotSpheres>,
    /// How bodies with triangle meshes (and not named in `spheres`) get their spheres:
    /// fitted to all the body's shapes when the checker is built.
    pub fit: SphereFitOptions,
}

impl Default for SphereOptions {
    /// No padding, 1 cm overshoot, at most 64 spheres a primitive, no given spheres, at
    /// most 8 fitted spheres per mesh body.
    fn default() -> Self {
        SphereOptions {
            padding: 0.0,
            overshoot: 0.01,
            max_spheres_per_shape: 64,
            spheres: None,
            fit: SphereFitOptions {
                target: SphereFitTarget::Spheres(8),
                ..Default::default()
            },
        }
    }
}

/// The sphere-model checker: conservative sphere covers of the robot's primitives against
/// exact boxes, spheres, capsules and cylinders. Convex hulls in the scene are taken as their
/// bounding boxes.
///
/// Each body is tested first through the sphere around all its spheres, against a 4-wide
/// bounding-box tree of the obstacles; only obstacles that sphere touches are tested sphere
/// by sphere, and the test stops at the first contact. Self-collision works the same way over
/// the body pairs the geometry checks. Nothing is allocated after construction.
///
/// Body pairs that cannot touch for any joint values within the chain's limits (the joints
/// between them swept over their limited ranges, the bound proven, not sampled) are left
/// out, so self-contacts of configurations outside the limits may go unreported.
///
/// Because every cover contains its primitive, whenever the exact primitives touch an
/// obstacle the sphere model reports a collision too (it may also report contacts up to
/// about `overshoot + padding` early).
///
/// ```
/// use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
/// use reach_kinematics::robots;
/// let geometry = panda::geometry(&Default::default())?;
/// let mut checker = RobotChecker::<SphereChecker>::new(robots::panda(), geometry, stacking_scene(), Default::default())?;
/// assert!(checker.is_free(&robots::PANDA_NEUTRAL));
/// assert!(checker.backend().sphere_count() > 20);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug)]
pub struct SphereChecker {
    model: Model,
    enabled: Vec<bool>,
    poses: Poses<f64>,
    batch: Batch,
}

/// The axis-aligned bounding box of a placed primitive, as (min, max).
pub(crate) fn bounding_box(primitive: &crate::shape::Primitive) -> ([f64; 3], [f64; 3]) {
    world::Obstacle::from_shape(&primitive.shape, &primitive.pose).aabb()
}

impl SphereChecker {
    /// Builds the sphere model of `geometry` on `chain`'s frames, against `scene` (in the
    /// chain's base frame).
    ///
    /// ```
    /// use reach_collision::{panda, Checker, SphereChecker, stacking_scene};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let g = panda::geometry(&Default::default())?;
    /// let mut checker = SphereChecker::new(&chain, &g, &stacking_scene(), &Default::default())?;
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
    /// assert!(!checker.in_collision(data.frames()));
    /// assert!(checker.distance(data.frames()).unwrap() > 0.0);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn new(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &SphereOptions,
    ) -> Result<SphereChecker, CollisionError> {
        let model = Model::build(chain, geometry, scene, options)?;
        let poses = Poses::new(&model);
        let batch = Batch::new(chain, &model);
        Ok(SphereChecker {
            enabled: vec![true; scene.objects().len()],
            poses,
            batch,
            model,
        })
    }

    /// Number of spheres over all bodies.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// let per_body: usize = c.geometry().bodies().iter().map(|b| c.backend().body_spheres(&b.name).unwrap().len()).sum();
    /// assert_eq!(c.backend().sphere_count(), per_body);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn sphere_count(&self) -> usize {
        self.model.spheres.len()
    }

    /// The spheres of a body, as (centre in the body's chain frame, padded radius).
    ///
    /// ```
    /// use reach_collision::{panda, RobotChecker, Scene, SphereChecker};
    /// let g = panda::geometry(&Default::default())?;
    /// let c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, Scene::new(), Default::default())?;
    /// let hand = c.backend().body_spheres("panda_hand").unwrap();
    /// assert!(hand.iter().all(|(_, r)| *r >= 0.04));
    /// assert!(c.backend().body_spheres("tail").is_none());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn body_spheres(&self, body: &str) -> Option<Vec<(Point3<f64>, f64)>> {
        let b = self.model.bodies.iter().find(|b| b.name == body)?;
        Some(
            self.model.spheres[b.spheres.clone()]
                .iter()
                .map(|(c, r)| (Point3::from(*c), *r))
                .collect(),
        )
    }

    /// Checks configurations stored one after another (stride = the chain's dof) with FK
    /// and sphere tests eight configurations at a time in `f32x8` lanes, and returns the
    /// index of the first one in collision, or `None` if all are free.
    ///
    /// The lanes compute in f32 with every robot radius grown by 1e-5 m, ten times their
    /// worst rounding, so they find every collision the f64 [`Checker::in_collision`] finds
    /// (and may report one that is within 1e-5 m of contact). A configuration with a
    /// non-finite value counts as colliding; so does a trailing partial configuration, at
    /// its index.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// use reach_kinematics::robots::PANDA_NEUTRAL;
    /// let mut configs = PANDA_NEUTRAL.repeat(10);
    /// configs[9 * 7 + 3] = -3.0; // the tenth folds the elbow onto the arm
    /// configs[9 * 7 + 5] = 0.0;
    /// assert_eq!(c.backend_mut().first_collision(&configs), Some(9));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn first_collision(&mut self, configs: &[f64]) -> Option<usize> {
        self.batch
            .first_collision(&self.model, &self.enabled, configs)
    }

    /// Whether the `states` evenly spaced configurations after `from` on the straight line
    /// to `to` are all free: state `k` (1..=`states`) is `from + k / states * (to - from)`,
    /// so `to` is checked and `from` is not. The states are checked eight at a time in f32
    /// lanes (as in [`SphereChecker::first_collision`]); the first group holds `to` and
    /// seven states an eighth of the edge apart, which find nearly every blocked edge. The
    /// other groups hold neighbouring states (their lanes' bounds stay tight, so a free
    /// edge costs less): up to 32 states, the rest of the edge's states in order, eight at
    /// a time; beyond, eight consecutive states a group, visited coarse to fine along the
    /// edge. The check stops at the first collision. End points of the wrong length or with
    /// non-finite values make it answer `false`.
    ///
    /// Dense edges (states close enough that a sphere moves at most 3 cm over a stretch of
    /// four) are proven free a stretch at a time: each sphere is grown by what it can move
    /// over the stretch (its speed is bounded by the link lengths times the joints' rates)
    /// and the grown spheres are checked at the stretch's middle; a stretch that fails is
    /// halved, down to its states, so the answer is the same as state by state.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// use reach_kinematics::robots::PANDA_NEUTRAL;
    /// // A dense edge (0.005 rad between states) and its states one configuration at a time.
    /// let to = [0.6, -0.2, 0.3, -2.0, 0.2, 1.9, 0.5];
    /// let states: Vec<f64> = (1..=200)
    ///     .flat_map(|k| PANDA_NEUTRAL.iter().zip(&to).map(move |(a, b)| a + k as f64 / 200.0 * (b - a)))
    ///     .collect();
    /// let free = c.backend_mut().first_collision(&states).is_none();
    /// assert_eq!(c.backend_mut().edge_is_free(&PANDA_NEUTRAL, &to, 200), free);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// use reach_kinematics::robots::PANDA_NEUTRAL;
    /// let mut turned = PANDA_NEUTRAL;
    /// turned[0] = 1.0;
    /// assert!(c.backend_mut().edge_is_free(&PANDA_NEUTRAL, &turned, 32));
    /// assert!(!c.backend_mut().edge_is_free(&PANDA_NEUTRAL, &[0.0, 1.7, 0.0, -0.3, 0.0, 2.0, 0.0], 32));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn edge_is_free(&mut self, from: &[f64], to: &[f64], states: usize) -> bool {
        self.batch
            .edge_is_free(&self.model, &self.enabled, from, to, states)
    }

    /// Sets the positions of the chain's extra joints (gripper fingers,
    /// [`Chain::extra_joints`] order) that [`SphereChecker::first_collision`] and
    /// [`SphereChecker::edge_is_free`] pose the frames off the path with; they start at the
    /// joints' default positions. [`RobotChecker`](crate::RobotChecker) passes its chain
    /// data's positions on each call, so through it this is never needed.
    ///
    /// ```
    /// use reach_collision::{Body, Primitive, Scene, Shape, SphereChecker};
    /// use reach_kinematics::robots;
    /// let chain = reach_kinematics::Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// let mut g = reach_collision::RobotGeometry::new();
    /// g.add_body(Body::new("finger", "panda_leftfinger", vec![Primitive::at(Shape::sphere(0.01)?, [0.0; 3])]))?;
    /// // A small ball where the closed left finger's frame is at the neutral pose.
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
    /// let finger = data.frames()[chain.link("panda_leftfinger").unwrap().frame()].translation.vector;
    /// let mut scene = Scene::new();
    /// scene.add("ball", Primitive::at(Shape::sphere(0.005)?, [finger.x, finger.y, finger.z]))?;
    /// let mut c = SphereChecker::new(&chain, &g, &scene, &Default::default())?;
    /// let q = robots::PANDA_NEUTRAL.repeat(1);
    /// assert_eq!(c.first_collision(&q), Some(0)); // closed: the finger sits on the ball
    /// c.set_extra_positions(&[0.04]);
    /// assert_eq!(c.first_collision(&q), None); // open: it moved 4 cm away
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn set_extra_positions(&mut self, positions: &[f64]) {
        self.batch.set_extra_positions(positions);
    }
}

impl Checker for SphereChecker {
    fn in_collision(&mut self, frames: &[IsometryMatrix3<f64>]) -> bool {
        if frames.len() < self.model.frames_needed {
            return true;
        }
        self.model
            .collisions(&self.enabled, frames, &mut self.poses, Stop::Any, 1)
            != 0
    }

    fn distance(&mut self, frames: &[IsometryMatrix3<f64>]) -> Option<f64> {
        if frames.len() < self.model.frames_needed {
            return Some(0.0);
        }
        Some(self.model.distance(&self.enabled, frames, &mut self.poses))
    }
}

impl Backend for SphereChecker {
    type Options = SphereOptions;

    fn build(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &SphereOptions,
    ) -> Result<Self, CollisionError> {
        SphereChecker::new(chain, geometry, scene, options)
    }

    /// Builds the obstacles of `scene` only: the robot model is the same whatever the
    /// scene, so `chain`, `geometry` and `options` are those it was built with.
    fn set_scene(
        &mut self,
        _chain: &Chain,
        _geometry: &RobotGeometry,
        scene: &Scene,
        _options: &SphereOptions,
    ) -> Result<(), CollisionError> {
        self.model.set_scene(scene);
        self.enabled.clear();
        self.enabled.resize(scene.objects().len(), true);
        Ok(())
    }

    fn set_object_enabled(&mut self, index: usize, enabled: bool) {
        if let Some(slot) = self.enabled.get_mut(index) {
            *slot = enabled;
        }
    }

    /// The SIMD batch of [`SphereChecker::edge_is_free`]: the lanes run their own forward
    /// kinematics, so only the chain data's extra-joint positions are read.
    fn segment_is_free(
        &mut self,
        _chain: &Chain,
        data: &mut ChainData,
        from: &[f64],
        to: &[f64],
        states: usize,
        _scratch: &mut [f64],
    ) -> bool {
        self.batch.set_extra_positions(data.extra_positions());
        self.edge_is_free(from, to, states)
    }
}
