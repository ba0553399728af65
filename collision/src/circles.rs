//! The seed's 2-D check (its section 2.4): the gripper seen from above as eight small
//! circles, blocks as circles, and a count of the gripper circles that hit a block for a
//! candidate gripper pose. The stacking task uses it to choose a grasp yaw.

use crate::error::{CollisionError, positive};
use crate::panda::FINGER_THICKNESS;
use reach_kinematics::robots::PANDA_FINGER_TRAVEL;

/// A circle in the plane (m).
///
/// ```
/// let c = reach_collision::Circle { x: 1.0, y: 2.0, radius: 0.5 };
/// assert!(c.touches(&c));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub radius: f64,
}

impl Circle {
    /// Whether two circles intersect: the distance between centres is at most the sum of
    /// the radii (the seed's test; touching counts).
    ///
    /// ```
    /// use reach_collision::Circle;
    /// let a = Circle { x: 0.0, y: 0.0, radius: 1.0 };
    /// assert!(a.touches(&Circle { x: 2.0, y: 0.0, radius: 1.0 }));
    /// assert!(!a.touches(&Circle { x: 2.0, y: 0.0, radius: 0.999 }));
    /// ```
    pub fn touches(&self, other: &Circle) -> bool {
        let reach = self.radius + other.radius;
        let (dx, dy) = (self.x - other.x, self.y - other.y);
        // Squared, so exact touching stays exact; NaN counts as a hit.
        (dx * dx + dy * dy).partial_cmp(&(reach * reach)) != Some(std::cmp::Ordering::Greater)
    }
}

/// A block seen from above, as the seed stores it: `[x, y, radius, orientation]`. The
/// orientation (yaw, rad) is carried along; the circle test does not use it.
///
/// ```
/// use reach_collision::BlockCircle;
/// let b = BlockCircle::from([0.5, 0.1, 0.036, 0.3]);
/// assert_eq!((b.x, b.orientation), (0.5, 0.3));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockCircle {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub radius: f64,
    /// Yaw of the block (rad).
    pub orientation: f64,
}

impl From<[f64; 4]> for BlockCircle {
    fn from([x, y, radius, orientation]: [f64; 4]) -> Self {
        BlockCircle {
            x,
            y,
            radius,
            orientation,
        }
    }
}

impl BlockCircle {
    fn circle(&self) -> Circle {
        Circle {
            x: self.x,
            y: self.y,
            radius: self.radius,
        }
    }
}

/// A gripper footprint: circles in the gripper's frame (x across the fingers' width,
/// y the closing direction, origin between the fingers).
///
/// ```
/// use reach_collision::{BlockCircle, GripperCircles};
/// let gripper = GripperCircles::panda(0.08)?;
/// assert_eq!(gripper.circles().len(), 8);
/// // A neighbour block right beside the grasped one, on the closing axis.
/// let blocks = [BlockCircle::from([0.0, 0.09, 0.03, 0.0])];
/// assert!(gripper.hits(0.0, 0.0, 0.0, &blocks) > 0);
/// assert_eq!(gripper.hits(0.0, 0.0, std::f64::consts::FRAC_PI_2, &blocks), 0);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct GripperCircles {
    circles: Vec<Circle>,
}

impl GripperCircles {
    /// A footprint of the given circles (positive, finite radii, finite centres).
    ///
    /// ```
    /// use reach_collision::{BlockCircle, Circle, GripperCircles};
    /// // A one-circle "gripper" of radius 1 cm.
    /// let probe = GripperCircles::new(vec![Circle { x: 0.0, y: 0.0, radius: 0.01 }])?;
    /// assert_eq!(probe.hits(0.0, 0.0, 0.0, &[BlockCircle::from([0.02, 0.0, 0.01, 0.0])]), 1);
    /// assert!(GripperCircles::new(vec![]).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn new(circles: Vec<Circle>) -> Result<GripperCircles, CollisionError> {
        if circles.is_empty() {
            return Err(CollisionError::EmptyGeometry {
                what: "the gripper footprint".into(),
            });
        }
        for (i, c) in circles.iter().enumerate() {
            positive(|| format!("radius of gripper circle {i}"), c.radius)?;
            if !(c.x.is_finite() && c.y.is_finite()) {
                return Err(CollisionError::NonFinitePose {
                    what: format!("gripper circle {i}"),
                });
            }
        }
        Ok(GripperCircles { circles })
    }

    /// The Panda's fingers at opening `width` (0 to 0.08 m): each finger's 0.02 x 0.02 m
    /// footprint, its inner face at `width / 2`, split into four quarters, each covered by
    /// the circle through its corners.
    ///
    /// ```
    /// let g = reach_collision::GripperCircles::panda(0.05)?;
    /// let inner = g.circles().iter().map(|c| c.y.abs() - c.radius).fold(f64::INFINITY, f64::min);
    /// assert!(inner < 0.025 && inner > 0.015);
    /// assert!(reach_collision::GripperCircles::panda(0.1).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn panda(width: f64) -> Result<GripperCircles, CollisionError> {
        let max = 2.0 * PANDA_FINGER_TRAVEL;
        if !(0.0..=max).contains(&width) {
            return Err(CollisionError::InvalidSize {
                what: format!("finger width (0 to {max})"),
                value: width,
            });
        }
        let q = 0.25 * FINGER_THICKNESS;
        let radius = q * std::f64::consts::SQRT_2;
        let mut circles = Vec::with_capacity(8);
        for side in [1.0, -1.0] {
            for x in [-q, q] {
                for depth in [q, 3.0 * q] {
                    circles.push(Circle {
                        x,
                        y: side * (0.5 * width + depth),
                        radius,
                    });
                }
            }
        }
        GripperCircles::new(circles)
    }

    /// The circles in the gripper frame.
    ///
    /// ```
    /// let g = reach_collision::GripperCircles::panda(0.08)?;
    /// assert!(g.circles().iter().all(|c| c.y.abs() > 0.04));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn circles(&self) -> &[Circle] {
        &self.circles
    }

    /// The circles with the gripper at `(x, y)` turned by `yaw`.
    ///
    /// ```
    /// let g = reach_collision::GripperCircles::panda(0.0)?;
    /// let c = g.placed(1.0, 0.0, std::f64::consts::FRAC_PI_2).next().unwrap();
    /// assert!((c.x - (1.0 - g.circles()[0].y)).abs() < 1e-12);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn placed(&self, x: f64, y: f64, yaw: f64) -> impl Iterator<Item = Circle> + '_ {
        let (s, c) = yaw.sin_cos();
        self.circles.iter().map(move |k| Circle {
            x: x + c * k.x - s * k.y,
            y: y + s * k.x + c * k.y,
            radius: k.radius,
        })
    }

    /// How many gripper circles hit at least one block with the gripper at `(x, y, yaw)`:
    /// zero means the fingers clear every block.
    ///
    /// ```
    /// use reach_collision::{BlockCircle, GripperCircles};
    /// let g = GripperCircles::panda(0.08)?;
    /// let neighbour = [BlockCircle::from([0.5, 0.1 + 0.09, 0.03, 0.0])];
    /// assert!(g.hits(0.5, 0.1, 0.0, &neighbour) > 0);
    /// assert_eq!(g.hits(0.5, 0.1, 0.0, &[]), 0);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn hits(&self, x: f64, y: f64, yaw: f64, blocks: &[BlockCircle]) -> usize {
        self.placed(x, y, yaw)
            .filter(|g| blocks.iter().any(|b| g.touches(&b.circle())))
            .count()
    }

    /// Among `yaws`, the one whose gripper pose hits the fewest circles (the first of the
    /// best), with its count; `None` for no yaws.
    ///
    /// ```
    /// use reach_collision::{BlockCircle, GripperCircles};
    /// let g = GripperCircles::panda(0.08)?;
    /// let blocks = [BlockCircle::from([0.0, 0.09, 0.03, 0.0])];
    /// let yaws = [0.0, 0.4, std::f64::consts::FRAC_PI_2];
    /// assert_eq!(g.best_yaw(0.0, 0.0, &yaws, &blocks).map(|(_, n)| n), Some(0));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn best_yaw(
        &self,
        x: f64,
        y: f64,
        yaws: &[f64],
        blocks: &[BlockCircle],
    ) -> Option<(f64, usize)> {
        yaws.iter()
            .map(|&yaw| (yaw, self.hits(x, y, yaw, blocks)))
            .min_by_key(|&(_, n)| n)
    }
}
