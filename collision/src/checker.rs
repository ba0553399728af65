//! The checker trait over link poses, the backend trait, and `RobotChecker`, which turns
//! a joint configuration into an answer.

use crate::error::CollisionError;
use crate::geometry::{Body, RobotGeometry};
use crate::scene::Scene;
use crate::shape::Primitive;
use crate::spheres::SphereChecker;
use nalgebra::IsometryMatrix3;
use reach_kinematics::{Chain, ChainData};
use std::fmt::Debug;

/// A collision checker over the poses of a chain's frames (what
/// [`ChainData::frames`] holds after forward kinematics: frame 0 the base, frame `i`
/// moving with joint `i`, all in the chain's base frame). Each backend keeps its geometry
/// in these frames, so link poses cost nothing extra.
///
/// Object safe, so a caller can hold `Box<dyn Checker>` and swap backends. Queries take
/// `&mut self` because backends keep scratch buffers; none of them allocates. Frames fewer
/// than the geometry needs make every backend answer "in collision" (distance 0).
///
/// ```
/// use reach_collision::{Checker, SegmentChecker, AxisBox};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let table = AxisBox::new([-1.0, -1.0, -0.05], [1.0, 1.0, 0.0])?;
/// let mut checker: Box<dyn Checker> = Box::new(SegmentChecker::new(&chain, vec![table], 0.0)?);
/// let mut data = chain.new_data();
/// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
/// assert!(!checker.in_collision(data.frames()));
/// assert!(checker.in_collision(&data.frames()[..2]));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
pub trait Checker: Debug {
    /// Whether the robot at these frame poses touches the scene or itself.
    ///
    /// ```
    /// use reach_collision::{panda, stacking_scene, Checker, SphereChecker};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut checker = SphereChecker::new(&chain, &panda::geometry(&Default::default())?, &stacking_scene(), &Default::default())?;
    /// let mut data = chain.new_data();
    /// chain.update_frames(&[0.0, 0.0, 0.0, -3.0, 0.0, 0.0, 0.0], &mut data)?; // folded onto itself
    /// assert!(checker.in_collision(data.frames()));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    fn in_collision(&mut self, frames: &[IsometryMatrix3<f64>]) -> bool;

    /// Smallest distance between the robot and the scene or between bodies that are
    /// checked against each other (0 in contact), if the backend can measure it.
    ///
    /// ```
    /// use reach_collision::{panda, Checker, ParryChecker, Scene};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut checker = ParryChecker::new(&chain, &panda::geometry(&Default::default())?, &Scene::new(), &Default::default())?;
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
    /// assert!(checker.distance(data.frames()).unwrap() > 0.01);
    /// assert_eq!(checker.distance(&data.frames()[..3]), Some(0.0));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    fn distance(&mut self, frames: &[IsometryMatrix3<f64>]) -> Option<f64> {
        let _ = frames;
        None
    }
}

impl<C: Checker + ?Sized> Checker for Box<C> {
    fn in_collision(&mut self, frames: &[IsometryMatrix3<f64>]) -> bool {
        (**self).in_collision(frames)
    }

    fn distance(&mut self, frames: &[IsometryMatrix3<f64>]) -> Option<f64> {
        (**self).distance(frames)
    }
}

/// A checker that can be built from a chain, robot geometry and a scene, so that
/// [`RobotChecker`] can rebuild it when an object is attached or the scene changes.
///
/// ```
/// use reach_collision::{panda, Backend, ParryChecker, RobotChecker, Scene, SphereChecker};
/// use reach_kinematics::robots;
/// fn neutral_is_free<B: Backend>() -> Result<bool, reach_collision::CollisionError> {
///     let g = panda::geometry(&Default::default())?;
///     let mut c = RobotChecker::<B>::new(robots::panda(), g, Scene::new(), B::Options::default())?;
///     Ok(c.is_free(&robots::PANDA_NEUTRAL))
/// }
/// assert!(neutral_is_free::<SphereChecker>()? && neutral_is_free::<ParryChecker>()?);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
pub trait Backend: Checker + Sized {
    /// Build options (padding and the like).
    ///
    /// ```
    /// use reach_collision::{Backend, SphereChecker};
    /// let options = <SphereChecker as Backend>::Options::default();
    /// assert_eq!(options.padding, 0.0);
    /// ```
    type Options: Clone + Debug + Default;

    /// Builds the checker; the scene is in the chain's base frame.
    ///
    /// ```
    /// use reach_collision::{panda, Backend, Scene, SphereChecker};
    /// let g = panda::geometry(&Default::default())?;
    /// let built = SphereChecker::build(&reach_kinematics::robots::panda(), &g, &Scene::new(), &Default::default())?;
    /// assert!(built.sphere_count() > 0);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    fn build(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &Self::Options,
    ) -> Result<Self, CollisionError>;

    /// Replaces the scene (in the chain's base frame), every object of it enabled;
    /// `chain`, `geometry` and `options` are those the checker was built with (as
    /// [`RobotChecker::set_scene`] passes them). By default the checker is built again;
    /// [`SphereChecker`] keeps its robot model (the spheres, the self-collision pairs it
    /// proved apart, the sweep's speed bounds) and builds only the obstacles, about a twelfth
    /// of the time of a new build for the MBM Panda's 337 spheres in an MBM scene.
    ///
    /// ```
    /// use reach_collision::{panda, stacking_scene, Backend, Checker, Scene, SphereChecker};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let g = panda::geometry(&Default::default())?;
    /// let options = Default::default();
    /// let mut checker = SphereChecker::build(&chain, &g, &Scene::new(), &options)?;
    /// let mut data = chain.new_data();
    /// chain.update_frames(&[0.0, 1.7, 0.0, -0.3, 0.0, 2.0, 0.0], &mut data)?; // hand down
    /// assert!(!checker.in_collision(data.frames()));
    /// checker.set_scene(&chain, &g, &stacking_scene(), &options)?;
    /// assert!(checker.in_collision(data.frames())); // in the table
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    ///
    /// # Errors
    /// What [`Backend::build`] returns for this chain, geometry, scene and options.
    fn set_scene(
        &mut self,
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &Self::Options,
    ) -> Result<(), CollisionError> {
        *self = Self::build(chain, geometry, scene, options)?;
        Ok(())
    }

    /// Includes or leaves out the scene object at `index` (in `scene.objects()` order);
    /// out-of-range indices are ignored.
    ///
    /// ```
    /// use reach_collision::{panda, stacking_scene, Backend, Checker, ParryChecker, Primitive, Scene, Shape};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
    /// // A ball right at the flange: in collision until it is switched off.
    /// let mut scene = Scene::new();
    /// scene.add("ball", Primitive::at(Shape::sphere(0.02)?, data.frames()[7].translation.vector.into()))?;
    /// let mut c = ParryChecker::build(&chain, &panda::geometry(&Default::default())?, &scene, &Default::default())?;
    /// assert!(c.in_collision(data.frames()));
    /// c.set_object_enabled(0, false);
    /// assert!(!c.in_collision(data.frames()));
    /// c.set_object_enabled(5, false); // out of range: ignored
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    fn set_object_enabled(&mut self, index: usize, enabled: bool);

    /// Whether the `states` evenly spaced configurations after `from` on the straight
    /// joint-space line to `to` are all free: state `k` (1..=`states`, at least 1) is
    /// `from + k / states * (to - from)`, so `to` is checked and `from` is not. This is the
    /// meaning of `reach_planning::StateValidityChecker::is_segment_valid`, and what
    /// [`RobotChecker::edge_is_free`] calls.
    ///
    /// The default runs forward kinematics and [`Checker::in_collision`] one state at a
    /// time, `to` first and then the interior coarse to fine (see [`coarse_to_fine`]) so a
    /// blocked edge fails after few states, interpolating into `scratch` (the chain's dof
    /// entries; a shorter one makes it answer `false`). A backend that checks many states
    /// at once overrides it: [`SphereChecker`] runs eight states per SIMD group. End points
    /// the chain rejects (wrong length, NaN) make it answer `false`.
    ///
    /// ```
    /// use reach_collision::{panda, stacking_scene, Backend, ParryChecker};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let g = panda::geometry(&Default::default())?;
    /// let mut parry = ParryChecker::build(&chain, &g, &stacking_scene(), &Default::default())?;
    /// let (mut data, mut scratch) = (chain.new_data(), [0.0; 7]);
    /// let mut turned = robots::PANDA_NEUTRAL;
    /// turned[0] = 1.0;
    /// let down = [0.0, 1.7, 0.0, -0.3, 0.0, 2.0, 0.0]; // the hand in the table
    /// assert!(parry.segment_is_free(&chain, &mut data, &robots::PANDA_NEUTRAL, &turned, 32, &mut scratch));
    /// assert!(!parry.segment_is_free(&chain, &mut data, &robots::PANDA_NEUTRAL, &down, 32, &mut scratch));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    fn segment_is_free(
        &mut self,
        chain: &Chain,
        data: &mut ChainData,
        from: &[f64],
        to: &[f64],
        states: usize,
        scratch: &mut [f64],
    ) -> bool {
        let dof = chain.dof();
        let Some(q) = scratch.get_mut(..dof) else {
            return false;
        };
        if from.len() != dof || to.len() != dof {
            return false;
        }
        let n = states.max(1);
        coarse_to_fine(n, |k| {
            let t = k as f64 / n as f64;
            for ((out, a), b) in q.iter_mut().zip(from).zip(to) {
                // Exact at t = 1, so `to` is checked bit for bit.
                *out = (1.0 - t) * a + t * b;
            }
            chain.update_frames(q, data).is_ok() && !self.in_collision(data.frames())
        })
    }
}

/// Visits `k = 1..=n` in the order of [`Backend::segment_is_free`]'s default: `n` first,
/// then the largest power of two below `n`, then the odd multiples of each smaller power
/// of two (coarse to fine), stopping at the first `k` for which `visit` is `false`.
/// Returns whether every visit passed. Each index is visited once, without allocating.
///
/// ```
/// let mut order = Vec::new();
/// assert!(reach_collision::coarse_to_fine(6, |k| { order.push(k); true }));
/// assert_eq!(order, [6, 4, 2, 1, 3, 5]);
/// assert!(!reach_collision::coarse_to_fine(6, |k| k != 4));
/// ```
pub fn coarse_to_fine(n: usize, mut visit: impl FnMut(usize) -> bool) -> bool {
    if n == 0 {
        return true;
    }
    if !visit(n) {
        return false;
    }
    // Every k < n has a unique largest power-of-two divisor `step`: visit it at that level.
    let mut step = 1usize << (usize::BITS - 1 - n.leading_zeros());
    let mut stride = step;
    loop {
        let mut k = step;
        while k < n {
            if !visit(k) {
                return false;
            }
            k += stride;
        }
        if step == 1 {
            return true;
        }
        stride = step;
        step /= 2;
    }
}

/// A chain, its scratch data, the robot's geometry and a scene behind one backend: answers
/// "is configuration `q` free?" and "how far from contact is it?".
///
/// Planners use it through a closure (`|q: &[f64]| checker.is_free(q)`), or, with this
/// crate's `planning` feature, as a `reach_planning::StateValidityChecker` whose edge checks
/// go to [`RobotChecker::edge_is_free`] (SIMD batches with the sphere backend). After
/// construction no query allocates.
///
/// ```
/// use reach_collision::{panda, stacking_scene, ParryChecker, RobotChecker, SphereChecker};
/// use reach_kinematics::robots;
/// let geometry = panda::geometry(&Default::default())?;
/// let mut spheres = RobotChecker::<SphereChecker>::new(robots::panda(), geometry.clone(), stacking_scene(), Default::default())?;
/// let mut parry = RobotChecker::<ParryChecker>::new(robots::panda(), geometry, stacking_scene(), Default::default())?;
/// let q = robots::PANDA_NEUTRAL;
/// assert!(spheres.is_free(&q) && parry.is_free(&q));
/// let clearance = parry.distance(&q)?.unwrap();
/// assert!(clearance > 0.05 && clearance >= spheres.distance(&q)?.unwrap());
/// let mut validity = |q: &[f64]| spheres.is_free(q);
/// assert!(!validity(&[0.0, 1.7, 0.0, -0.3, 0.0, 2.0, 0.0])); // the hand in the table
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug)]
pub struct RobotChecker<B: Backend> {
    chain: Chain,
    data: ChainData,
    geometry: RobotGeometry,
    scene: Scene,
    options: B::Options,
    enabled: Vec<bool>,
    /// One joint vector: the states of an edge checked one at a time are built here.
    scratch: Vec<f64>,
    backend: B,
}

impl<B: Backend> RobotChecker<B> {
    /// Builds the backend for `geometry` on `chain` against `scene` (in the chain's base
    /// frame).
    ///
    /// ```
    /// use reach_collision::{load_map, RobotChecker, Scene, SegmentChecker, SegmentOptions, RobotGeometry};
    /// use reach_kinematics::robots;
    /// // The course's model: joint-centre segments; the robot geometry is not used.
    /// let mut scene = Scene::new();
    /// for (i, b) in load_map("block 0.3 -0.1 0.0 0.5 0.1 0.3\n")?.iter().enumerate() {
    ///     let (lo, hi) = (b.min(), b.max());
    ///     let half = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), 0.5 * (hi[2] - lo[2])];
    ///     let centre = [lo[0] + half[0], lo[1] + half[1], lo[2] + half[2]];
    ///     scene.add(&format!("block{i}"), reach_collision::Primitive::at(reach_collision::Shape::cuboid(half)?, centre))?;
    /// }
    /// let options = SegmentOptions { padding: 0.05 };
    /// let mut c = RobotChecker::<SegmentChecker>::new(robots::panda(), RobotGeometry::new(), scene, options)?;
    /// assert!(c.is_free(&robots::PANDA_NEUTRAL));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn new(
        chain: Chain,
        geometry: RobotGeometry,
        scene: Scene,
        options: B::Options,
    ) -> Result<RobotChecker<B>, CollisionError> {
        let backend = B::build(&chain, &geometry, &scene, &options)?;
        let data = chain.new_data();
        let enabled = vec![true; scene.objects().len()];
        Ok(RobotChecker {
            scratch: vec![0.0; chain.dof()],
            chain,
            data,
            geometry,
            scene,
            options,
            enabled,
            backend,
        })
    }

    /// Sets the position of one of the chain's extra joints (a gripper's finger joint,
    /// [`Chain::extra_joints`]) for every later check: the frames off the path move with it.
    ///
    /// # Errors
    /// An unknown joint or a value outside its limits
    /// ([`CollisionError::Kinematics`]).
    ///
    /// ```
    /// use reach_collision::{Body, ParryChecker, Primitive, RobotChecker, RobotGeometry, Scene, Shape};
    /// use reach_kinematics::{robots, Chain};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// let mut g = RobotGeometry::new();
    /// let pad = |side: f64| Primitive::at(Shape::sphere(0.012).unwrap(), [0.0, -side * 0.01, 0.03]);
    /// g.add_body(Body::new("left", "panda_leftfinger", vec![pad(1.0)]))?;
    /// g.add_body(Body::new("right", "panda_rightfinger", vec![pad(-1.0)]))?;
    /// let mut c = RobotChecker::<ParryChecker>::new(chain, g, Scene::new(), Default::default())?;
    /// assert!(!c.is_free(&robots::PANDA_NEUTRAL)); // closed: the pads overlap
    /// c.set_extra_position("panda_finger_joint1", 0.03)?;
    /// assert!(c.is_free(&robots::PANDA_NEUTRAL));
    /// assert!(c.set_extra_position("panda_finger_joint1", 0.5).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn set_extra_position(&mut self, joint: &str, value: f64) -> Result<(), CollisionError> {
        self.chain
            .set_extra_position(&mut self.data, joint, value)?;
        Ok(())
    }

    /// Whether `q` is collision free; a `q` the chain rejects (wrong length, NaN) is not.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// assert!(c.is_free(&reach_kinematics::robots::PANDA_NEUTRAL));
    /// assert!(!c.is_free(&[0.0; 6]) && !c.is_free(&[f64::NAN; 7]));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn is_free(&mut self, q: &[f64]) -> bool {
        match self.chain.update_frames(q, &mut self.data) {
            Ok(()) => !self.backend.in_collision(self.data.frames()),
            Err(_) => false,
        }
    }

    /// Whether `q` is in collision, or why `q` cannot be checked.
    ///
    /// ```
    /// use reach_collision::{panda, RobotChecker, Scene, SphereChecker, CollisionError};
    /// let g = panda::geometry(&Default::default())?;
    /// let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, Scene::new(), Default::default())?;
    /// assert!(matches!(c.in_collision(&[0.0; 3]), Err(CollisionError::Kinematics(_))));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn in_collision(&mut self, q: &[f64]) -> Result<bool, CollisionError> {
        self.chain.update_frames(q, &mut self.data)?;
        Ok(self.backend.in_collision(self.data.frames()))
    }

    /// Whether the edge `from -> to` is free at `states` evenly spaced states after `from`
    /// (state `k` of 1..=`states` is `from + k / states * (to - from)`: `to` is checked,
    /// `from` is not; `states` of 0 counts as 1). The hook for a planner's motion
    /// validator, through [`Backend::segment_is_free`]: the sphere backend checks eight
    /// states per SIMD group, the others one at a time, `to` first and then coarse to
    /// fine. End points of the wrong length or with non-finite values give `false`.
    ///
    /// ```
    /// use reach_collision::{panda, stacking_scene, ParryChecker, RobotChecker, SphereChecker};
    /// use reach_kinematics::robots::{self, PANDA_NEUTRAL};
    /// let g = panda::geometry(&Default::default())?;
    /// let mut spheres = RobotChecker::<SphereChecker>::new(robots::panda(), g.clone(), stacking_scene(), Default::default())?;
    /// let mut parry = RobotChecker::<ParryChecker>::new(robots::panda(), g, stacking_scene(), Default::default())?;
    /// let mut low = PANDA_NEUTRAL;
    /// low[1] = 1.7;
    /// low[3] = -0.3;
    /// let mut side = PANDA_NEUTRAL;
    /// side[0] = 0.5;
    /// assert!(spheres.edge_is_free(&PANDA_NEUTRAL, &side, 16) && parry.edge_is_free(&PANDA_NEUTRAL, &side, 16));
    /// assert!(!spheres.edge_is_free(&PANDA_NEUTRAL, &low, 16) && !parry.edge_is_free(&PANDA_NEUTRAL, &low, 16));
    /// assert!(!parry.edge_is_free(&PANDA_NEUTRAL, &[0.0; 6], 16));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn edge_is_free(&mut self, from: &[f64], to: &[f64], states: usize) -> bool {
        self.backend.segment_is_free(
            &self.chain,
            &mut self.data,
            from,
            to,
            states,
            &mut self.scratch,
        )
    }

    /// The backend's distance from contact at `q` (`None` if it cannot measure distances).
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// let d = c.distance(&reach_kinematics::robots::PANDA_NEUTRAL)?.unwrap();
    /// assert!(d > 0.0 && d < 0.2);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn distance(&mut self, q: &[f64]) -> Result<Option<f64>, CollisionError> {
        self.chain.update_frames(q, &mut self.data)?;
        Ok(self.backend.distance(self.data.frames()))
    }

    /// The chain.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// assert_eq!(c.chain().dof(), 7);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The chain data as of the last query (frames of the last `q`).
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// c.is_free(&reach_kinematics::robots::PANDA_SEED_CONFIGURATION);
    /// assert!((c.data().tool_pose().translation.vector.z - 0.5215).abs() < 1e-9);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn data(&self) -> &ChainData {
        &self.data
    }

    /// The robot's geometry.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// assert!(c.geometry().body("camera").is_some());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn geometry(&self) -> &RobotGeometry {
        &self.geometry
    }

    /// The scene.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// assert_eq!(c.scene().objects().len(), 14);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The backend.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// assert!(c.backend().sphere_count() > 0);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn backend(&self) -> &B {
        &self.backend
    }

    /// The backend, mutably (for backend-specific queries).
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// let q = reach_kinematics::robots::PANDA_NEUTRAL;
    /// assert!(c.backend_mut().edge_is_free(&q, &q, 1));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }

    /// Includes or leaves out a scene object by name (a block about to be grasped is not an
    /// obstacle for the grasp). Cheap: nothing is rebuilt.
    ///
    /// ```
    /// use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// let g = panda::geometry(&Default::default())?;
    /// let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// c.set_object_enabled("block_0", false)?;
    /// assert!(!c.object_enabled("block_0")? && c.object_enabled("block_1")?);
    /// assert!(c.set_object_enabled("block_9", false).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn set_object_enabled(&mut self, name: &str, enabled: bool) -> Result<(), CollisionError> {
        let index = self.object_index(name)?;
        self.enabled[index] = enabled;
        self.backend.set_object_enabled(index, enabled);
        Ok(())
    }

    /// Whether the named scene object is checked.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// assert!(c.object_enabled("tower_1")?);
    /// assert!(c.object_enabled("tower_9").is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn object_enabled(&self, name: &str) -> Result<bool, CollisionError> {
        Ok(self.enabled[self.object_index(name)?])
    }

    fn object_index(&self, name: &str) -> Result<usize, CollisionError> {
        self.scene
            .index_of(name)
            .ok_or_else(|| CollisionError::UnknownObject {
                name: name.to_owned(),
            })
    }

    /// Attaches an object to a link (see [`RobotGeometry::attach`]) and rebuilds the backend.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// use reach_collision::{Primitive, Shape};
    /// let block = Primitive::at(Shape::cuboid([0.0254; 3])?, [0.0, 0.0, 0.103]);
    /// c.attach("held", "panda_hand", vec![block], &["panda_leftfinger", "panda_rightfinger"])?;
    /// assert!(c.geometry().body("held").is_some());
    /// assert!(c.is_free(&reach_kinematics::robots::PANDA_NEUTRAL));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn attach(
        &mut self,
        name: &str,
        link: &str,
        primitives: Vec<Primitive>,
        touches: &[&str],
    ) -> Result<(), CollisionError> {
        let mut geometry = self.geometry.clone();
        geometry.attach(name, link, primitives, touches)?;
        self.set_geometry(geometry)
    }

    /// Removes an attached object (or any body) and rebuilds the backend.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// assert_eq!(c.detach("camera")?.link, "panda_hand");
    /// assert!(c.detach("camera").is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn detach(&mut self, name: &str) -> Result<Body, CollisionError> {
        let mut geometry = self.geometry.clone();
        let body = geometry.detach(name)?;
        self.set_geometry(geometry)?;
        Ok(body)
    }

    /// Replaces the robot geometry (new finger width, say) and rebuilds the backend;
    /// disabled objects stay disabled.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// use reach_collision::panda::PandaGeometryOptions;
    /// let closed = PandaGeometryOptions { finger_width: 0.0, ..Default::default() };
    /// c.set_geometry(panda::geometry(&closed)?)?;
    /// assert!(c.is_free(&reach_kinematics::robots::PANDA_NEUTRAL));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn set_geometry(&mut self, geometry: RobotGeometry) -> Result<(), CollisionError> {
        self.backend = self.rebuilt(&geometry, &self.scene)?;
        self.geometry = geometry;
        Ok(())
    }

    /// Replaces the scene ([`Backend::set_scene`]); every object of the new scene is enabled.
    ///
    /// ```
    /// # use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// # let g = panda::geometry(&Default::default())?;
    /// # let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// c.set_object_enabled("tower_0", false)?;
    /// c.set_scene(stacking_scene())?;
    /// assert!(c.object_enabled("tower_0")?);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn set_scene(&mut self, scene: Scene) -> Result<(), CollisionError> {
        self.backend
            .set_scene(&self.chain, &self.geometry, &scene, &self.options)?;
        self.enabled = vec![true; scene.objects().len()];
        self.scene = scene;
        Ok(())
    }

    fn rebuilt(&self, geometry: &RobotGeometry, scene: &Scene) -> Result<B, CollisionError> {
        let mut backend = B::build(&self.chain, geometry, scene, &self.options)?;
        for (i, on) in self.enabled.iter().enumerate() {
            backend.set_object_enabled(i, *on);
        }
        Ok(backend)
    }
}

impl RobotChecker<SphereChecker> {
    /// Index of the first colliding configuration among `configs` (stride = dof), checked
    /// eight at a time in SIMD lanes; `None` if all are free. See
    /// [`SphereChecker::first_collision`].
    ///
    /// ```
    /// use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
    /// use reach_kinematics::robots::PANDA_NEUTRAL;
    /// let g = panda::geometry(&Default::default())?;
    /// let mut c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, stacking_scene(), Default::default())?;
    /// let mut configs = PANDA_NEUTRAL.repeat(6);
    /// configs[5 * 7 + 1] = 1.7; // the sixth one reaches into the table
    /// configs[5 * 7 + 3] = -0.3;
    /// assert_eq!(c.first_collision(&configs), Some(5));
    /// assert_eq!(c.first_collision(&configs[..35]), None);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn first_collision(&mut self, configs: &[f64]) -> Option<usize> {
        self.backend
            .set_extra_positions(self.data.extra_positions());
        self.backend.first_collision(configs)
    }
}
