//! Collision geometry of the Franka Emika Panda with its hand, for the chain of
//! [`reach_kinematics::robots::panda`].
//!
//! The arm links are the capsules Franka publishes for the Panda's own self-collision model
//! (`franka_description`, at zero safety distance), in each URDF link frame: radius 0.06 m
//! along the shoulder and elbow, 0.05 m at the wrist, 0.04 m at the flange, one extra thin
//! capsule along the forearm's offset. Two changes: link 1's capsule starts 0.14 m above the
//! base instead of at the floor, and link 0 carries that lower column instead (a capsule up
//! to 0.18 m), so the moving link never dips into the table; link 0 itself (bolted to the table) is not checked against
//! the world. The hand is Franka's capsule across the hand body; each finger is a box
//! (0.02 x 0.02 x 0.054 m, inner face at half the opening width, from the finger joint at
//! 0.0584 m); the wrist camera is a 0.09 x 0.025 x 0.025 m box at `ee_from_camera`.
//!
//! ```
//! use reach_collision::panda;
//! let g = panda::geometry(&Default::default())?;
//! assert!(g.bodies().iter().all(|b| reach_kinematics::robots::panda().link(&b.link).is_some()));
//! # Ok::<(), reach_collision::CollisionError>(())
//! ```

use crate::error::{CollisionError, non_negative};
use crate::geometry::{Body, RobotGeometry};
use crate::shape::{Primitive, Shape};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion};
use reach_kinematics::robots::{PANDA_FINGER_TRAVEL, PANDA_TCP_OFFSET};

/// Height of the finger joints above the hand frame (m).
///
/// ```
/// assert!(reach_collision::panda::FINGER_BASE < reach_kinematics::robots::PANDA_TCP_OFFSET);
/// ```
pub const FINGER_BASE: f64 = 0.0584;
/// Length of a finger from its joint to its tip (m).
///
/// ```
/// use reach_collision::panda::{FINGER_BASE, FINGER_LENGTH};
/// // The fingertips reach just past the tool point.
/// assert!(FINGER_BASE + FINGER_LENGTH > reach_kinematics::robots::PANDA_TCP_OFFSET);
/// ```
pub const FINGER_LENGTH: f64 = 0.054;
/// Thickness of a finger across the grip, and its width along the hand's x (m).
///
/// ```
/// assert_eq!(reach_collision::panda::FINGER_THICKNESS, 0.02);
/// ```
pub const FINGER_THICKNESS: f64 = 0.02;
/// Half extents of the wrist camera's box in the camera frame (m).
///
/// ```
/// let [x, y, z] = reach_collision::panda::CAMERA_HALF_EXTENTS;
/// assert!(x > y && y == z);
/// ```
pub const CAMERA_HALF_EXTENTS: [f64; 3] = [0.045, 0.0125, 0.0125];

/// The simulator's `ee_from_camera` (`shared/world.md`): camera 0.05 m along the tool's x
/// and 0.06 m back along its z, turned 90 degrees about z.
///
/// ```
/// let c = reach_collision::panda::sim_ee_from_camera();
/// assert!((c.translation.vector - nalgebra::Vector3::new(0.05, 0.0, -0.06)).norm() < 1e-15);
/// assert!((c * nalgebra::Vector3::x() - nalgebra::Vector3::y()).norm() < 1e-15);
/// ```
pub fn sim_ee_from_camera() -> Isometry3<f64> {
    let r = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Isometry3::from_parts(Translation3::new(0.05, 0.0, -0.06), rotation)
}

/// What varies between Panda set-ups.
///
/// ```
/// use reach_collision::panda::{self, PandaGeometryOptions};
/// let options = PandaGeometryOptions::default();
/// assert_eq!(options.finger_width, 0.08);
/// let no_camera = panda::geometry(&PandaGeometryOptions { ee_from_camera: None, ..options })?;
/// assert!(no_camera.body("camera").is_none());
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PandaGeometryOptions {
    /// Opening between the fingers, 0 to 0.08 m.
    pub finger_width: f64,
    /// Pose of the wrist camera in the tool (end-effector) frame; `None` for no camera.
    pub ee_from_camera: Option<Isometry3<f64>>,
}

impl Default for PandaGeometryOptions {
    /// Fingers fully open, the simulator's camera.
    fn default() -> Self {
        PandaGeometryOptions {
            finger_width: 2.0 * PANDA_FINGER_TRAVEL,
            ee_from_camera: Some(sim_ee_from_camera()),
        }
    }
}

fn capsule(a: [f64; 3], b: [f64; 3], radius: f64) -> Result<Primitive, CollisionError> {
    Primitive::capsule_between(Point3::from(a), Point3::from(b), radius)
}

fn arm_bodies() -> Result<Vec<Body>, CollisionError> {
    let column = capsule([0.0, 0.0, 0.06], [0.0, 0.0, 0.12], 0.06)?;
    let links: [(&str, Vec<Primitive>); 8] = [
        (
            "panda_link0",
            vec![
                capsule([-0.09, 0.0, 0.06], [-0.06, 0.0, 0.06], 0.06)?,
                column,
            ],
        ),
        (
            "panda_link1",
            vec![capsule([0.0, 0.0, -0.19], [0.0, 0.0, -0.05], 0.06)?],
        ),
        (
            "panda_link2",
            vec![capsule([0.0, 0.0, -0.06], [0.0, 0.0, 0.06], 0.06)?],
        ),
        (
            "panda_link3",
            vec![capsule([0.0, 0.0, -0.22], [0.0, 0.0, -0.07], 0.06)?],
        ),
        (
            "panda_link4",
            vec![capsule([0.0, 0.0, -0.06], [0.0, 0.0, 0.06], 0.06)?],
        ),
        (
            "panda_link5",
            vec![
                capsule([0.0, 0.0, -0.31], [0.0, 0.0, -0.21], 0.06)?,
                capsule([0.0, 0.08, -0.20], [0.0, 0.08, -0.06], 0.025)?,
            ],
        ),
        (
            "panda_link6",
            vec![capsule([0.0, 0.0, -0.07], [0.0, 0.0, 0.01], 0.05)?],
        ),
        (
            "panda_link7",
            vec![capsule([0.0, 0.0, -0.06], [0.0, 0.0, 0.08], 0.04)?],
        ),
    ];
    Ok(links
        .into_iter()
        .map(|(name, shapes)| Body::new(name, name, shapes))
        .collect())
}

/// The hand body, both fingers at `width`, and the camera, all on `panda_hand`.
fn hand_bodies(options: &PandaGeometryOptions) -> Result<Vec<Body>, CollisionError> {
    let width = options.finger_width;
    let max = 2.0 * PANDA_FINGER_TRAVEL;
    if non_negative(|| "finger width".into(), width)? > max {
        return Err(CollisionError::InvalidSize {
            what: format!("finger width (at most {max})"),
            value: width,
        });
    }
    let hand = capsule([0.0, -0.05, 0.04], [0.0, 0.05, 0.04], 0.04)?;
    let half = [
        0.5 * FINGER_THICKNESS,
        0.5 * FINGER_THICKNESS,
        0.5 * FINGER_LENGTH,
    ];
    let finger = |side: f64| -> Result<Primitive, CollisionError> {
        let y = side * (0.5 * width + half[1]);
        Ok(Primitive::at(
            Shape::cuboid(half)?,
            [0.0, y, FINGER_BASE + half[2]],
        ))
    };
    let mut bodies = vec![
        Body::new("panda_hand", "panda_hand", vec![hand]),
        Body::new("panda_leftfinger", "panda_hand", vec![finger(1.0)?]),
        Body::new("panda_rightfinger", "panda_hand", vec![finger(-1.0)?]),
    ];
    if let Some(ee_from_camera) = options.ee_from_camera {
        crate::shape::check_pose("the camera", &ee_from_camera)?;
        let hand_from_camera = Isometry3::translation(0.0, 0.0, PANDA_TCP_OFFSET) * ee_from_camera;
        let camera = Primitive::new(Shape::cuboid(CAMERA_HALF_EXTENTS)?, hand_from_camera);
        bodies.push(Body::new("camera", "panda_hand", vec![camera]));
    }
    Ok(bodies)
}

/// The Panda's geometry: `panda_link0` to `panda_link7`, `panda_hand`, `panda_leftfinger`,
/// `panda_rightfinger` and (if asked for) `camera`. Adjacent links may touch, and so may
/// links 1 and 3 (their capsules overlap at the shoulder); link 0 is not checked against the
/// world.
///
/// ```
/// use reach_collision::panda::{self, PandaGeometryOptions};
/// let g = panda::geometry(&PandaGeometryOptions { finger_width: 0.05, ee_from_camera: None })?;
/// assert_eq!(g.bodies().len(), 11);
/// assert!(!g.body("panda_link0").unwrap().check_world);
/// assert!(panda::geometry(&PandaGeometryOptions { finger_width: 0.09, ..Default::default() }).is_err());
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
pub fn geometry(options: &PandaGeometryOptions) -> Result<RobotGeometry, CollisionError> {
    let mut geometry = RobotGeometry::new();
    for body in arm_bodies()?.into_iter().chain(hand_bodies(options)?) {
        geometry.add_body(body)?;
    }
    geometry.set_world_check("panda_link0", false)?;
    // Franka's capsules for links 1 and 3 overlap around the shoulder over a quarter of
    // joint 2's range; the real links are shaped to pass each other there.
    geometry.allow("panda_link1", "panda_link3")?;
    Ok(geometry)
}

/// How far MotionBenchMaker fixes each finger joint from the hand's centre line (m): its
/// URDF sets both finger joints to 6.5 cm (past Franka's 4 cm travel).
///
/// ```
/// assert!(reach_collision::panda::MBM_FINGER_OFFSET > reach_kinematics::robots::PANDA_FINGER_TRAVEL);
/// ```
pub const MBM_FINGER_OFFSET: f64 = 0.065;

/// The Panda as MotionBenchMaker (and VAMP's benchmark) models it: arm and hand, no camera,
/// each finger joint fixed 6.5 cm from the centre line, in the frames of
/// [`reach_kinematics::robots::panda`] (MBM's scenes are in `panda_link0`). The arm links
/// carry [`geometry`]'s capsules (Franka's self-collision capsules), two of them cut back
/// to where MBM's meshes end: link 5's offset capsule ends 0.205 m below its frame (Franka's
/// 0.225; the mesh's offset part ends at 0.2008) and link 7's capsule 0.09 m below its frame
/// (Franka's 0.10; link 6's mesh reaches 0.082 along that axis, link 7's own starts 0.052
/// above the frame). The hand is the box around Franka's hand collision mesh between
/// y = +-0.09 (x +-0.0317, z -0.026 to 0.066 m) and, beyond, to y = +-0.104, the narrower
/// box around the mesh's ends (x +-0.0239, z -0.0172 to 0.066 m); each finger is the box
/// around Franka's finger mesh (0.021 x 0.0264 x 0.0538 m from the finger joint outwards).
/// Every vertex of those meshes lies in these shapes; the cuts free three MBM goals
/// (`table_under_pick` 037, 073, 091) that the meshes leave free and Franka's capsules or
/// the hand's bounding box did not.
///
/// A model built from the description files with generated spheres (`--urdf` in the
/// planning benchmark) is the other way to get this robot; this one needs no files.
///
/// ```
/// use reach_collision::panda;
/// let g = panda::mbm_geometry()?;
/// assert!(g.body("camera").is_none() && g.body("panda_leftfinger").is_some());
/// assert_eq!(g.bodies().len(), 11);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
pub fn mbm_geometry() -> Result<RobotGeometry, CollisionError> {
    let mut geometry = RobotGeometry::new();
    let hand = Primitive::at(Shape::cuboid([0.0317, 0.09, 0.046])?, [0.0, 0.0, 0.02]);
    // The mesh's ends (|y| > 0.09) are narrower and do not reach its bottom.
    let end = |side: f64| -> Result<Primitive, CollisionError> {
        let (z0, z1) = (-0.0172, 0.066);
        Ok(Primitive::at(
            Shape::cuboid([0.0239, 0.007, 0.5 * (z1 - z0)])?,
            [0.0, side * 0.097, 0.5 * (z0 + z1)],
        ))
    };
    let finger = |side: f64| -> Result<Primitive, CollisionError> {
        let half = [0.0105, 0.0132, 0.0269];
        let y = side * (MBM_FINGER_OFFSET + half[1]);
        Ok(Primitive::at(
            Shape::cuboid(half)?,
            [0.0, y, FINGER_BASE + half[2]],
        ))
    };
    let hand_bodies = [
        Body::new(
            "panda_hand",
            "panda_hand",
            vec![hand, end(1.0)?, end(-1.0)?],
        ),
        Body::new("panda_leftfinger", "panda_hand", vec![finger(1.0)?]),
        Body::new("panda_rightfinger", "panda_hand", vec![finger(-1.0)?]),
    ];
    let mut arm = arm_bodies()?;
    for body in &mut arm {
        match body.name.as_str() {
            "panda_link5" => {
                body.primitives[1] = capsule([0.0, 0.08, -0.18], [0.0, 0.08, -0.06], 0.025)?
            }
            "panda_link7" => {
                body.primitives[0] = capsule([0.0, 0.0, -0.05], [0.0, 0.0, 0.08], 0.04)?
            }
            _ => {}
        }
    }
    for body in arm.into_iter().chain(hand_bodies) {
        geometry.add_body(body)?;
    }
    geometry.set_world_check("panda_link0", false)?;
    geometry.allow("panda_link1", "panda_link3")?;
    Ok(geometry)
}
