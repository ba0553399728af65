//! The course's check: the segments between consecutive joint centres against axis-aligned
//! boxes (slab test), and its map files.

use crate::checker::{Backend, Checker};
use crate::error::{CollisionError, non_negative};
use crate::geometry::RobotGeometry;
use crate::scene::Scene;
use nalgebra::{IsometryMatrix3, Point3};
use reach_kinematics::Chain;
use std::path::Path;

/// An axis-aligned box given by its corners, `min < max` on every axis.
///
/// ```
/// use reach_collision::AxisBox;
/// let b = AxisBox::new([0.0, 0.0, 0.0], [1.0, 2.0, 3.0])?;
/// assert_eq!(b.max()[1], 2.0);
/// assert!(AxisBox::new([0.0; 3], [1.0, 0.0, 1.0]).is_err());
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisBox {
    min: [f64; 3],
    max: [f64; 3],
}

impl AxisBox {
    /// The box between two corners; each side must be positive and finite.
    ///
    /// ```
    /// use reach_collision::AxisBox;
    /// assert!(AxisBox::new([0.0; 3], [0.1, 0.2, 0.3]).is_ok());
    /// assert!(AxisBox::new([0.0; 3], [0.1, f64::NAN, 0.3]).is_err());
    /// ```
    pub fn new(min: [f64; 3], max: [f64; 3]) -> Result<AxisBox, CollisionError> {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let what = || format!("the box's {axis} extent ({} to {})", min[k], max[k]);
            crate::error::positive(what, max[k] - min[k])?;
        }
        Ok(AxisBox { min, max })
    }

    /// The low corner.
    ///
    /// ```
    /// assert_eq!(reach_collision::AxisBox::new([-1.0; 3], [1.0; 3])?.min(), [-1.0; 3]);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn min(&self) -> [f64; 3] {
        self.min
    }

    /// The high corner.
    ///
    /// ```
    /// assert_eq!(reach_collision::AxisBox::new([-1.0; 3], [1.0; 3])?.max(), [1.0; 3]);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn max(&self) -> [f64; 3] {
        self.max
    }

    /// The box grown by `margin` on every side.
    ///
    /// ```
    /// let b = reach_collision::AxisBox::new([0.0; 3], [1.0; 3])?.inflated(0.5);
    /// assert_eq!((b.min()[0], b.max()[2]), (-0.5, 1.5));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn inflated(&self, margin: f64) -> AxisBox {
        AxisBox {
            min: self.min.map(|v| v - margin),
            max: self.max.map(|v| v + margin),
        }
    }
}

/// Whether the segment from `a` to `b` meets the box (touching counts): the slab test,
/// clipping the segment's parameter range against each pair of faces.
///
/// ```
/// use reach_collision::{segment_hits_box, AxisBox};
/// use nalgebra::Point3;
/// let unit = AxisBox::new([0.0; 3], [1.0; 3])?;
/// assert!(segment_hits_box(&Point3::new(-1.0, 0.5, 0.5), &Point3::new(2.0, 0.5, 0.5), &unit));
/// assert!(!segment_hits_box(&Point3::new(-1.0, 1.5, 0.5), &Point3::new(2.0, 1.5, 0.5), &unit));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
pub fn segment_hits_box(a: &Point3<f64>, b: &Point3<f64>, bx: &AxisBox) -> bool {
    // A NaN end point (from NaN joint values) is reported as a hit, never as clear.
    if a.coords.iter().chain(b.coords.iter()).any(|v| v.is_nan()) {
        return true;
    }
    let (mut enter, mut leave) = (0.0f64, 1.0f64);
    for k in 0..3 {
        let d = b[k] - a[k];
        if d == 0.0 {
            // Parallel to this pair of faces: inside the slab or never.
            if a[k] < bx.min[k] || a[k] > bx.max[k] {
                return false;
            }
            continue;
        }
        let (t0, t1) = ((bx.min[k] - a[k]) / d, (bx.max[k] - a[k]) / d);
        let (near, far) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
        enter = enter.max(near);
        leave = leave.min(far);
        if enter > leave {
            return false;
        }
    }
    true
}

/// Parses a course map: `block xmin ymin zmin xmax ymax zmax` lines (metres), `#` comments,
/// `boundary` lines (ignored) and blank lines. A malformed line is an error naming its
/// 1-based line number.
///
/// ```
/// use reach_collision::{load_map, CollisionError};
/// let map = "# two blocks\nboundary -1 -1 0 1 1 1\nblock 0.1 0.1 0 0.2 0.2 0.3\n\nblock 0.3 0.3 0 0.4 0.4 0.3 # tall\n";
/// assert_eq!(load_map(map)?.len(), 2);
/// let err = load_map("block 0 0 0 1 1\n").unwrap_err();
/// assert!(matches!(err, CollisionError::MapLine { line: 1, .. }));
/// # Ok::<(), CollisionError>(())
/// ```
pub fn load_map(text: &str) -> Result<Vec<AxisBox>, CollisionError> {
    let mut boxes = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut words = content.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        match keyword {
            "boundary" => continue,
            "block" => boxes.push(parse_block(line, words)?),
            other => {
                return Err(CollisionError::MapLine {
                    line,
                    message: format!("unknown keyword `{other}`"),
                });
            }
        }
    }
    Ok(boxes)
}

fn parse_block<'a>(
    line: usize,
    words: impl Iterator<Item = &'a str>,
) -> Result<AxisBox, CollisionError> {
    let bad = |message: String| CollisionError::MapLine { line, message };
    let values = words
        .map(|w| {
            w.parse::<f64>()
                .map_err(|_| bad(format!("`{w}` is not a number")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let [x0, y0, z0, x1, y1, z1] = values[..] else {
        return Err(bad(format!(
            "a block needs 6 numbers (xmin ymin zmin xmax ymax zmax), found {}",
            values.len()
        )));
    };
    AxisBox::new([x0, y0, z0], [x1, y1, z1]).map_err(|e| bad(e.to_string()))
}

/// Reads a course map file (see [`load_map`]).
///
/// ```
/// assert!(reach_collision::load_map_file("no/such/map.txt").is_err());
/// ```
pub fn load_map_file(path: impl AsRef<Path>) -> Result<Vec<AxisBox>, CollisionError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| CollisionError::Io {
        path: path.to_owned(),
        source,
    })?;
    load_map(&text)
}

/// The course's collision model: the robot as the segments between consecutive joint
/// centres (the chain's joint-centre points, then the tool origin), the world as
/// axis-aligned boxes grown by a padding. Exact for that model; the arm's thickness is up
/// to the padding.
///
/// ```
/// use reach_collision::{load_map, Checker, SegmentChecker};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let boxes = load_map("# a wall in front\nblock 0.5 -0.5 0.0 0.6 0.5 1.0\n")?;
/// let mut c = SegmentChecker::new(&chain, boxes, 0.0)?;
/// let mut data = chain.new_data();
/// chain.update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)?;
/// assert!(c.in_collision(data.frames())); // the wrist reaches x = 0.5545
/// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
/// assert!(!c.in_collision(data.frames()));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug)]
pub struct SegmentChecker {
    /// Joint-centre point of each joint, in its frame.
    centres: Vec<Point3<f64>>,
    /// Tool origin in the last frame.
    tool: Point3<f64>,
    boxes: Vec<AxisBox>,
    enabled: Vec<bool>,
    points: Vec<Point3<f64>>,
}

impl SegmentChecker {
    /// The segments of `chain` against `boxes`, each grown by `padding` (m, at least 0).
    ///
    /// ```
    /// use reach_collision::{AxisBox, SegmentChecker};
    /// let chain = reach_kinematics::robots::panda();
    /// let c = SegmentChecker::new(&chain, vec![AxisBox::new([0.0; 3], [1.0; 3])?], 0.1)?;
    /// assert_eq!(c.boxes()[0].min(), [-0.1; 3]);
    /// assert!(SegmentChecker::new(&chain, vec![], -0.1).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn new(
        chain: &Chain,
        boxes: Vec<AxisBox>,
        padding: f64,
    ) -> Result<SegmentChecker, CollisionError> {
        non_negative(|| "segment padding".into(), padding)?;
        let boxes: Vec<AxisBox> = boxes.iter().map(|b| b.inflated(padding)).collect();
        Ok(SegmentChecker {
            centres: chain.joint_centre_points().to_vec(),
            tool: Point3::from(chain.tool().translation.vector),
            enabled: vec![true; boxes.len()],
            points: vec![Point3::origin(); chain.dof() + 1],
            boxes,
        })
    }

    /// The (padded) boxes.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// let c = reach_collision::SegmentChecker::new(&chain, vec![], 0.0)?;
    /// assert!(c.boxes().is_empty());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn boxes(&self) -> &[AxisBox] {
        &self.boxes
    }

    /// The joint centres and tool origin of the last query, in the base frame.
    ///
    /// ```
    /// use reach_collision::{Checker, SegmentChecker};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)?;
    /// let mut c = SegmentChecker::new(&chain, vec![], 0.0)?;
    /// c.in_collision(data.frames());
    /// assert!((c.points()[3] - nalgebra::Point3::new(0.0825, 0.0, 0.649)).norm() < 1e-9);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn points(&self) -> &[Point3<f64>] {
        &self.points
    }
}

impl Checker for SegmentChecker {
    fn in_collision(&mut self, frames: &[IsometryMatrix3<f64>]) -> bool {
        let dof = self.centres.len();
        if frames.len() < dof + 1 {
            return true;
        }
        for (i, c) in self.centres.iter().enumerate() {
            self.points[i] = frames[i + 1] * c;
        }
        self.points[dof] = frames[dof] * self.tool;
        let live = self.boxes.iter().zip(&self.enabled).filter(|(_, on)| **on);
        for (bx, _) in live {
            if self
                .points
                .windows(2)
                .any(|s| segment_hits_box(&s[0], &s[1], bx))
            {
                return true;
            }
        }
        false
    }
}

/// Options of the segment backend.
///
/// ```
/// assert_eq!(reach_collision::SegmentOptions::default().padding, 0.0);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SegmentOptions {
    /// Growth of every box (m).
    pub padding: f64,
}

impl Backend for SegmentChecker {
    type Options = SegmentOptions;

    /// Ignores the robot geometry (the model is the joint-centre segments); each scene object
    /// becomes its axis-aligned bounding box.
    fn build(
        chain: &Chain,
        _geometry: &RobotGeometry,
        scene: &Scene,
        options: &SegmentOptions,
    ) -> Result<Self, CollisionError> {
        let boxes = scene
            .objects()
            .iter()
            .map(|o| {
                let (lo, hi) = crate::spheres::bounding_box(&o.primitive);
                AxisBox::new(lo, hi)
            })
            .collect::<Result<Vec<_>, _>>()?;
        SegmentChecker::new(chain, boxes, options.padding)
    }

    fn set_object_enabled(&mut self, index: usize, enabled: bool) {
        if let Some(slot) = self.enabled.get_mut(index) {
            *slot = enabled;
        }
    }
}
