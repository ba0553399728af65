//! A robot's collision geometry: named bodies of primitives attached to its links, and which
//! pairs of bodies may touch.

use crate::description::{self, Format, ObjectDescription};
use crate::error::CollisionError;
use crate::shape::Primitive;
use nalgebra::{Isometry3, UnitQuaternion};
use reach_kinematics::Chain;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Whether a body is part of the robot or an object it carries.
///
/// ```
/// let g = reach_collision::panda::geometry(&Default::default())?;
/// assert_eq!(g.body("panda_hand").unwrap().kind, reach_collision::BodyKind::Link);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum BodyKind {
    /// A link's own geometry: the adjacent-link rule applies to it.
    Link,
    /// An object attached to a link (a held block): it may touch only the bodies on its own
    /// link and those named when it was attached.
    Attached,
}

/// A named rigid set of primitives moving with one link of the chain.
///
/// ```
/// use reach_collision::{Body, Primitive, Shape};
/// let body = Body::new("forearm", "panda_link5", vec![Primitive::at(Shape::sphere(0.05)?, [0.0; 3])]);
/// assert!(body.check_world && body.primitives.len() == 1);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Unique name (for a link's own geometry, the link's name).
    pub name: String,
    /// Name of the chain link it moves with (`chain.link(name)` must find it).
    pub link: String,
    /// The shapes, posed in the link's frame (`link_from_shape`).
    pub primitives: Vec<Primitive>,
    /// Whether the body is checked against the scene (false for a base bolted to the table).
    pub check_world: bool,
    /// Link geometry or attached object.
    pub kind: BodyKind,
}

impl Body {
    /// A link body, checked against the world.
    ///
    /// ```
    /// use reach_collision::{Body, BodyKind, Primitive, Shape};
    /// let b = Body::new("probe", "panda_link7", vec![Primitive::at(Shape::sphere(0.01)?, [0.0; 3])]);
    /// assert_eq!((b.link.as_str(), b.kind), ("panda_link7", BodyKind::Link));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn new(name: &str, link: &str, primitives: Vec<Primitive>) -> Body {
        Body {
            name: name.to_owned(),
            link: link.to_owned(),
            primitives,
            check_world: true,
            kind: BodyKind::Link,
        }
    }

    fn validate(&self) -> Result<(), CollisionError> {
        if self.name.is_empty() {
            return Err(description::invalid("a body has an empty name".into()));
        }
        if self.primitives.is_empty() {
            return Err(CollisionError::EmptyGeometry {
                what: format!("body `{}`", self.name),
            });
        }
        for (i, p) in self.primitives.iter().enumerate() {
            p.validate(&format!("shape {i} of body `{}`", self.name))?;
        }
        Ok(())
    }
}

/// The collision geometry of a robot: bodies on links and an allowed-collision matrix.
///
/// Pairs of bodies are checked for self-collision unless they are on the same chain frame
/// (they never move relative to each other), on adjacent frames (by default, for link
/// bodies: neighbouring links touch at their joint), or allowed explicitly.
///
/// ```
/// use reach_collision::{Body, Primitive, RobotGeometry, Shape};
/// let ball = |r| Primitive::at(Shape::sphere(r).unwrap(), [0.0; 3]);
/// let mut geometry = RobotGeometry::new();
/// geometry.add_body(Body::new("upper", "panda_link3", vec![ball(0.06)]))?;
/// geometry.add_body(Body::new("lower", "panda_link5", vec![ball(0.05)]))?;
/// geometry.allow("upper", "lower")?;
/// assert!(geometry.is_allowed("lower", "upper"));
/// assert!(geometry.allow("upper", "wrist").is_err());
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct RobotGeometry {
    bodies: Vec<Body>,
    allowed: Vec<(String, String)>,
    adjacent_allowed: bool,
}

impl Default for RobotGeometry {
    fn default() -> Self {
        RobotGeometry {
            bodies: Vec::new(),
            allowed: Vec::new(),
            adjacent_allowed: true,
        }
    }
}

impl RobotGeometry {
    /// No bodies; adjacent links allowed to touch.
    ///
    /// ```
    /// let g = reach_collision::RobotGeometry::new();
    /// assert!(g.bodies().is_empty() && g.adjacent_allowed());
    /// ```
    pub fn new() -> RobotGeometry {
        RobotGeometry::default()
    }

    /// Adds a body after checking its shapes; its name must be new.
    ///
    /// ```
    /// use reach_collision::{Body, Primitive, RobotGeometry, Shape};
    /// let ball = Primitive::at(Shape::sphere(0.05)?, [0.0; 3]);
    /// let mut g = RobotGeometry::new();
    /// g.add_body(Body::new("wrist", "panda_link6", vec![ball.clone()]))?;
    /// assert!(g.add_body(Body::new("wrist", "panda_link6", vec![ball])).is_err());
    /// assert!(g.add_body(Body::new("empty", "panda_link6", vec![])).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn add_body(&mut self, body: Body) -> Result<&mut RobotGeometry, CollisionError> {
        body.validate()?;
        if self.body(&body.name).is_some() {
            return Err(CollisionError::DuplicateName { name: body.name });
        }
        self.bodies.push(body);
        Ok(self)
    }

    /// The bodies, in the order they were added.
    ///
    /// ```
    /// let g = reach_collision::panda::geometry(&Default::default())?;
    /// assert_eq!(g.bodies()[0].name, "panda_link0");
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// The body of that name.
    ///
    /// ```
    /// let g = reach_collision::panda::geometry(&Default::default())?;
    /// assert_eq!(g.body("panda_leftfinger").map(|b| b.link.as_str()), Some("panda_hand"));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn body(&self, name: &str) -> Option<&Body> {
        self.bodies.iter().find(|b| b.name == name)
    }

    /// Lets bodies `a` and `b` touch (no self-collision check between them).
    ///
    /// ```
    /// let mut g = reach_collision::panda::geometry(&Default::default())?;
    /// g.allow("panda_link5", "panda_hand")?;
    /// assert!(g.is_allowed("panda_hand", "panda_link5"));
    /// assert!(g.allow("panda_link5", "panda_link9").is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn allow(&mut self, a: &str, b: &str) -> Result<&mut RobotGeometry, CollisionError> {
        for name in [a, b] {
            if self.body(name).is_none() {
                return Err(CollisionError::UnknownLink {
                    name: name.to_owned(),
                });
            }
        }
        if !self.is_allowed(a, b) {
            self.allowed.push((a.to_owned(), b.to_owned()));
        }
        Ok(self)
    }

    /// Checks the pair again (undoes [`RobotGeometry::allow`]); a pair not allowed is left
    /// as it is.
    ///
    /// ```
    /// let mut g = reach_collision::panda::geometry(&Default::default())?;
    /// g.allow("panda_link5", "panda_hand")?;
    /// g.disallow("panda_hand", "panda_link5");
    /// assert!(!g.is_allowed("panda_link5", "panda_hand"));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn disallow(&mut self, a: &str, b: &str) -> &mut RobotGeometry {
        self.allowed
            .retain(|(x, y)| !((x == a && y == b) || (x == b && y == a)));
        self
    }

    /// Whether the pair was allowed with [`RobotGeometry::allow`] (in either order).
    ///
    /// ```
    /// let g = reach_collision::panda::geometry(&Default::default())?;
    /// assert!(g.is_allowed("panda_link3", "panda_link1"));
    /// assert!(!g.is_allowed("panda_link0", "panda_hand"));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn is_allowed(&self, a: &str, b: &str) -> bool {
        self.allowed
            .iter()
            .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
    }

    /// The explicitly allowed pairs.
    ///
    /// ```
    /// let g = reach_collision::panda::geometry(&Default::default())?;
    /// assert!(g.allowed_pairs().is_empty() || g.allowed_pairs().iter().all(|(a, b)| a != b));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn allowed_pairs(&self) -> &[(String, String)] {
        &self.allowed
    }

    /// Whether link bodies on adjacent chain frames may touch (the default).
    ///
    /// ```
    /// let mut g = reach_collision::RobotGeometry::new();
    /// g.set_adjacent_allowed(false);
    /// assert!(!g.adjacent_allowed());
    /// ```
    pub fn set_adjacent_allowed(&mut self, allowed: bool) -> &mut RobotGeometry {
        self.adjacent_allowed = allowed;
        self
    }

    /// See [`RobotGeometry::set_adjacent_allowed`].
    ///
    /// ```
    /// assert!(reach_collision::panda::geometry(&Default::default())?.adjacent_allowed());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn adjacent_allowed(&self) -> bool {
        self.adjacent_allowed
    }

    /// Turns the world check of one body on or off.
    ///
    /// ```
    /// let mut g = reach_collision::panda::geometry(&Default::default())?;
    /// g.set_world_check("panda_link1", false)?;
    /// assert!(!g.body("panda_link1").unwrap().check_world);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn set_world_check(
        &mut self,
        body: &str,
        check: bool,
    ) -> Result<&mut RobotGeometry, CollisionError> {
        let found = self.bodies.iter_mut().find(|b| b.name == body);
        let found = found.ok_or_else(|| CollisionError::UnknownLink {
            name: body.to_owned(),
        })?;
        found.check_world = check;
        Ok(self)
    }

    /// Attaches an object (a held block) to `link`: it moves with the link, is checked
    /// against the world, and may touch only the bodies on its link's frame and the bodies
    /// named in `touches` (the fingers holding it).
    ///
    /// ```
    /// use reach_collision::{Primitive, Shape};
    /// let mut g = reach_collision::panda::geometry(&Default::default())?;
    /// let block = Primitive::at(Shape::cuboid([0.0254; 3])?, [0.0, 0.0, 0.103]);
    /// g.attach("held", "panda_hand", vec![block], &["panda_leftfinger", "panda_rightfinger"])?;
    /// assert!(g.is_allowed("held", "panda_rightfinger"));
    /// assert!(g.detach("held").is_ok() && g.body("held").is_none());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn attach(
        &mut self,
        name: &str,
        link: &str,
        primitives: Vec<Primitive>,
        touches: &[&str],
    ) -> Result<&mut RobotGeometry, CollisionError> {
        if let Some(unknown) = touches.iter().find(|t| self.body(t).is_none()) {
            return Err(CollisionError::UnknownLink {
                name: (*unknown).to_owned(),
            });
        }
        let body = Body {
            kind: BodyKind::Attached,
            ..Body::new(name, link, primitives)
        };
        self.add_body(body)?;
        for touch in touches {
            self.allow(name, touch)?;
        }
        Ok(self)
    }

    /// Removes a body (an attached object, usually) and its allowed pairs.
    ///
    /// ```
    /// let mut g = reach_collision::panda::geometry(&Default::default())?;
    /// let camera = g.detach("camera")?;
    /// assert_eq!(camera.link, "panda_hand");
    /// assert!(g.detach("camera").is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn detach(&mut self, name: &str) -> Result<Body, CollisionError> {
        let index = self.bodies.iter().position(|b| b.name == name);
        let index = index.ok_or_else(|| CollisionError::UnknownLink {
            name: name.to_owned(),
        })?;
        self.allowed.retain(|(a, b)| a != name && b != name);
        Ok(self.bodies.remove(index))
    }

    /// Validates a geometry description (see [`GeometryDescription`]).
    ///
    /// ```
    /// let g = reach_collision::panda::geometry(&Default::default())?;
    /// let mut desc = g.description();
    /// desc.adjacent_allowed = false;
    /// assert!(!reach_collision::RobotGeometry::from_description(&desc)?.adjacent_allowed());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_description(desc: &GeometryDescription) -> Result<RobotGeometry, CollisionError> {
        let mut geometry = RobotGeometry::new();
        geometry.adjacent_allowed = desc.adjacent_allowed;
        for body in &desc.bodies {
            let primitives = body
                .shapes
                .iter()
                .map(ObjectDescription::to_primitive)
                .collect::<Result<_, _>>()?;
            let mut built = Body::new(&body.name, &body.link, primitives);
            built.check_world = body.check_world;
            built.kind = body.kind;
            geometry.add_body(built)?;
        }
        for [a, b] in &desc.allowed {
            geometry.allow(a, b)?;
        }
        Ok(geometry)
    }

    /// The description of this geometry.
    ///
    /// ```
    /// let g = reach_collision::panda::geometry(&Default::default())?;
    /// let back = reach_collision::RobotGeometry::from_description(&g.description())?;
    /// assert_eq!(back.bodies().len(), g.bodies().len());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn description(&self) -> GeometryDescription {
        let bodies = self
            .bodies
            .iter()
            .map(|b| BodyDescription {
                name: b.name.clone(),
                link: b.link.clone(),
                check_world: b.check_world,
                kind: b.kind,
                shapes: b
                    .primitives
                    .iter()
                    .map(|p| ObjectDescription::from_primitive("", p))
                    .collect(),
            })
            .collect();
        let allowed = self
            .allowed
            .iter()
            .map(|(a, b)| [a.clone(), b.clone()])
            .collect();
        GeometryDescription {
            bodies,
            allowed,
            adjacent_allowed: self.adjacent_allowed,
        }
    }

    /// Parses a JSON geometry description.
    ///
    /// ```
    /// let g = reach_collision::RobotGeometry::from_json_str(r#"{"bodies": [
    ///     {"name": "hand", "link": "panda_hand", "shapes": [{"type": "box", "center": [0, 0, 0.04], "half_extents": [0.03, 0.1, 0.04]}]},
    ///     {"name": "base", "link": "panda_link0", "check_world": false, "shapes": [{"type": "sphere", "radius": 0.1}]}
    /// ]}"#)?;
    /// assert!(!g.body("base").unwrap().check_world);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_json_str(text: &str) -> Result<RobotGeometry, CollisionError> {
        RobotGeometry::from_description(&description::parse(text, Format::Json)?)
    }

    /// Parses a TOML geometry description.
    ///
    /// ```
    /// let g = reach_collision::RobotGeometry::from_toml_str(r#"
    ///     [[bodies]]
    ///     name = "wrist"
    ///     link = "panda_link6"
    ///     shapes = [{ type = "capsule", center = [0, 0, -0.03], radius = 0.05, length = 0.08 }]
    /// "#)?;
    /// assert_eq!(g.body("wrist").unwrap().primitives.len(), 1);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_toml_str(text: &str) -> Result<RobotGeometry, CollisionError> {
        RobotGeometry::from_description(&description::parse(text, Format::Toml)?)
    }

    /// Reads a `.json` or `.toml` geometry file.
    ///
    /// ```
    /// let err = reach_collision::RobotGeometry::from_path("no/such/robot.json").unwrap_err();
    /// assert!(matches!(err, reach_collision::CollisionError::Io { .. }));
    /// ```
    pub fn from_path(path: impl AsRef<Path>) -> Result<RobotGeometry, CollisionError> {
        let (text, format) = description::read(path.as_ref())?;
        RobotGeometry::from_description(&description::parse(&text, format)?)
    }
}

/// The file form of a [`RobotGeometry`].
///
/// ```
/// let d: reach_collision::GeometryDescription = serde_json::from_str(r#"{"bodies": []}"#).unwrap();
/// assert!(d.adjacent_allowed && d.allowed.is_empty());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GeometryDescription {
    /// The bodies.
    #[serde(default)]
    pub bodies: Vec<BodyDescription>,
    /// Pairs of body names allowed to touch.
    #[serde(default)]
    pub allowed: Vec<[String; 2]>,
    /// Whether link bodies on adjacent frames may touch (default true).
    #[serde(default = "yes")]
    pub adjacent_allowed: bool,
}

/// The file form of a [`Body`].
///
/// ```
/// let d: reach_collision::BodyDescription =
///     serde_json::from_str(r#"{"name": "a", "link": "panda_link2", "shapes": []}"#).unwrap();
/// assert!(d.check_world && d.kind == reach_collision::BodyKind::Link);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyDescription {
    /// Unique body name.
    pub name: String,
    /// The chain link it moves with.
    pub link: String,
    /// Whether it is checked against the scene (default true).
    #[serde(default = "yes")]
    pub check_world: bool,
    /// Link geometry or attached object (default `link`).
    #[serde(default = "link_kind")]
    pub kind: BodyKind,
    /// Its shapes in the link's frame.
    pub shapes: Vec<ObjectDescription>,
}

fn yes() -> bool {
    true
}

fn link_kind() -> BodyKind {
    BodyKind::Link
}

/// A body resolved against a chain: its shapes posed in its chain frame.
#[derive(Clone, Debug)]
pub(crate) struct ResolvedBody {
    pub(crate) name: String,
    pub(crate) frame: usize,
    /// `frame_from_shape` for each primitive.
    pub(crate) primitives: Vec<Primitive>,
    pub(crate) check_world: bool,
}

/// Geometry resolved against a chain: what every backend builds from.
#[derive(Clone, Debug)]
pub(crate) struct Resolved {
    pub(crate) bodies: Vec<ResolvedBody>,
    /// Pairs of body indices checked for self-collision (first < second).
    pub(crate) self_pairs: Vec<(usize, usize)>,
}

impl RobotGeometry {
    /// Places every body on its chain frame and lists the body pairs to check.
    pub(crate) fn resolve(&self, chain: &Chain) -> Result<Resolved, CollisionError> {
        if self.bodies.is_empty() {
            return Err(CollisionError::EmptyGeometry {
                what: "the robot geometry".into(),
            });
        }
        let mut bodies = Vec::with_capacity(self.bodies.len());
        for body in &self.bodies {
            let link = chain
                .link(&body.link)
                .ok_or_else(|| CollisionError::UnknownLink {
                    name: body.link.clone(),
                })?;
            let m = link.frame_from_link();
            let frame_from_link = Isometry3::from_parts(
                m.translation,
                UnitQuaternion::from_rotation_matrix(&m.rotation),
            );
            let primitives = body
                .primitives
                .iter()
                .map(|p| Primitive::new(p.shape.clone(), frame_from_link * p.pose))
                .collect();
            bodies.push(ResolvedBody {
                name: body.name.clone(),
                frame: link.frame(),
                primitives,
                check_world: body.check_world,
            });
        }
        let self_pairs = self.self_pairs(chain, &bodies);
        Ok(Resolved { bodies, self_pairs })
    }

    fn self_pairs(&self, chain: &Chain, resolved: &[ResolvedBody]) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for (i, a) in resolved.iter().enumerate() {
            for (j, b) in resolved.iter().enumerate().skip(i + 1) {
                // Bodies on one frame never move relative to each other: nothing to learn.
                if a.frame == b.frame || self.is_allowed(&a.name, &b.name) {
                    continue;
                }
                let both_links =
                    self.bodies[i].kind == BodyKind::Link && self.bodies[j].kind == BodyKind::Link;
                if self.adjacent_allowed && both_links && adjacent_frames(chain, a.frame, b.frame) {
                    continue;
                }
                pairs.push((i, j));
            }
        }
        pairs
    }
}

/// The frame a frame moves relative to: frame `i - 1` for chain frame `i` (1..=dof), an
/// extra frame's parent (which need not be the frame before it: both fingers ride on the
/// hand); none for the base.
fn parent_frame(chain: &Chain, frame: usize) -> Option<usize> {
    let dof = chain.dof();
    match frame {
        0 => None,
        f if f <= dof => Some(f - 1),
        f => chain
            .extra_frames()
            .get(f - dof - 1)
            .map(|e| e.parent_frame()),
    }
}

/// Whether one frame is the other's parent: one joint between them.
fn adjacent_frames(chain: &Chain, a: usize, b: usize) -> bool {
    parent_frame(chain, a) == Some(b) || parent_frame(chain, b) == Some(a)
}
