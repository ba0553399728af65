//! `reach.Scene` (obstacles from boxes, spheres and cylinders) and `reach.CollisionChecker`
//! (a robot's collision geometry against a scene, with planning and smoothing on it).

use crate::arrays::{array, rows, vector};
use crate::errors::{Input, OrRaise, input};
use crate::robot::Robot;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_collision::{
    ParryChecker, ParryOptions, Primitive, RobotChecker, RobotGeometry, Shape, SphereChecker,
    SphereOptions, panda, stacking_scene,
};
use reach_kinematics::Chain;
use reach_planning::{
    BiRrt, DiscreteMotionValidator, Hybrid, JointSpace, LinearPlanner, Path, PlanError, Planner,
    Problem, Rrt, RrtConnect, Simplifier, StateValidityChecker, Termination,
};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// Obstacles in the robot's base frame (m): boxes, spheres and cylinders.
#[pyclass(module = "reach")]
#[derive(Clone, Debug, Default)]
pub(crate) struct Scene {
    pub(crate) inner: reach_collision::Scene,
}

fn point(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vector3<f64>> {
    let v = vector(obj, name, 3)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// A rotation matrix from 9 values (row major), checked to be a rotation.
fn rotation(obj: &Bound<'_, PyAny>) -> PyResult<UnitQuaternion<f64>> {
    let f = crate::arrays::floats(obj, "rotation")?;
    if f.shape != [3, 3] {
        return Err(input(
            Input::Shape,
            format!(
                "rotation must have shape (3, 3), got {}",
                crate::arrays::shape_text(&f.shape)
            ),
        ));
    }
    let m = Matrix3::from_row_slice(&f.data);
    let defect = (m.transpose() * m - Matrix3::identity()).amax();
    if !defect.is_finite() || defect > 1e-6 || m.determinant() <= 0.0 {
        return Err(input(Input::Value, "rotation is not a rotation matrix"));
    }
    Ok(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(m),
    ))
}

/// The rotation taking z onto `axis`.
fn z_onto(axis: Vector3<f64>) -> PyResult<UnitQuaternion<f64>> {
    let norm = axis.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(input(Input::Value, "axis must be a finite non-zero vector"));
    }
    Ok(
        UnitQuaternion::rotation_between(&Vector3::z(), &(axis / norm)).unwrap_or_else(|| {
            // Opposite to z: half a turn about x.
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        }),
    )
}

impl Scene {
    fn add(
        &mut self,
        name: &str,
        shape: Shape,
        centre: Vector3<f64>,
        rotation: UnitQuaternion<f64>,
    ) -> PyResult<()> {
        let pose = Isometry3::from_parts(Translation3::from(centre), rotation);
        self.inner
            .add(name, Primitive::new(shape, pose))
            .or_raise()?;
        Ok(())
    }
}

#[pymethods]
impl Scene {
    /// An empty scene.
    #[new]
    fn py_new() -> Scene {
        Scene::default()
    }

    /// The stacking world of the competition (tables, platforms, turntable, blocks) in the
    /// blue Panda's base frame.
    #[staticmethod]
    fn stacking() -> Scene {
        Scene {
            inner: stacking_scene(),
        }
    }

    /// A scene from reach-collision's JSON description.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Scene> {
        Ok(Scene {
            inner: reach_collision::Scene::from_json_str(text).or_raise()?,
        })
    }

    /// The scene as reach-collision's JSON description.
    fn to_json(&self) -> PyResult<String> {
        self.inner.to_json_string().or_raise()
    }

    /// Adds a box of `half_extents` (m) centred at `center`, turned by `rotation` (3 x 3).
    #[pyo3(signature = (name, half_extents, center, rotation=None))]
    fn add_box(
        &mut self,
        name: &str,
        half_extents: &Bound<'_, PyAny>,
        center: &Bound<'_, PyAny>,
        rotation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let h = point(half_extents, "half_extents")?;
        let shape = Shape::cuboid([h.x, h.y, h.z]).or_raise()?;
        let r = rotation
            .map(self::rotation)
            .transpose()?
            .unwrap_or_default();
        self.add(name, shape, point(center, "center")?, r)
    }

    /// Adds a sphere of `radius` (m) centred at `center`.
    fn add_sphere(&mut self, name: &str, radius: f64, center: &Bound<'_, PyAny>) -> PyResult<()> {
        let shape = Shape::sphere(radius).or_raise()?;
        self.add(
            name,
            shape,
            point(center, "center")?,
            UnitQuaternion::identity(),
        )
    }

    /// Adds a solid cylinder of `radius` and `length` (m) centred at `center`, along `axis`.
    #[pyo3(signature = (name, radius, length, center, axis=None))]
    fn add_cylinder(
        &mut self,
        name: &str,
        radius: f64,
        length: f64,
        center: &Bound<'_, PyAny>,
        axis: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let shape = Shape::cylinder(radius, 0.5 * length).or_raise()?;
        let axis = axis
            .map(|a| point(a, "axis"))
            .transpose()?
            .unwrap_or_else(Vector3::z);
        self.add(name, shape, point(center, "center")?, z_onto(axis)?)
    }

    /// Removes the object called `name`.
    fn remove(&mut self, name: &str) -> PyResult<()> {
        self.inner.remove(name).or_raise()?;
        Ok(())
    }

    /// The objects' names, in order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner
            .objects()
            .iter()
            .map(|o| o.name.clone())
            .collect()
    }

    fn __len__(&self) -> usize {
        self.inner.objects().len()
    }

    fn __repr__(&self) -> String {
        format!("Scene({} objects)", self.inner.objects().len())
    }
}

/// One of reach-collision's backends on a robot and scene.
#[derive(Debug)]
enum Backend {
    Spheres(Box<RobotChecker<SphereChecker>>),
    Parry(Box<RobotChecker<ParryChecker>>),
}

impl Backend {
    fn validity(&mut self) -> &mut dyn StateValidityChecker {
        match self {
            Backend::Spheres(c) => c.as_mut(),
            Backend::Parry(c) => c.as_mut(),
        }
    }

    fn in_collision(&mut self, q: &[f64]) -> Result<bool, reach_collision::CollisionError> {
        match self {
            Backend::Spheres(c) => c.in_collision(q),
            Backend::Parry(c) => c.in_collision(q),
        }
    }

    fn distance(&mut self, q: &[f64]) -> Result<Option<f64>, reach_collision::CollisionError> {
        match self {
            Backend::Spheres(c) => c.distance(q),
            Backend::Parry(c) => c.distance(q),
        }
    }

    fn set_object_enabled(
        &mut self,
        name: &str,
        on: bool,
    ) -> Result<(), reach_collision::CollisionError> {
        match self {
            Backend::Spheres(c) => c.set_object_enabled(name, on),
            Backend::Parry(c) => c.set_object_enabled(name, on),
        }
    }
}

/// A robot's collision geometry checked against a scene (reach-collision's `RobotChecker`),
/// and planning on it (reach-planning).
#[pyclass(module = "reach", frozen)]
#[derive(Debug)]
pub(crate) struct CollisionChecker {
    chain: Arc<Chain>,
    space: JointSpace,
    backend: Mutex<Backend>,
}

fn planner(name: &str, resolution: Option<f64>) -> Result<Box<dyn Planner + Send>, PyErr> {
    let Some(r) = resolution else {
        return match name {
            "rrt" => Ok(Box::new(Rrt::default())),
            "birrt" => Ok(Box::new(BiRrt::default())),
            "rrt-connect" => Ok(Box::new(RrtConnect::default())),
            "hybrid" => Ok(Box::new(Hybrid::default())),
            "linear" => Ok(Box::new(LinearPlanner::new())),
            _ => Err(input(
                Input::Value,
                format!("unknown planner {name:?} (rrt, birrt, rrt-connect, hybrid, linear)"),
            )),
        };
    };
    let motion = DiscreteMotionValidator::new(r).or_raise()?;
    let boxed: Box<dyn Planner + Send> = match name {
        "rrt" => Box::new(Rrt::default().with_motion_validator(motion)),
        "birrt" => Box::new(BiRrt::default().with_motion_validator(motion)),
        "rrt-connect" => Box::new(RrtConnect::default().with_motion_validator(motion)),
        "hybrid" => Box::new(Hybrid::default().with_motion_validator(motion)),
        "linear" => Box::new(LinearPlanner::new().with_motion_validator(motion)),
        _ => return planner(name, None),
    };
    Ok(boxed)
}

impl CollisionChecker {
    fn lock(&self) -> MutexGuard<'_, Backend> {
        self.backend.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn path(&self, path: &Bound<'_, PyAny>) -> PyResult<Path> {
        let (_, flat) = rows(path, "path", self.chain.dof())?;
        let path = Path::from_flat(self.chain.dof(), flat).or_raise()?;
        path.check_in(&self.space).or_raise()?;
        Ok(path)
    }

    fn path_array<'py>(
        &self,
        py: Python<'py>,
        path: &Path,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[path.len(), path.dof()], path.as_flat().to_vec())
    }
}

#[pymethods]
impl CollisionChecker {
    /// Checks `robot` against `scene`. `geometry`: a path to reach-collision's geometry
    /// file (JSON or TOML), or None for the Panda's built-in geometry. `backend`: "spheres"
    /// (fast, conservative sphere cover) or "parry" (exact primitives); `padding` (m) grows
    /// the robot. Objects named in `ignore` are disabled.
    #[new]
    #[pyo3(signature = (robot, scene, geometry=None, backend="spheres", padding=0.0, ignore=Vec::new()))]
    fn py_new(
        robot: &Robot,
        scene: &Scene,
        geometry: Option<std::path::PathBuf>,
        backend: &str,
        padding: f64,
        ignore: Vec<String>,
    ) -> PyResult<CollisionChecker> {
        let geometry = match geometry {
            Some(path) => RobotGeometry::from_path(path).or_raise()?,
            None if robot.panda => panda::geometry(&Default::default()).or_raise()?,
            None => {
                return Err(input(
                    Input::Value,
                    "geometry (a JSON or TOML geometry file) is needed for a robot other than the Panda",
                ));
            }
        };
        let chain = (*robot.chain).clone();
        let scene = scene.inner.clone();
        let mut backend = match backend {
            "spheres" => {
                let options = SphereOptions {
                    padding,
                    ..Default::default()
                };
                let c = RobotChecker::new(chain, geometry, scene, options).or_raise()?;
                Backend::Spheres(Box::new(c))
            }
            "parry" => {
                let options = ParryOptions {
                    padding,
                    ..Default::default()
                };
                let c = RobotChecker::new(chain, geometry, scene, options).or_raise()?;
                Backend::Parry(Box::new(c))
            }
            _ => {
                return Err(input(
                    Input::Value,
                    format!("unknown backend {backend:?} (spheres, parry)"),
                ));
            }
        };
        for name in &ignore {
            backend.set_object_enabled(name, false).or_raise()?;
        }
        let space = JointSpace::new(
            robot.chain.lower_limits().to_vec(),
            robot.chain.upper_limits().to_vec(),
        )
        .or_raise()?;
        Ok(CollisionChecker {
            chain: robot.chain.clone(),
            space,
            backend: Mutex::new(backend),
        })
    }

    /// Whether the robot at `q` touches the scene or itself.
    fn in_collision(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        let q = vector(q, "q", self.chain.dof())?;
        self.lock().in_collision(&q).or_raise()
    }

    /// `in_collision` for every row of `qs` (N, dof): (N,) booleans. Releases the GIL.
    fn in_collision_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let dof = self.chain.dof();
        let (_, qs) = rows(qs, "qs", dof)?;
        let out = py.detach(|| {
            let mut backend = self.lock();
            qs.chunks_exact(dof.max(1))
                .enumerate()
                .map(|(i, q)| backend.in_collision(q).map_err(|e| (i, e.to_string())))
                .collect::<Result<Vec<bool>, _>>()
        });
        let out =
            out.map_err(|(i, m)| crate::errors::CollisionError::new_err(format!("qs[{i}]: {m}")))?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// The distance (m) between the robot at `q` and the nearest obstacle or other link
    /// (negative or zero in contact), or None where the backend cannot measure one.
    fn distance(&self, q: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
        let q = vector(q, "q", self.chain.dof())?;
        self.lock().distance(&q).or_raise()
    }

    /// Enables or disables the scene object `name`.
    fn set_object_enabled(&self, name: &str, enabled: bool) -> PyResult<()> {
        self.lock().set_object_enabled(name, enabled).or_raise()
    }

    /// Plans a collision-free joint path from `start` to `goal`: an (N, dof) array of
    /// waypoints, start and goal included. `planner`: "rrt-connect", "rrt", "birrt",
    /// "hybrid" or "linear"; `seed` seeds the sampler (same seed, same path); `timeout` (s)
    /// and `max_iterations` bound the search; `resolution` (rad) is the edge-check step.
    /// Raises PlanError (invalid start or goal, timeout, no path). Releases the GIL.
    #[pyo3(signature = (start, goal, planner="rrt-connect", seed=0, timeout=1.0, max_iterations=None, resolution=None))]
    #[allow(clippy::too_many_arguments)]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
        planner: &str,
        seed: u64,
        timeout: f64,
        max_iterations: Option<u64>,
        resolution: Option<f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let dof = self.chain.dof();
        let start = vector(start, "start", dof)?;
        let goal = vector(goal, "goal", dof)?;
        let timeout = crate::arrays::positive(timeout, "timeout")?;
        let mut planner = self::planner(planner, resolution)?;
        let path = py.detach(move || {
            let problem = Problem::new(self.space.clone(), start, goal)?;
            let mut stop = Termination::time(Duration::from_secs_f64(timeout.min(1e9)));
            if let Some(n) = max_iterations {
                stop = stop.with_iterations(n);
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut backend = self.lock();
            planner.solve(&problem, backend.validity(), &mut rng, &mut stop)
        });
        self.path_array(py, &path.or_raise()?)
    }

    /// Shortens `path` (N, dof): greedy vertex reduction, then `attempts` random shortcuts
    /// (seeded by `seed`), every new edge checked at `resolution` (rad). Returns the new
    /// waypoints; start and end are kept.
    #[pyo3(signature = (path, seed=0, attempts=100, resolution=1.0/32.0))]
    fn smooth<'py>(
        &self,
        py: Python<'py>,
        path: &Bound<'py, PyAny>,
        seed: u64,
        attempts: usize,
        resolution: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let mut path = self.path(path)?;
        let mut motion = DiscreteMotionValidator::new(resolution).or_raise()?;
        let result: Result<Path, PlanError> = py.detach(|| {
            let mut backend = self.lock();
            let mut simplifier = Simplifier::new();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let validity = backend.validity();
            simplifier.reduce_vertices(&mut path, &self.space, validity, &mut motion);
            simplifier.shortcut(
                &mut path,
                &self.space,
                validity,
                &mut motion,
                &mut rng,
                attempts,
            );
            Ok(path)
        });
        self.path_array(py, &result.or_raise()?)
    }

    /// Whether every edge of `path` (N, dof) is free, checked at `resolution` (rad).
    #[pyo3(signature = (path, resolution=1.0/32.0))]
    fn is_path_free(
        &self,
        py: Python<'_>,
        path: &Bound<'_, PyAny>,
        resolution: f64,
    ) -> PyResult<bool> {
        let path = self.path(path)?;
        let motion = DiscreteMotionValidator::new(resolution).or_raise()?;
        Ok(py.detach(|| {
            let mut backend = self.lock();
            let validity = backend.validity();
            let first = path.first().is_some_and(|q| validity.is_valid(q));
            first
                && path.segments().all(|(a, b)| {
                    let n = motion.states_for(self.space.distance(a, b));
                    let mut scratch = vec![0.0; a.len()];
                    validity.is_segment_valid(a, b, n, &mut scratch)
                })
        }))
    }
}
