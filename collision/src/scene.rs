//! Obstacles: named shapes in one frame, read from and written to JSON or TOML.

use crate::cloud::PointCloud;
use crate::description::{self, Format, ObjectDescription};
use crate::error::CollisionError;
use crate::shape::Primitive;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// One named obstacle.
///
/// ```
/// let scene = reach_collision::stacking_scene();
/// let block = scene.object("block_2").unwrap();
/// assert!((block.primitive.pose.translation.vector.z - 0.2254).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    /// Unique name within the scene.
    pub name: String,
    /// The shape and its pose in the scene's frame.
    pub primitive: Primitive,
    /// Free-form role (`obstacle`, `block`, ...), as in the description.
    pub role: Option<String>,
}

/// The file form of a [`Scene`]: `{"frame": ..., "objects": [ObjectDescription, ...]}`.
///
/// The shared planning queries' `scene` object is one of these.
///
/// ```
/// let d: reach_collision::SceneDescription = serde_json::from_str(
///     r#"{"frame": "base", "objects": [{"name": "b", "type": "sphere", "radius": 0.1}]}"#).unwrap();
/// assert_eq!(reach_collision::Scene::from_description(&d)?.objects().len(), 1);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneDescription {
    /// A note on the frame the objects are expressed in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<String>,
    /// The objects.
    #[serde(default)]
    pub objects: Vec<ObjectDescription>,
}

/// The obstacles a robot must avoid: named, validated shapes in one frame (the robot's
/// base frame when handed to a checker).
///
/// A point cloud ([`Scene::add_cloud`]) is an object too: [`Scene::objects`] lists it with
/// its bounding box as the primitive (what checkers that know no clouds test, which is
/// conservative), and [`Scene::cloud`] gives its points, which the sphere and parry
/// checkers test ball by ball.
///
/// ```
/// use reach_collision::{Primitive, Scene, Shape};
/// let mut scene = Scene::new();
/// scene.add("ball", Primitive::at(Shape::sphere(0.1)?, [0.5, 0.0, 0.3]))?;
/// assert!(scene.add("ball", Primitive::at(Shape::sphere(0.2)?, [0.0; 3])).is_err());
/// let text = scene.to_toml_string()?;
/// assert_eq!(Scene::from_toml_str(&text)?, scene);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    objects: Vec<SceneObject>,
    /// One slot per object: the cloud behind a cloud's bounding-box stand-in.
    clouds: Vec<Option<Arc<PointCloud>>>,
}

impl Scene {
    /// An empty scene.
    ///
    /// ```
    /// assert!(reach_collision::Scene::new().objects().is_empty());
    /// ```
    pub fn new() -> Scene {
        Scene::default()
    }

    /// Adds a validated obstacle; the name must be new and non-empty.
    ///
    /// ```
    /// use reach_collision::{Primitive, Scene, Shape};
    /// let mut scene = Scene::new();
    /// scene.add("a", Primitive::at(Shape::sphere(0.1)?, [0.0; 3]))?.add("b", Primitive::at(Shape::sphere(0.1)?, [1.0, 0.0, 0.0]))?;
    /// assert_eq!(scene.index_of("b"), Some(1));
    /// assert!(scene.add("", Primitive::at(Shape::sphere(0.1)?, [0.0; 3])).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn add(&mut self, name: &str, primitive: Primitive) -> Result<&mut Scene, CollisionError> {
        self.add_object(SceneObject {
            name: name.to_owned(),
            primitive,
            role: None,
        })
    }

    /// Adds a validated obstacle with its role.
    ///
    /// ```
    /// use reach_collision::{Primitive, Scene, SceneObject, Shape};
    /// let mut scene = Scene::new();
    /// let primitive = Primitive::at(Shape::cuboid([0.02; 3])?, [0.5, 0.0, 0.02]);
    /// scene.add_object(SceneObject { name: "cube".into(), primitive, role: Some("block".into()) })?;
    /// assert_eq!(scene.object("cube").and_then(|o| o.role.as_deref()), Some("block"));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn add_object(&mut self, object: SceneObject) -> Result<&mut Scene, CollisionError> {
        if object.name.is_empty() {
            return Err(description::invalid(
                "a scene object has an empty name".into(),
            ));
        }
        if self.index_of(&object.name).is_some() {
            return Err(CollisionError::DuplicateName { name: object.name });
        }
        object.primitive.validate(&format!("`{}`", object.name))?;
        self.objects.push(object);
        self.clouds.push(None);
        Ok(self)
    }

    /// Adds a point cloud under `name`; [`Scene::objects`] lists it with its bounding box.
    ///
    /// ```
    /// use reach_collision::{PointCloud, Scene};
    /// use nalgebra::Point3;
    /// let mut scene = Scene::new();
    /// scene.add_cloud("scan", PointCloud::new(vec![Point3::new(0.5, 0.0, 0.1)], 0.01)?)?;
    /// let i = scene.index_of("scan").unwrap();
    /// assert_eq!(scene.cloud(i).unwrap().points().len(), 1);
    /// assert!(scene.add_cloud("scan", PointCloud::new(vec![Point3::origin()], 0.01)?).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn add_cloud(
        &mut self,
        name: &str,
        cloud: PointCloud,
    ) -> Result<&mut Scene, CollisionError> {
        self.add_object(SceneObject {
            name: name.to_owned(),
            primitive: cloud.bounding_primitive(),
            role: None,
        })?;
        if let Some(slot) = self.clouds.last_mut() {
            *slot = Some(Arc::new(cloud));
        }
        Ok(self)
    }

    /// The point cloud of the object at `index` (in [`Scene::objects`] order), if it is one.
    ///
    /// ```
    /// let scene = reach_collision::stacking_scene();
    /// assert!(scene.cloud(0).is_none() && scene.cloud(1000).is_none());
    /// ```
    pub fn cloud(&self, index: usize) -> Option<&PointCloud> {
        self.clouds.get(index)?.as_deref()
    }

    /// The shared cloud of the object at `index`, for checkers that keep it.
    pub(crate) fn shared_cloud(&self, index: usize) -> Option<&Arc<PointCloud>> {
        self.clouds.get(index)?.as_ref()
    }

    /// The obstacles, in the order they were added.
    ///
    /// ```
    /// assert_eq!(reach_collision::Scene::new().objects().len(), 0);
    /// ```
    pub fn objects(&self) -> &[SceneObject] {
        &self.objects
    }

    /// The obstacle of that name.
    ///
    /// ```
    /// let scene = reach_collision::stacking_scene();
    /// assert!(scene.object("platform_goal").is_some() && scene.object("nope").is_none());
    /// ```
    pub fn object(&self, name: &str) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// Position of the obstacle of that name in [`Scene::objects`].
    ///
    /// ```
    /// let scene = reach_collision::stacking_scene();
    /// assert_eq!(scene.index_of("table_front"), Some(0));
    /// ```
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }

    /// Removes and returns the obstacle of that name.
    ///
    /// ```
    /// let mut scene = reach_collision::stacking_scene();
    /// let block = scene.remove("block_0")?;
    /// assert_eq!(block.role.as_deref(), Some("block"));
    /// assert!(scene.remove("block_0").is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn remove(&mut self, name: &str) -> Result<SceneObject, CollisionError> {
        let index = self
            .index_of(name)
            .ok_or_else(|| CollisionError::UnknownObject {
                name: name.to_owned(),
            })?;
        self.clouds.remove(index);
        Ok(self.objects.remove(index))
    }

    /// The same scene expressed in another frame: every pose becomes `new_from_old * pose`.
    ///
    /// ```
    /// use nalgebra::Isometry3;
    /// let world = reach_collision::stacking_scene();
    /// let shifted = world.transformed(&Isometry3::translation(0.0, 0.99, 0.0));
    /// let z = |s: &reach_collision::Scene| s.object("turntable_disc").unwrap().primitive.pose.translation.vector;
    /// assert!((z(&shifted).y - 0.0).abs() < 1e-12 && z(&world).y == -0.99);
    /// ```
    pub fn transformed(&self, new_from_old: &Isometry3<f64>) -> Scene {
        let mut scene = self.clone();
        for (object, cloud) in scene.objects.iter_mut().zip(&mut scene.clouds) {
            object.primitive.pose = new_from_old * object.primitive.pose;
            if let Some(c) = cloud {
                let moved = c.points().iter().map(|p| new_from_old * p).collect();
                // The points stay finite and the radius positive, so this cannot fail.
                if let Ok(moved) = PointCloud::new(moved, c.radius()) {
                    object.primitive = moved.bounding_primitive();
                    *c = Arc::new(moved);
                }
            }
        }
        scene
    }

    /// Validates a description into a scene.
    ///
    /// ```
    /// let scene = reach_collision::stacking_scene();
    /// let again = reach_collision::Scene::from_description(&scene.description())?;
    /// assert_eq!(again, scene);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_description(description: &SceneDescription) -> Result<Scene, CollisionError> {
        let mut scene = Scene::new();
        for desc in &description.objects {
            if let Some(cloud) = desc.to_cloud()? {
                let index = scene.objects.len();
                scene.add_cloud(&desc.name, cloud)?;
                scene.objects[index].role = desc.role.clone();
                continue;
            }
            let primitive = desc.to_primitive()?;
            scene.add_object(SceneObject {
                name: desc.name.clone(),
                primitive,
                role: desc.role.clone(),
            })?;
        }
        Ok(scene)
    }

    /// The description of this scene.
    ///
    /// ```
    /// let desc = reach_collision::stacking_scene().description();
    /// assert_eq!(desc.objects[0].kind, "box");
    /// ```
    pub fn description(&self) -> SceneDescription {
        let objects = self
            .objects
            .iter()
            .zip(&self.clouds)
            .map(|(o, cloud)| {
                let mut desc = ObjectDescription {
                    role: o.role.clone(),
                    ..ObjectDescription::from_primitive(&o.name, &o.primitive)
                };
                if let Some(c) = cloud {
                    desc.kind = "point_cloud".into();
                    (desc.center, desc.euler_xyz, desc.half_extents) = ([0.0; 3], None, None);
                    desc.radius = Some(c.radius());
                    desc.points = Some(c.points().iter().map(|p| p.coords.into()).collect());
                }
                desc
            })
            .collect();
        SceneDescription {
            frame: None,
            objects,
        }
    }

    /// Parses a JSON scene (`{"objects": [...]}`).
    ///
    /// ```
    /// let scene = reach_collision::Scene::from_json_str(
    ///     r#"{"objects": [{"name": "b", "type": "sphere", "center": [1, 0, 0], "radius": 0.1}]}"#)?;
    /// assert_eq!(scene.objects().len(), 1);
    /// assert!(reach_collision::Scene::from_json_str(r#"{"objects": [{"name": "b", "type": "sphere"}]}"#).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_json_str(text: &str) -> Result<Scene, CollisionError> {
        Scene::from_description(&description::parse(text, Format::Json)?)
    }

    /// Parses a TOML scene (`[[objects]]` tables).
    ///
    /// ```
    /// let scene = reach_collision::Scene::from_toml_str(r#"
    ///     [[objects]]
    ///     name = "table"
    ///     type = "box"
    ///     center = [0.5, 0.0, -0.02]
    ///     half_extents = [0.5, 0.5, 0.02]
    /// "#)?;
    /// assert_eq!(scene.object("table").unwrap().primitive.pose.translation.vector.z, -0.02);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_toml_str(text: &str) -> Result<Scene, CollisionError> {
        Scene::from_description(&description::parse(text, Format::Toml)?)
    }

    /// Reads a `.json` or `.toml` scene file.
    ///
    /// ```
    /// let err = reach_collision::Scene::from_path("no/such/scene.toml").unwrap_err();
    /// assert!(matches!(err, reach_collision::CollisionError::Io { .. }));
    /// ```
    pub fn from_path(path: impl AsRef<Path>) -> Result<Scene, CollisionError> {
        let (text, format) = description::read(path.as_ref())?;
        Scene::from_description(&description::parse(&text, format)?)
    }

    /// The scene as pretty-printed JSON.
    ///
    /// ```
    /// let scene = reach_collision::stacking_scene();
    /// let back = reach_collision::Scene::from_json_str(&scene.to_json_string()?)?;
    /// assert_eq!(back.objects().len(), scene.objects().len());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn to_json_string(&self) -> Result<String, CollisionError> {
        serde_json::to_string_pretty(&self.description()).map_err(|e| CollisionError::Description {
            format: "json",
            message: e.to_string(),
        })
    }

    /// The scene as TOML.
    ///
    /// ```
    /// let text = reach_collision::stacking_scene().to_toml_string()?;
    /// assert!(text.contains("[[objects]]") && text.contains("turntable_disc"));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn to_toml_string(&self) -> Result<String, CollisionError> {
        toml::to_string(&self.description()).map_err(|e| CollisionError::Description {
            format: "toml",
            message: e.to_string(),
        })
    }
}
