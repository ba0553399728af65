//! Robots from their description files: URDF collision geometry, meshes, SRDF and the
//! allowed-collision matrix.

mod acm;
mod mesh;
mod package;
mod srdf;
mod urdf;

pub use acm::MatrixOptions;
pub use package::PackageMap;
pub use srdf::{
    DisableReason, DisabledCollision, EndEffector, GroupState, LinkSphereApproximation, Srdf,
    SrdfGroup, SrdfSphere,
};

use crate::checker::{Backend, RobotChecker};
use crate::error::CollisionError;
use crate::geometry::RobotGeometry;
use crate::scene::Scene;
use reach_kinematics::Chain;
use std::path::Path;

/// How a URDF's geometry is read.
///
/// ```
/// let options = reach_collision::LoadOptions { visual_fallback: true, ..Default::default() };
/// assert!(options.visual_fallback);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// Use a link's `<visual>` elements when it has no `<collision>` element (default
    /// false: a link without collision geometry has no body).
    pub visual_fallback: bool,
}

/// A robot read from its description files: the kinematic chain, each link's collision
/// geometry posed in its link frame, and (with an SRDF) its semantic description and
/// allowed-collision matrix. Any [`Backend`] builds from it ([`RobotModel::checker`]).
///
/// Links off the base-to-tip path (fingers, a camera mount, `ee_link`) keep their geometry
/// on the frames the kinematics gives them; geometry of links the chain does not have is
/// left out and listed by [`RobotModel::skipped_links`].
///
/// ```
/// use reach_collision::{PackageMap, ParryChecker, RobotModel, Scene};
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
/// let packages = PackageMap::new().with("meshes", format!("{dir}/meshes"));
/// let model = RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?
///     .with_srdf(format!("{dir}/panda.srdf"))?;
/// assert_eq!(model.chain().dof(), 7);
/// assert!(model.geometry().body("panda_link6").is_some());
/// let mut checker = model.checker::<ParryChecker>(Scene::new(), Default::default())?;
/// assert!(checker.is_free(&[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug)]
pub struct RobotModel {
    chain: Chain,
    geometry: RobotGeometry,
    srdf: Option<Srdf>,
    skipped: Vec<String>,
    /// Every URDF link name.
    links: Vec<String>,
    /// Links with geometry.
    with_geometry: Vec<String>,
    /// (parent, child) link of every URDF joint.
    joints: Vec<(String, String)>,
}

impl RobotModel {
    /// Reads the URDF at `path`, its chain from `base_link` to `tip_link` and the collision
    /// geometry of the chain's links; meshes resolve through `packages` and relative to the
    /// file's folder.
    ///
    /// ```
    /// use reach_collision::{CollisionError, PackageMap, RobotModel};
    /// let err = RobotModel::from_urdf_file("no/such.urdf", &PackageMap::new(), "a", "b").unwrap_err();
    /// assert!(matches!(err, CollisionError::Io { .. }));
    /// ```
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        packages: &PackageMap,
        base_link: &str,
        tip_link: &str,
    ) -> Result<RobotModel, CollisionError> {
        RobotModel::from_urdf_file_with(
            path,
            packages,
            base_link,
            tip_link,
            &LoadOptions::default(),
        )
    }

    /// [`RobotModel::from_urdf_file`] with options.
    ///
    /// ```
    /// use reach_collision::{LoadOptions, PackageMap, RobotModel};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// let packages = PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// let options = LoadOptions { visual_fallback: true };
    /// let model = RobotModel::from_urdf_file_with(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_link7", &options)?;
    /// assert!(model.geometry().body("panda_link7").is_some());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_urdf_file_with(
        path: impl AsRef<Path>,
        packages: &PackageMap,
        base_link: &str,
        tip_link: &str,
        options: &LoadOptions,
    ) -> Result<RobotModel, CollisionError> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|source| CollisionError::Io {
            path: path.to_owned(),
            source,
        })?;
        let folder = path.parent().filter(|p| !p.as_os_str().is_empty());
        let folder = folder.unwrap_or(Path::new("."));
        let source = path.display().to_string();
        RobotModel::parse(
            &xml,
            &source,
            Some(folder),
            packages,
            base_link,
            tip_link,
            options,
        )
    }

    /// Reads a URDF given as text; relative mesh paths resolve against `folder` (`None`:
    /// the working directory).
    ///
    /// ```
    /// use reach_collision::{PackageMap, RobotModel, Shape};
    /// let xml = r#"<robot name="r">
    ///   <link name="base"><collision><origin xyz="0 0 0.1"/><geometry><box size="0.2 0.4 0.2"/></geometry></collision></link>
    ///   <link name="arm"><collision><geometry><capsule radius="0.05" length="0.3"/></geometry></collision></link>
    ///   <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    ///     <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    /// </robot>"#;
    /// let model = RobotModel::from_urdf_str(xml, None, &PackageMap::new(), "base", "arm", &Default::default())?;
    /// let arm = &model.geometry().body("arm").unwrap().primitives[0];
    /// assert_eq!(arm.shape, Shape::capsule(0.05, 0.15)?);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_urdf_str(
        xml: &str,
        folder: Option<&Path>,
        packages: &PackageMap,
        base_link: &str,
        tip_link: &str,
        options: &LoadOptions,
    ) -> Result<RobotModel, CollisionError> {
        RobotModel::parse(
            xml, "<string>", folder, packages, base_link, tip_link, options,
        )
    }

    fn parse(
        xml: &str,
        source: &str,
        folder: Option<&Path>,
        packages: &PackageMap,
        base_link: &str,
        tip_link: &str,
        options: &LoadOptions,
    ) -> Result<RobotModel, CollisionError> {
        let robot = urdf_rs::read_from_string(xml).map_err(|e| CollisionError::Urdf {
            source_name: source.to_owned(),
            message: e.to_string(),
        })?;
        let chain = Chain::from_urdf_str(xml, base_link, tip_link)?;
        let read = urdf::geometry(&robot, &chain, folder, packages, options)?;
        Ok(RobotModel {
            chain,
            geometry: read.geometry,
            srdf: None,
            skipped: read.skipped,
            links: robot.links.iter().map(|l| l.name.clone()).collect(),
            with_geometry: read.with_geometry,
            joints: robot
                .joints
                .iter()
                .map(|j| (j.parent.link.clone(), j.child.link.clone()))
                .collect(),
        })
    }

    /// Reads the SRDF at `path` and applies it ([`RobotModel::with_srdf_description`]).
    ///
    /// ```
    /// use reach_collision::{CollisionError, RobotModel};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// let model = RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// let err = model.with_srdf("no/such.srdf").unwrap_err();
    /// assert!(matches!(err, CollisionError::Io { .. }));
    /// # Ok::<(), CollisionError>(())
    /// ```
    pub fn with_srdf(self, path: impl AsRef<Path>) -> Result<RobotModel, CollisionError> {
        let srdf = Srdf::from_file(path)?;
        self.with_srdf_description(srdf)
    }

    /// Parses SRDF text and applies it ([`RobotModel::with_srdf_description`]).
    ///
    /// ```
    /// use reach_collision::{CollisionError, RobotModel};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// let model = RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// let srdf = r#"<robot name="panda"><disable_collisions link1="panda_link5" link2="panda_link7" reason="User"/></robot>"#;
    /// let model = model.with_srdf_str(srdf)?;
    /// assert!(model.geometry().is_allowed("panda_link7", "panda_link5"));
    /// # Ok::<(), CollisionError>(())
    /// ```
    pub fn with_srdf_str(self, text: &str) -> Result<RobotModel, CollisionError> {
        let srdf = Srdf::from_str_named(text, "<string>")?;
        self.with_srdf_description(srdf)
    }

    /// Applies an SRDF: every link it names must be a link of the URDF; its
    /// `disable_collisions` pairs become the allowed-collision matrix and, as in MoveIt,
    /// the only one: pairs of neighbouring links are checked unless the SRDF disables them
    /// (the geometry's adjacent-frame rule is turned off). It replaces an SRDF applied
    /// before (pairs allowed by hand and not listed by the old one stay allowed).
    ///
    /// ```
    /// use reach_collision::{CollisionError, RobotModel, Srdf};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// let model = RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// let bad = Srdf::from_str(r#"<robot name="p"><disable_collisions link1="panda_link1" link2="nope"/></robot>"#)?;
    /// assert!(matches!(model.with_srdf_description(bad), Err(CollisionError::SrdfUnknownLink { .. })));
    /// # Ok::<(), CollisionError>(())
    /// ```
    pub fn with_srdf_description(mut self, srdf: Srdf) -> Result<RobotModel, CollisionError> {
        srdf.check_links(|name| self.links.iter().any(|l| l == name))?;
        // A second SRDF replaces the first one's matrix.
        if let Some(old) = self.srdf.take() {
            for pair in &old.disabled_collisions {
                self.geometry.disallow(&pair.link1, &pair.link2);
            }
        }
        self.geometry.set_adjacent_allowed(false);
        for pair in &srdf.disabled_collisions {
            let (a, b) = (pair.link1.as_str(), pair.link2.as_str());
            // A link without geometry has no body: nothing to allow.
            if self.geometry.body(a).is_some() && self.geometry.body(b).is_some() {
                self.geometry.allow(a, b)?;
            }
        }
        self.srdf = Some(srdf);
        Ok(self)
    }

    /// The kinematic chain.
    ///
    /// ```
    /// # let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// # let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// # let model = reach_collision::RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// assert_eq!(model.chain().dof(), 7);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The collision geometry: one body per link with geometry, named after the link.
    ///
    /// ```
    /// # let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// # let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// # let model = reach_collision::RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// assert_eq!(model.geometry().body("panda_hand").unwrap().link, "panda_hand");
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn geometry(&self) -> &RobotGeometry {
        &self.geometry
    }

    /// The geometry, to change (attach objects, turn world checks off).
    ///
    /// ```
    /// # let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// # let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// # let mut model = reach_collision::RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// model.geometry_mut().set_world_check("panda_link0", false)?;
    /// assert!(!model.geometry().body("panda_link0").unwrap().check_world);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn geometry_mut(&mut self) -> &mut RobotGeometry {
        &mut self.geometry
    }

    /// The SRDF applied, if any.
    ///
    /// ```
    /// # let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// # let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// # let model = reach_collision::RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// assert!(model.srdf().is_none());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn srdf(&self) -> Option<&Srdf> {
        self.srdf.as_ref()
    }

    /// Links with geometry that the chain does not have (above a base chosen mid-robot,
    /// behind a moving joint), whose geometry was left out.
    ///
    /// ```
    /// # let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// # let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// # let model = reach_collision::RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link3", "panda_hand")?;
    /// assert!(model.skipped_links().iter().any(|l| l == "panda_link0"));
    /// assert!(model.geometry().body("panda_leftfinger").is_some());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn skipped_links(&self) -> &[String] {
        &self.skipped
    }

    /// Every link name of the URDF.
    ///
    /// ```
    /// # let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// # let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// # let model = reach_collision::RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// assert!(model.link_names().iter().any(|l| l == "panda_leftfinger"));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn link_names(&self) -> &[String] {
        &self.links
    }

    /// A checker of this robot against `scene` with any backend.
    ///
    /// ```
    /// use reach_collision::{ParryChecker, Scene};
    /// # let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// # let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// # let model = reach_collision::RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// let mut checker = model.checker::<ParryChecker>(Scene::new(), Default::default())?;
    /// assert!(checker.is_free(&[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn checker<B: Backend>(
        &self,
        scene: Scene,
        options: B::Options,
    ) -> Result<RobotChecker<B>, CollisionError> {
        RobotChecker::new(self.chain.clone(), self.geometry.clone(), scene, options)
    }

    /// The chain and the geometry, for [`RobotChecker::new`].
    ///
    /// ```
    /// # let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// # let packages = reach_collision::PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// # let model = reach_collision::RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// let (chain, geometry) = model.into_parts();
    /// assert_eq!(chain.dof(), 7);
    /// assert!(!geometry.bodies().is_empty());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn into_parts(self) -> (Chain, RobotGeometry) {
        (self.chain, self.geometry)
    }
}
