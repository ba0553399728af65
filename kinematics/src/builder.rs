use crate::KinematicsError;
use crate::chain::{Chain, Link};
use crate::joint::{Joint, JointKind, JointLimits, unit_axis};
use crate::math::{AxisKind, OriginRotation, to_matrix_isometry};
use nalgebra::{Isometry3, IsometryMatrix3, Point3, Vector3};

/// One joint as a user describes it: moving (revolute, continuous, prismatic) or fixed.
///
/// Fixed joints fold into the next moving joint's origin, or into the tool transform when no
/// moving joint follows; the links they carry keep their names.
///
/// ```
/// use reach_kinematics::{ChainBuilder, JointSpec, nalgebra::{Isometry3, Vector3}};
/// // A fixed flange folds into the tool transform.
/// let chain = ChainBuilder::new()
///     .joint(JointSpec::continuous("j", Isometry3::identity(), Vector3::z()))
///     .joint(JointSpec::fixed("flange", Isometry3::translation(0.0, 0.0, 0.1)).with_child_link("flange"))
///     .build()?;
/// assert_eq!(chain.dof(), 1);
/// assert_eq!(chain.tool().translation.z, 0.1);
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    pub(crate) name: String,
    pub(crate) kind: Option<JointKind>,
    pub(crate) origin: IsometryMatrix3<f64>,
    pub(crate) axis: Vector3<f64>,
    pub(crate) limits: JointLimits,
    pub(crate) offset: f64,
    pub(crate) child_link: Option<String>,
}

impl JointSpec {
    fn new(
        name: &str,
        kind: Option<JointKind>,
        origin: IsometryMatrix3<f64>,
        axis: Vector3<f64>,
    ) -> Self {
        JointSpec {
            name: name.to_owned(),
            kind,
            origin,
            axis,
            limits: JointLimits::unlimited(),
            offset: 0.0,
            child_link: None,
        }
    }

    /// A revolute joint at `origin` (in the previous joint's frame) turning about `axis` (in
    /// its own frame; normalised when built, zero is an error). It has no position limits until
    /// [`JointSpec::with_limits`] gives some.
    ///
    /// ```
    /// use reach_kinematics::{JointLimits, JointSpec, nalgebra::{Isometry3, Vector3}};
    /// let j = JointSpec::revolute("elbow", Isometry3::translation(0.0, 0.0, 0.3), Vector3::y())
    ///     .with_limits(JointLimits::new(-2.0, 2.0));
    /// assert_eq!(j.name(), "elbow");
    /// ```
    pub fn revolute(name: &str, origin: Isometry3<f64>, axis: Vector3<f64>) -> Self {
        Self::new(
            name,
            Some(JointKind::Revolute),
            to_matrix_isometry(&origin),
            axis,
        )
    }

    /// A continuous (unlimited revolute) joint.
    ///
    /// ```
    /// use reach_kinematics::{JointSpec, nalgebra::{Isometry3, Vector3}};
    /// let j = JointSpec::continuous("wheel", Isometry3::identity(), Vector3::z());
    /// assert_eq!(j.name(), "wheel");
    /// ```
    pub fn continuous(name: &str, origin: Isometry3<f64>, axis: Vector3<f64>) -> Self {
        Self::new(
            name,
            Some(JointKind::Continuous),
            to_matrix_isometry(&origin),
            axis,
        )
    }

    /// A prismatic joint sliding along `axis`.
    ///
    /// ```
    /// use reach_kinematics::{JointLimits, JointSpec, nalgebra::{Isometry3, Vector3}};
    /// let j = JointSpec::prismatic("lift", Isometry3::identity(), Vector3::z())
    ///     .with_limits(JointLimits::new(0.0, 0.5));
    /// assert_eq!(j.name(), "lift");
    /// ```
    pub fn prismatic(name: &str, origin: Isometry3<f64>, axis: Vector3<f64>) -> Self {
        Self::new(
            name,
            Some(JointKind::Prismatic),
            to_matrix_isometry(&origin),
            axis,
        )
    }

    /// A fixed joint: a constant transform.
    ///
    /// ```
    /// use reach_kinematics::{JointSpec, nalgebra::Isometry3};
    /// let j = JointSpec::fixed("flange", Isometry3::translation(0.0, 0.0, 0.107));
    /// assert_eq!(j.name(), "flange");
    /// ```
    pub fn fixed(name: &str, origin: Isometry3<f64>) -> Self {
        Self::new(name, None, to_matrix_isometry(&origin), Vector3::z())
    }

    pub(crate) fn from_matrix(
        name: &str,
        kind: Option<JointKind>,
        origin: IsometryMatrix3<f64>,
        axis: Vector3<f64>,
    ) -> Self {
        Self::new(name, kind, origin, axis)
    }

    /// The joint's name.
    ///
    /// ```
    /// use reach_kinematics::{JointSpec, nalgebra::Isometry3};
    /// assert_eq!(JointSpec::fixed("f", Isometry3::identity()).name(), "f");
    /// ```
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The same joint with these limits (ignored for fixed joints).
    ///
    /// ```
    /// use reach_kinematics::{JointLimits, JointSpec, nalgebra::{Isometry3, Vector3}};
    /// let j = JointSpec::revolute("j", Isometry3::identity(), Vector3::z())
    ///     .with_limits(JointLimits::new(-1.0, 1.0).with_velocity(2.0));
    /// # let _ = j;
    /// ```
    pub fn with_limits(mut self, limits: JointLimits) -> Self {
        self.limits = limits;
        self
    }

    /// The same joint with a constant added to its value before it moves (a DH offset).
    ///
    /// ```
    /// use reach_kinematics::{JointSpec, nalgebra::{Isometry3, Vector3}};
    /// let j = JointSpec::continuous("j", Isometry3::identity(), Vector3::z()).with_offset(0.5);
    /// # let _ = j;
    /// ```
    pub fn with_offset(mut self, offset: f64) -> Self {
        self.offset = offset;
        self
    }

    /// The same joint, naming the link it carries (its child link).
    ///
    /// ```
    /// use reach_kinematics::{JointSpec, nalgebra::Isometry3};
    /// let j = JointSpec::fixed("f", Isometry3::identity()).with_child_link("hand");
    /// # let _ = j;
    /// ```
    pub fn with_child_link(mut self, link: &str) -> Self {
        self.child_link = Some(link.to_owned());
        self
    }
}

/// Builds a [`Chain`] joint by joint, base to tip.
///
/// ```
/// use reach_kinematics::{ChainBuilder, JointLimits, JointSpec, nalgebra::{Isometry3, Vector3}};
/// // A planar two-link arm with 1 m links, turning about z.
/// let chain = ChainBuilder::new()
///     .name("planar")
///     .joint(JointSpec::revolute("j1", Isometry3::identity(), Vector3::z())
///         .with_limits(JointLimits::new(-3.0, 3.0)))
///     .joint(JointSpec::revolute("j2", Isometry3::translation(1.0, 0.0, 0.0), Vector3::z())
///         .with_limits(JointLimits::new(-3.0, 3.0)))
///     .tool(Isometry3::translation(1.0, 0.0, 0.0))
///     .build()?;
/// let mut data = chain.new_data();
/// let tool = chain.forward_kinematics(&[std::f64::consts::FRAC_PI_2, 0.0], &mut data)?;
/// assert!((tool.translation.vector - Vector3::new(0.0, 2.0, 0.0)).norm() < 1e-12);
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
#[derive(Clone, Debug, Default)]
pub struct ChainBuilder {
    name: String,
    base_link: Option<String>,
    base: Option<Isometry3<f64>>,
    tool: Option<Isometry3<f64>>,
    joints: Vec<JointSpec>,
    joint_centres: Option<Vec<Point3<f64>>>,
}

impl ChainBuilder {
    /// An empty builder.
    ///
    /// ```
    /// let b = reach_kinematics::ChainBuilder::new();
    /// assert!(b.build().is_err()); // no moving joint yet
    /// ```
    pub fn new() -> Self {
        Self::default()
    }

    /// Names the chain.
    ///
    /// ```
    /// let b = reach_kinematics::ChainBuilder::new().name("arm");
    /// # let _ = b;
    /// ```
    pub fn name(mut self, name: &str) -> Self {
        self.name = name.to_owned();
        self
    }

    /// Names the root link (frame 0).
    ///
    /// ```
    /// let b = reach_kinematics::ChainBuilder::new().base_link("base_link");
    /// # let _ = b;
    /// ```
    pub fn base_link(mut self, name: &str) -> Self {
        self.base_link = Some(name.to_owned());
        self
    }

    /// Places the root link in the chain's base frame (default: identity).
    ///
    /// ```
    /// use reach_kinematics::nalgebra::Isometry3;
    /// let b = reach_kinematics::ChainBuilder::new().base(Isometry3::translation(0.0, 0.99, 0.0));
    /// # let _ = b;
    /// ```
    pub fn base(mut self, base: Isometry3<f64>) -> Self {
        self.base = Some(base);
        self
    }

    /// Appends a joint.
    ///
    /// ```
    /// use reach_kinematics::{ChainBuilder, JointSpec, nalgebra::{Isometry3, Vector3}};
    /// let b = ChainBuilder::new().joint(JointSpec::continuous("j", Isometry3::identity(), Vector3::z()));
    /// assert_eq!(b.build()?.dof(), 1);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn joint(mut self, joint: JointSpec) -> Self {
        self.joints.push(joint);
        self
    }

    /// The tool (TCP) pose after everything appended, in the last frame (default: identity).
    ///
    /// ```
    /// use reach_kinematics::nalgebra::Isometry3;
    /// let b = reach_kinematics::ChainBuilder::new().tool(Isometry3::translation(0.0, 0.0, 0.1));
    /// # let _ = b;
    /// ```
    pub fn tool(mut self, tool: Isometry3<f64>) -> Self {
        self.tool = Some(tool);
        self
    }

    /// The joint-centre points (the seed's Eq. 4), one per moving joint, in its frame.
    /// Default: the frame origins.
    ///
    /// ```
    /// use reach_kinematics::nalgebra::Point3;
    /// let b = reach_kinematics::ChainBuilder::new().joint_centres(&[Point3::new(0.0, 0.0, 0.1)]);
    /// # let _ = b;
    /// ```
    pub fn joint_centres(mut self, points: &[Point3<f64>]) -> Self {
        self.joint_centres = Some(points.to_vec());
        self
    }

    /// Validates everything and builds the chain.
    ///
    /// ```
    /// use reach_kinematics::{ChainBuilder, JointSpec, KinematicsError, nalgebra::{Isometry3, Vector3}};
    /// let bad = ChainBuilder::new()
    ///     .joint(JointSpec::continuous("j", Isometry3::identity(), Vector3::zeros()))
    ///     .build();
    /// assert!(matches!(bad, Err(KinematicsError::InvalidAxis { .. })));
    /// ```
    pub fn build(self) -> Result<Chain, KinematicsError> {
        let base = self.base.unwrap_or_else(Isometry3::identity);
        check_finite("base transform", &base)?;
        let mut links = vec![Link {
            name: self.base_link.unwrap_or_else(|| "base".to_owned()),
            frame: 0,
            frame_from_link: IsometryMatrix3::identity(),
        }];
        let mut joints = Vec::new();
        // Fixed transforms met since the last moving joint, waiting to fold into the next one.
        let mut pending = IsometryMatrix3::identity();
        for spec in self.joints {
            check_matrix_finite(&format!("origin of joint `{}`", spec.name), &spec.origin)?;
            pending *= spec.origin;
            let Some(kind) = spec.kind else {
                if let Some(name) = spec.child_link {
                    links.push(Link {
                        name,
                        frame: joints.len(),
                        frame_from_link: pending,
                    });
                }
                continue;
            };
            joints.push(moving_joint(&spec, kind, pending)?);
            pending = IsometryMatrix3::identity();
            if let Some(name) = spec.child_link {
                links.push(Link {
                    name,
                    frame: joints.len(),
                    frame_from_link: pending,
                });
            }
        }
        if joints.is_empty() {
            return Err(KinematicsError::EmptyChain);
        }
        let tool = self.tool.unwrap_or_else(Isometry3::identity);
        check_finite("tool transform", &tool)?;
        let dof = joints.len();
        let chain = Chain {
            name: self.name,
            lower: joints.iter().map(|j: &Joint| j.limits.lower).collect(),
            upper: joints.iter().map(|j| j.limits.upper).collect(),
            offsets: joints.iter().map(|j| j.offset).collect(),
            joints,
            base: to_matrix_isometry(&base),
            tool: pending * to_matrix_isometry(&tool),
            links,
            joint_centres: vec![Point3::origin(); dof],
            extra_joints: Vec::new(),
            extra_frames: Vec::new(),
        };
        match self.joint_centres {
            Some(points) => chain.with_joint_centres(&points),
            None => Ok(chain),
        }
    }
}

fn moving_joint(
    spec: &JointSpec,
    kind: JointKind,
    origin: IsometryMatrix3<f64>,
) -> Result<Joint, KinematicsError> {
    let axis = unit_axis(&spec.name, spec.axis)?;
    let limits = match kind {
        JointKind::Continuous => JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            ..spec.limits
        },
        _ => spec.limits,
    };
    limits.validate(&spec.name)?;
    if !spec.offset.is_finite() {
        return Err(KinematicsError::NonFiniteTransform {
            what: format!("offset of joint `{}`", spec.name),
        });
    }
    Ok(Joint {
        name: spec.name.clone(),
        kind,
        axis_kind: AxisKind::classify(&axis),
        axis,
        origin_rotation: OriginRotation::classify(&origin.rotation),
        origin_translation: origin.translation.vector.into(),
        origin,
        offset: spec.offset,
        limits,
    })
}

pub(crate) fn check_finite(what: &str, pose: &Isometry3<f64>) -> Result<(), KinematicsError> {
    let ok = pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite());
    if ok {
        Ok(())
    } else {
        Err(KinematicsError::NonFiniteTransform {
            what: what.to_owned(),
        })
    }
}

fn check_matrix_finite(what: &str, pose: &IsometryMatrix3<f64>) -> Result<(), KinematicsError> {
    let ok = pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.matrix().iter().all(|v| v.is_finite());
    if ok {
        Ok(())
    } else {
        Err(KinematicsError::NonFiniteTransform {
            what: what.to_owned(),
        })
    }
}
