//! Joints and frames off the base-to-tip path: the gripper's fingers, a second finger that
//! mimics the first, any link moved by a joint that is not a chain coordinate.
//!
//! The chain's `q` holds the path's joints only. Every other moving joint either mimics another
//! joint (`value = multiplier * source + offset`, the URDF `<mimic>` rule) or is an *extra
//! joint*, set on the [`ChainData`](crate::ChainData) with
//! [`Chain::set_extra_position`](crate::Chain::set_extra_position). Links they move get frames
//! of their own, appended after the chain frames in
//! [`ChainData::frames`](crate::ChainData::frames), so a body on such a link is placed by
//! `data.frames()[link.frame()] * link.frame_from_link()` like any other.

use crate::joint::{JointKind, JointLimits};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Unit, Vector3};

/// A moving joint off the base-to-tip path that is no chain coordinate and mimics nothing (the
/// Panda's `panda_finger_joint1`). Its position lives in the [`ChainData`](crate::ChainData).
///
/// ```
/// use reach_kinematics::{Chain, JointKind, robots};
/// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
/// let finger = &chain.extra_joints()[0];
/// assert_eq!((finger.name(), finger.kind()), ("panda_finger_joint1", JointKind::Prismatic));
/// assert_eq!((finger.limits().lower, finger.limits().upper), (0.0, 0.04));
/// assert_eq!(finger.default_position(), 0.0);
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ExtraJoint {
    pub(crate) name: String,
    pub(crate) kind: JointKind,
    pub(crate) limits: JointLimits,
    pub(crate) default: f64,
}

impl ExtraJoint {
    /// The joint's name.
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_joints()[0].name(), "panda_finger_joint1");
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn name(&self) -> &str {
        &self.name
    }

    /// How the joint moves.
    ///
    /// ```
    /// # use reach_kinematics::{Chain, JointKind, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert!(!chain.extra_joints()[0].kind().is_rotational());
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn kind(&self) -> JointKind {
        self.kind
    }

    /// The joint's limits (infinite position bounds for a continuous joint).
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_joints()[0].limits().velocity, Some(0.2));
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The position a fresh [`ChainData`](crate::ChainData) starts with: 0 clamped into the
    /// limits.
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// let data = chain.new_data();
    /// assert_eq!(data.extra_positions(), &[chain.extra_joints()[0].default_position()]);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn default_position(&self) -> f64 {
        self.default
    }
}

/// What drives a moving frame off the path: a chain joint (an index into `q`) or an extra
/// joint (an index into [`Chain::extra_joints`](crate::Chain::extra_joints)).
///
/// ```
/// use reach_kinematics::{Chain, JointSource, robots};
/// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
/// // Both fingers follow the one extra joint.
/// assert!(chain.extra_frames().iter().all(|f| f.source() == JointSource::Extra(0)));
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointSource {
    /// Joint `i` of the chain (`q[i]`).
    Chain(usize),
    /// Extra joint `i` of the chain.
    Extra(usize),
}

/// A frame moved by a joint off the base-to-tip path, stored in
/// [`ChainData::frames`](crate::ChainData::frames) after the chain's `dof + 1` frames.
///
/// Its pose is `frames[parent] * origin * motion(multiplier * source + offset)`, the motion a
/// rotation about or a translation along `axis`.
///
/// ```
/// use reach_kinematics::{Chain, JointSource, robots};
/// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
/// let right = &chain.extra_frames()[1];
/// assert_eq!(right.joint_name(), "panda_finger_joint2");
/// assert_eq!((right.parent_frame(), right.multiplier(), right.offset()), (7, 1.0, 0.0));
/// assert_eq!(chain.link("panda_rightfinger").unwrap().frame(), chain.dof() + 2);
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ExtraFrame {
    pub(crate) joint: String,
    pub(crate) kind: JointKind,
    pub(crate) parent: usize,
    pub(crate) origin: IsometryMatrix3<f64>,
    pub(crate) axis: Unit<Vector3<f64>>,
    pub(crate) source: JointSource,
    pub(crate) multiplier: f64,
    pub(crate) offset: f64,
}

impl ExtraFrame {
    /// Name of the joint that moves this frame.
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_frames()[0].joint_name(), "panda_finger_joint1");
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn joint_name(&self) -> &str {
        &self.joint
    }

    /// How the joint moves.
    ///
    /// ```
    /// # use reach_kinematics::{Chain, JointKind, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_frames()[0].kind(), JointKind::Prismatic);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn kind(&self) -> JointKind {
        self.kind
    }

    /// Index of the frame it rides on (a chain frame or an earlier extra frame).
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_frames()[0].parent_frame(), 7); // the hand moves with joint 7
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn parent_frame(&self) -> usize {
        self.parent
    }

    /// Pose of the joint frame at zero motion in the parent frame (fixed joints folded in).
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// // The finger joints sit 0.0584 m beyond the hand, 0.107 m beyond the flange.
    /// assert!((chain.extra_frames()[0].origin().translation.z - 0.1654).abs() < 1e-12);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn origin(&self) -> &IsometryMatrix3<f64> {
        &self.origin
    }

    /// The unit axis in the joint's own frame.
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots, nalgebra::Vector3};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_frames()[1].axis().into_inner(), -Vector3::y());
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn axis(&self) -> &Unit<Vector3<f64>> {
        &self.axis
    }

    /// The joint whose value drives this one.
    ///
    /// ```
    /// # use reach_kinematics::{Chain, JointSource, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_frames()[1].source(), JointSource::Extra(0));
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn source(&self) -> JointSource {
        self.source
    }

    /// The mimic multiplier (1 for an extra joint's own frame).
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_frames()[0].multiplier(), 1.0);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn multiplier(&self) -> f64 {
        self.multiplier
    }

    /// The mimic offset (0 for an extra joint's own frame).
    ///
    /// ```
    /// # use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_frames()[0].offset(), 0.0);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// `parent_pose * origin * motion(value)`.
    pub(crate) fn pose(
        &self,
        parent_pose: &IsometryMatrix3<f64>,
        value: f64,
    ) -> IsometryMatrix3<f64> {
        let joint = parent_pose * self.origin;
        if self.kind.is_rotational() {
            joint * Rotation3::from_axis_angle(&self.axis, value)
        } else {
            joint * Translation3::from(self.axis.into_inner() * value)
        }
    }
}
