use crate::extra::{ExtraFrame, ExtraJoint, JointSource};
use crate::joint::Joint;
use crate::math::{AxisKind, Frame, sin_cos_all, to_isometry, to_matrix_isometry};
use crate::{ChainBuilder, KinematicsError};
use nalgebra::{
    Dim, Isometry3, IsometryMatrix3, Matrix, Matrix6xX, Point3, StorageMut, U6, Vector3,
};

/// A named link of the robot, rigidly attached to one of the chain's frames.
///
/// URDF links that fixed joints join to a moving link (a flange, a hand, a TCP frame) keep
/// their names here, so geometry and points can be attached to them, and so do links off the
/// base-to-tip path: those fixed to a chain link or to the base (a camera mount, `ee_link`
/// past `tool0`), and those moved by joints off the path (fingers), which ride on frames of
/// their own after the chain frames (see [`Chain::extra_frames`]). Every link is posed by
/// `data.frames()[link.frame()] * link.frame_from_link()`.
///
/// ```
/// let chain = reach_kinematics::robots::panda();
/// let names: Vec<_> = chain.links().iter().map(|l| l.name()).collect();
/// assert_eq!(names.last(), Some(&"panda_hand_tcp"));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    pub(crate) name: String,
    pub(crate) frame: usize,
    pub(crate) frame_from_link: IsometryMatrix3<f64>,
}

impl Link {
    /// The link's name.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert_eq!(chain.link("panda_hand").unwrap().name(), "panda_hand");
    /// ```
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Index of the frame the link moves with: 0 is the base, `i` in `1..=dof` moves with joint
    /// `i`, and `dof + 1 + k` is extra frame `k` ([`Chain::extra_frames`]), moved by a joint off
    /// the base-to-tip path.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert_eq!(chain.link("panda_link0").unwrap().frame(), 0);
    /// ```
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The link's pose in that frame.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// // The flange link sits 0.107 m along joint 7's axis.
    /// let flange = chain.link("panda_link8").unwrap();
    /// assert!((flange.frame_from_link().translation.z - 0.107).abs() < 1e-12);
    /// ```
    pub fn frame_from_link(&self) -> &IsometryMatrix3<f64> {
        &self.frame_from_link
    }
}

/// An immutable serial kinematic chain: joints, base and tool transforms, named links.
///
/// A chain is validated when it is built, is `Send + Sync`, and holds no mutable state:
/// every evaluation writes into a [`ChainData`] made by [`Chain::new_data`], so one chain in
/// an `Arc` can serve many threads, each with its own data.
///
/// Frames are numbered `0..=dof`: frame 0 is the chain's base frame placed by the base
/// transform, frame `i` moves with joint `i`, and the tool frame sits at the tool transform in
/// frame `dof`. Every pose is expressed in the chain's base frame, in metres and radians.
///
/// ```
/// use reach_kinematics::robots;
/// use std::sync::Arc;
/// // One model shared by threads, one ChainData each.
/// let chain = Arc::new(robots::panda());
/// let worker = {
///     let chain = Arc::clone(&chain);
///     std::thread::spawn(move || {
///         let mut data = chain.new_data();
///         chain.forward_kinematics(&robots::PANDA_NEUTRAL, &mut data).map(|t| t.translation.z)
///     })
/// };
/// let z = worker.join().unwrap()?;
/// assert!(z > 0.4);
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) base: IsometryMatrix3<f64>,
    pub(crate) tool: IsometryMatrix3<f64>,
    pub(crate) links: Vec<Link>,
    pub(crate) joint_centres: Vec<Point3<f64>>,
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
    /// Each joint's offset, gathered for the vectorised sine and cosine pass.
    pub(crate) offsets: Vec<f64>,
    /// Moving joints off the path that mimic nothing: positions set on the data.
    pub(crate) extra_joints: Vec<ExtraJoint>,
    /// Frames moved by joints off the path, each after its parent.
    pub(crate) extra_frames: Vec<ExtraFrame>,
}

/// The scratch buffers of one [`Chain`]'s evaluations: every frame's pose and the tool pose.
///
/// Made by [`Chain::new_data`]; reused across calls so forward kinematics and Jacobians
/// allocate nothing. Its contents are those of the last call that updated the frames.
///
/// ```
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let mut data = chain.new_data();
/// for q in [robots::PANDA_NEUTRAL, robots::PANDA_SEED_CONFIGURATION] {
///     chain.update_frames(&q, &mut data)?; // reuses the same buffers
/// }
/// assert!((data.tool_pose().translation.z - 0.5215).abs() < 1e-9);
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ChainData {
    frames: Vec<IsometryMatrix3<f64>>,
    extra: Vec<f64>,
    tool: IsometryMatrix3<f64>,
    jacobian: Matrix6xX<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl ChainData {
    /// Pose of every frame in the chain's base frame, as of the last update: the `dof + 1`
    /// chain frames, then one per [`Chain::extra_frames`] entry (none for most chains).
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
    /// assert_eq!(data.frames().len(), 8);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn frames(&self) -> &[IsometryMatrix3<f64>] {
        &self.frames
    }

    /// Pose of frame `index` in the chain's base frame, if the chain has that frame.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// chain.update_frames(&[0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0], &mut data)?;
    /// // Joint 1 sits 0.333 m above the base.
    /// assert!((data.frame(1).unwrap().translation.z - 0.333).abs() < 1e-12);
    /// assert!(data.frame(8).is_none());
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn frame(&self, index: usize) -> Option<&IsometryMatrix3<f64>> {
        self.frames.get(index)
    }

    /// The tool pose in the chain's base frame (`base_from_tool`), as of the last update.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// let tool = chain.forward_kinematics(&robots::PANDA_NEUTRAL, &mut data)?;
    /// assert!((data.tool_pose().translation.vector - tool.translation.vector).norm() < 1e-15);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn tool_pose(&self) -> &IsometryMatrix3<f64> {
        &self.tool
    }

    /// The position of every extra joint ([`Chain::extra_joints`]), used by the next update.
    ///
    /// ```
    /// use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// let mut data = chain.new_data();
    /// chain.set_extra_position(&mut data, "panda_finger_joint1", 0.03)?;
    /// assert_eq!(data.extra_positions(), &[0.03]);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn extra_positions(&self) -> &[f64] {
        &self.extra
    }
}

impl Chain {
    /// Starts a [`ChainBuilder`] for a chain described joint by joint.
    ///
    /// ```
    /// use reach_kinematics::{Chain, JointSpec, nalgebra::{Isometry3, Vector3}};
    /// let chain = Chain::builder()
    ///     .joint(JointSpec::continuous("j", Isometry3::identity(), Vector3::z()))
    ///     .build()?;
    /// assert_eq!(chain.dof(), 1);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn builder() -> ChainBuilder {
        ChainBuilder::new()
    }

    /// The chain's name (the URDF robot name, or what the builder was given).
    ///
    /// ```
    /// assert_eq!(reach_kinematics::robots::panda().name(), "panda");
    /// ```
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of moving joints.
    ///
    /// ```
    /// assert_eq!(reach_kinematics::robots::panda().dof(), 7);
    /// ```
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints, base to tip.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert_eq!(chain.joints()[0].name(), "panda_joint1");
    /// ```
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Pose of the first joint's parent (the root link) in the chain's base frame.
    ///
    /// ```
    /// use reach_kinematics::nalgebra::{Isometry3, IsometryMatrix3};
    /// let chain = reach_kinematics::robots::panda().with_base(Isometry3::translation(0.0, 0.99, 0.0))?;
    /// assert_eq!(chain.base().translation.y, 0.99);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn base(&self) -> &IsometryMatrix3<f64> {
        &self.base
    }

    /// Pose of the tool frame in the last joint's frame.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// // 0.107 m flange plus the 0.103 m tool point.
    /// assert!((chain.tool().translation.z - 0.210).abs() < 1e-12);
    /// ```
    pub fn tool(&self) -> &IsometryMatrix3<f64> {
        &self.tool
    }

    /// The named links, by frame: the base link first; within a frame the links on the
    /// base-to-tip path first, in chain order, then those off it.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert_eq!(chain.links().first().unwrap().name(), "panda_link0");
    /// // `world` is fixed above the base: it rides on frame 0.
    /// assert_eq!(chain.link("world").unwrap().frame(), 0);
    /// ```
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The joints off the base-to-tip path that mimic nothing (gripper fingers): their
    /// positions are set on the data with [`Chain::set_extra_position`].
    ///
    /// ```
    /// use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_joints().len(), 1);
    /// assert!(robots::panda().extra_joints().is_empty());
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn extra_joints(&self) -> &[ExtraJoint] {
        &self.extra_joints
    }

    /// The frames moved by joints off the path, frame `dof + 1 + k` of the data being entry `k`.
    ///
    /// ```
    /// use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_frames().len(), 2); // one per finger
    /// assert_eq!(chain.new_data().frames().len(), chain.dof() + 1 + 2);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn extra_frames(&self) -> &[ExtraFrame] {
        &self.extra_frames
    }

    /// Index of the extra joint of that name, if there is one.
    ///
    /// ```
    /// use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// assert_eq!(chain.extra_joint_index("panda_finger_joint1"), Some(0));
    /// assert_eq!(chain.extra_joint_index("panda_finger_joint2"), None); // a mimic
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn extra_joint_index(&self, name: &str) -> Option<usize> {
        self.extra_joints.iter().position(|j| j.name == name)
    }

    /// Sets the position of the extra joint `name` in `data`, within its limits; frames move
    /// at the next [`Chain::update_frames`].
    ///
    /// ```
    /// use reach_kinematics::{Chain, KinematicsError, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// let mut data = chain.new_data();
    /// // Open the gripper to 6.5 cm: each finger 3.25 cm from the centre.
    /// chain.set_extra_position(&mut data, "panda_finger_joint1", 0.0325)?;
    /// chain.update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)?;
    /// let left = chain.link_pose(chain.link("panda_leftfinger").unwrap(), &data)?;
    /// let right = chain.link_pose(chain.link("panda_rightfinger").unwrap(), &data)?;
    /// assert!(((left.translation.vector - right.translation.vector).norm() - 0.065).abs() < 1e-12);
    /// let err = chain.set_extra_position(&mut data, "panda_finger_joint1", 0.05).unwrap_err();
    /// assert!(matches!(err, KinematicsError::ExtraOutOfLimits { .. }));
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn set_extra_position(
        &self,
        data: &mut ChainData,
        name: &str,
        value: f64,
    ) -> Result<(), KinematicsError> {
        self.check_data(data)?;
        let index =
            self.extra_joint_index(name)
                .ok_or_else(|| KinematicsError::UnknownExtraJoint {
                    name: name.to_owned(),
                })?;
        self.check_extra(index, value)?;
        data.extra[index] = value;
        Ok(())
    }

    /// Sets every extra joint's position, in [`Chain::extra_joints`] order; nothing changes
    /// unless all are valid.
    ///
    /// ```
    /// use reach_kinematics::{Chain, KinematicsError, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// let mut data = chain.new_data();
    /// chain.set_extra_positions(&mut data, &[0.04])?;
    /// assert_eq!(data.extra_positions(), &[0.04]);
    /// let err = chain.set_extra_positions(&mut data, &[f64::NAN]).unwrap_err();
    /// assert!(matches!(err, KinematicsError::NonFiniteExtraPosition { .. }));
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn set_extra_positions(
        &self,
        data: &mut ChainData,
        values: &[f64],
    ) -> Result<(), KinematicsError> {
        self.check_data(data)?;
        if values.len() != self.extra_joints.len() {
            return Err(KinematicsError::WrongLength {
                expected: self.extra_joints.len(),
                got: values.len(),
            });
        }
        for (index, &value) in values.iter().enumerate() {
            self.check_extra(index, value)?;
        }
        data.extra.copy_from_slice(values);
        Ok(())
    }

    fn check_extra(&self, index: usize, value: f64) -> Result<(), KinematicsError> {
        let joint = &self.extra_joints[index];
        if !value.is_finite() {
            return Err(KinematicsError::NonFiniteExtraPosition {
                joint: joint.name.clone(),
                value,
            });
        }
        if !joint.limits.contains(value) {
            return Err(KinematicsError::ExtraOutOfLimits {
                joint: joint.name.clone(),
                value,
                lower: joint.limits.lower,
                upper: joint.limits.upper,
            });
        }
        Ok(())
    }

    /// The same chain without extra joints and frames, and without the links on those frames:
    /// forward kinematics then costs what the base-to-tip path costs.
    ///
    /// ```
    /// use reach_kinematics::{Chain, robots};
    /// let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")?;
    /// let arm = chain.without_extra_frames();
    /// assert!(arm.extra_frames().is_empty() && arm.link("panda_leftfinger").is_none());
    /// assert_eq!(arm.new_data().frames().len(), 8);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn without_extra_frames(mut self) -> Chain {
        let dof = self.dof();
        self.links.retain(|l| l.frame <= dof);
        self.extra_frames.clear();
        self.extra_joints.clear();
        self
    }

    /// The link of that name, if the chain has it.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// let hand = chain.link("panda_hand").unwrap();
    /// assert_eq!(hand.frame(), 7); // moves with joint 7
    /// assert!(chain.link("panda_leftfinger").is_none()); // robots::panda() leaves the fingers out
    /// ```
    pub fn link(&self, name: &str) -> Option<&Link> {
        self.links.iter().find(|l| l.name == name)
    }

    /// Lower position limit of every joint.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// assert_eq!(robots::panda().lower_limits(), robots::PANDA_LOWER);
    /// ```
    pub fn lower_limits(&self) -> &[f64] {
        &self.lower
    }

    /// Upper position limit of every joint.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// assert_eq!(robots::panda().upper_limits(), robots::PANDA_UPPER);
    /// ```
    pub fn upper_limits(&self) -> &[f64] {
        &self.upper
    }

    /// The joint-centre points, one per joint, each in its joint's frame (the seed's Eq. 4).
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda_dh();
    /// assert_eq!(chain.joint_centre_points()[0].z, 0.141);
    /// ```
    pub fn joint_centre_points(&self) -> &[Point3<f64>] {
        &self.joint_centres
    }

    /// The same chain placed at another base pose (`reference_from_root`).
    ///
    /// ```
    /// use reach_kinematics::{robots, nalgebra::Isometry3};
    /// // The blue robot of the stacking world stands at y = +0.99.
    /// let chain = robots::panda().with_base(Isometry3::translation(0.0, 0.99, 0.0))?;
    /// let tool = chain.forward_kinematics(&robots::PANDA_SEED_CONFIGURATION, &mut chain.new_data())?;
    /// assert!((tool.translation.y - 0.99).abs() < 1e-9);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn with_base(mut self, base: Isometry3<f64>) -> Result<Chain, KinematicsError> {
        crate::builder::check_finite("base transform", &base)?;
        self.base = to_matrix_isometry(&base);
        Ok(self)
    }

    /// The same chain with another tool transform (`last_frame_from_tool`).
    ///
    /// ```
    /// use reach_kinematics::{robots, nalgebra::Isometry3};
    /// // Move the tool point 2 cm further out along the flange axis.
    /// let chain = robots::panda().with_tool(Isometry3::translation(0.0, 0.0, 0.23))?;
    /// let tool = chain.forward_kinematics(&robots::PANDA_SEED_CONFIGURATION, &mut chain.new_data())?;
    /// assert!((tool.translation.z - 0.5015).abs() < 1e-9);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn with_tool(mut self, tool: Isometry3<f64>) -> Result<Chain, KinematicsError> {
        crate::builder::check_finite("tool transform", &tool)?;
        self.tool = to_matrix_isometry(&tool);
        Ok(self)
    }

    /// The same chain with other joint-centre points, one per joint in its joint's frame.
    ///
    /// ```
    /// use reach_kinematics::{robots, nalgebra::Point3};
    /// let chain = robots::panda().with_joint_centres(&[Point3::origin(); 7])?;
    /// let centres = chain.joint_centres(&robots::PANDA_NEUTRAL, &mut chain.new_data())?;
    /// assert_eq!(centres[0], Point3::new(0.0, 0.0, 0.333)); // the frame origin
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn with_joint_centres(mut self, points: &[Point3<f64>]) -> Result<Chain, KinematicsError> {
        self.check_len(points.len())?;
        if points
            .iter()
            .any(|p| !p.coords.iter().all(|c| c.is_finite()))
        {
            return Err(KinematicsError::NonFiniteTransform {
                what: "joint centre point".into(),
            });
        }
        self.joint_centres = points.to_vec();
        Ok(self)
    }

    /// Fresh scratch buffers for this chain, extra joints at their default positions.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// let data = chain.new_data();
    /// assert_eq!(data.frames().len(), chain.dof() + 1);
    /// ```
    pub fn new_data(&self) -> ChainData {
        ChainData {
            frames: vec![self.base; self.frame_count()],
            extra: self.extra_joints.iter().map(|j| j.default).collect(),
            tool: self.base * self.tool,
            jacobian: Matrix6xX::zeros(self.dof()),
            sin: vec![0.0; self.dof()],
            cos: vec![1.0; self.dof()],
        }
    }

    /// Checks that `q` has one finite value per joint.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert!(chain.check_joints(&[0.0; 7]).is_ok());
    /// assert!(chain.check_joints(&[0.0; 6]).is_err());
    /// assert!(chain.check_joints(&[f64::NAN; 7]).is_err());
    /// ```
    pub fn check_joints(&self, q: &[f64]) -> Result<(), KinematicsError> {
        self.check_len(q.len())?;
        match q.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(KinematicsError::NonFiniteJoint {
                index,
                value: q[index],
            }),
            None => Ok(()),
        }
    }

    /// Checks `q` as [`Chain::check_joints`] does, and that it lies within the position limits.
    ///
    /// ```
    /// use reach_kinematics::{robots, KinematicsError};
    /// let chain = robots::panda();
    /// assert!(chain.check_limits(&robots::PANDA_NEUTRAL).is_ok());
    /// // Joint 4 must stay below -0.0698 rad.
    /// let err = chain.check_limits(&[0.0; 7]).unwrap_err();
    /// assert!(matches!(err, KinematicsError::OutOfLimits { index: 3, .. }));
    /// ```
    pub fn check_limits(&self, q: &[f64]) -> Result<(), KinematicsError> {
        self.check_joints(q)?;
        for (index, &value) in q.iter().enumerate() {
            let (lower, upper) = (self.lower[index], self.upper[index]);
            if !(lower..=upper).contains(&value) {
                return Err(KinematicsError::OutOfLimits {
                    index,
                    value,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }

    /// Whether `q` is the right length, finite and within the position limits.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// assert!(robots::panda().within_limits(&robots::PANDA_NEUTRAL));
    /// assert!(!robots::panda().within_limits(&[0.0; 7]));
    /// ```
    pub fn within_limits(&self, q: &[f64]) -> bool {
        self.check_limits(q).is_ok()
    }

    /// Clamps each value of `q` into its joint's position limits (NaN stays NaN).
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut q = [9.0; 7];
    /// chain.clamp_to_limits(&mut q);
    /// assert_eq!(q, robots::PANDA_UPPER);
    /// ```
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        for ((v, lo), hi) in q.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// The middle of each joint's position range (0 for unlimited joints).
    ///
    /// ```
    /// let mid = reach_kinematics::robots::panda().mid_limits();
    /// assert!((mid[3] + 1.5708).abs() < 1e-12);
    /// ```
    pub fn mid_limits(&self) -> Vec<f64> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(lo, hi)| {
                let mid = 0.5 * (lo + hi);
                if mid.is_finite() { mid } else { 0.0 }
            })
            .collect()
    }

    /// Computes every frame pose for `q` into `data`; the tool pose is then
    /// [`ChainData::tool_pose`]. Extra frames ([`Chain::extra_frames`]) follow `q` and the
    /// extra-joint positions held in `data`.
    ///
    /// Any finite joint value is valid: beyond 1e5 rad the sines and cosines come from libm,
    /// whose exact argument reduction gives the pose at `q mod 2 pi` even at 1e300.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)?;
    /// assert!((data.tool_pose().translation.x - 0.5545).abs() < 1e-9);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn update_frames(&self, q: &[f64], data: &mut ChainData) -> Result<(), KinematicsError> {
        self.check_joints(q)?;
        self.check_data(data)?;
        self.update_frames_unchecked(q, data);
        Ok(())
    }

    fn update_frames_unchecked(&self, q: &[f64], data: &mut ChainData) {
        // All sines and cosines first: they are independent, so they pipeline, while the
        // frame products below form one dependent chain.
        sin_cos_all(q, &self.offsets, &mut data.sin, &mut data.cos);
        // The running pose stays in registers; each frame is stored as it is passed.
        let mut frame = Frame::from_isometry(&self.base);
        data.frames[0] = self.base;
        let n = self.dof();
        // Equal-length slices let the compiler drop the bounds checks in the loop.
        let (q, sin, cos) = (&q[..n], &data.sin[..n], &data.cos[..n]);
        let frames = &mut data.frames[1..=n];
        for (i, joint) in self.joints.iter().enumerate() {
            joint.apply(&mut frame, q[i] + joint.offset, (sin[i], cos[i]));
            frame.write_to(&mut frames[i]);
        }
        data.tool = data.frames[self.dof()] * self.tool;
        if !self.extra_frames.is_empty() {
            self.update_extra_frames(q, data);
        }
    }

    // Kept out of line: chains without extra frames pay one length test.
    #[inline(never)]
    fn update_extra_frames(&self, q: &[f64], data: &mut ChainData) {
        let first = self.dof() + 1;
        for (k, frame) in self.extra_frames.iter().enumerate() {
            let source = match frame.source {
                JointSource::Chain(i) => q[i],
                JointSource::Extra(i) => data.extra[i],
            };
            let value = frame.multiplier * source + frame.offset;
            data.frames[first + k] = frame.pose(&data.frames[frame.parent], value);
        }
    }

    /// Forward kinematics: the tool pose in the chain's base frame (`base_from_tool`) for `q`.
    /// Every frame pose is left in `data`.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let tool = chain.forward_kinematics(&robots::PANDA_SEED_CONFIGURATION, &mut chain.new_data())?;
    /// // The gripper points straight down.
    /// let approach = tool.rotation * reach_kinematics::nalgebra::Vector3::z();
    /// assert!((approach.z + 1.0).abs() < 1e-9);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn forward_kinematics(
        &self,
        q: &[f64],
        data: &mut ChainData,
    ) -> Result<Isometry3<f64>, KinematicsError> {
        self.update_frames(q, data)?;
        Ok(to_isometry(&data.tool))
    }

    /// Pose of a named link in the chain's base frame, from the frames in `data`.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)?;
    /// let hand = chain.link_pose(chain.link("panda_hand").unwrap(), &data)?;
    /// // The hand sits 0.103 m above the tool point, which is 0.5215 m high.
    /// assert!((hand.translation.z - 0.6245).abs() < 1e-9);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn link_pose(
        &self,
        link: &Link,
        data: &ChainData,
    ) -> Result<IsometryMatrix3<f64>, KinematicsError> {
        let frame = self.frame_pose(link.frame, data)?;
        Ok(frame * link.frame_from_link)
    }

    /// Position in the chain's base frame of a point given in frame `frame`, from the frames in
    /// `data` ("any point on any link").
    ///
    /// ```
    /// use reach_kinematics::{robots, nalgebra::Point3};
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
    /// // A point 0.1 m up joint 1's axis.
    /// let p = chain.point_position(&data, 1, &Point3::new(0.0, 0.0, 0.1))?;
    /// assert!((p.z - 0.433).abs() < 1e-12);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn point_position(
        &self,
        data: &ChainData,
        frame: usize,
        point: &Point3<f64>,
    ) -> Result<Point3<f64>, KinematicsError> {
        Ok(self.frame_pose(frame, data)? * point)
    }

    /// The seed's joint positions (Eq. 3 and 4): each joint's centre point and then the tool
    /// origin, `dof + 1` points in the chain's base frame.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let centres = chain.joint_centres(&robots::PANDA_SEED_CONFIGURATION, &mut chain.new_data())?;
    /// assert_eq!(centres.len(), 8);
    /// assert!((centres[2].z - 0.528).abs() < 1e-9);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn joint_centres(
        &self,
        q: &[f64],
        data: &mut ChainData,
    ) -> Result<Vec<Point3<f64>>, KinematicsError> {
        self.update_frames(q, data)?;
        let mut out = vec![Point3::origin(); self.dof() + 1];
        self.joint_centres_into(data, &mut out)?;
        Ok(out)
    }

    /// [`Chain::joint_centres`] from the frames already in `data`, written into `out`
    /// (`dof + 1` points).
    ///
    /// ```
    /// use reach_kinematics::{robots, nalgebra::Point3};
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// let mut out = [Point3::origin(); 8];
    /// chain.update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)?;
    /// chain.joint_centres_into(&data, &mut out)?;
    /// assert!((out[7].x - 0.5545).abs() < 1e-9);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn joint_centres_into(
        &self,
        data: &ChainData,
        out: &mut [Point3<f64>],
    ) -> Result<(), KinematicsError> {
        self.check_data(data)?;
        if out.len() != self.dof() + 1 {
            return Err(KinematicsError::WrongBufferShape {
                expected: self.dof() + 1,
                got: out.len(),
            });
        }
        for (i, p) in self.joint_centres.iter().enumerate() {
            out[i] = data.frames[i + 1] * p;
        }
        out[self.dof()] = data.tool.translation.vector.into();
        Ok(())
    }

    /// The geometric Jacobian (6 x dof; linear rows first, then angular) of the tool point in
    /// the chain's base frame at `q` (the seed's Eq. 10 to 13).
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let j = chain.jacobian(&robots::PANDA_SEED_CONFIGURATION, &mut chain.new_data())?;
    /// // Joint 1 turns about the base z axis: its angular column is (0, 0, 1).
    /// assert!((j[(5, 0)] - 1.0).abs() < 1e-12);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn jacobian(
        &self,
        q: &[f64],
        data: &mut ChainData,
    ) -> Result<Matrix6xX<f64>, KinematicsError> {
        let mut out = Matrix6xX::zeros(self.dof());
        self.jacobian_into(q, data, &mut out)?;
        Ok(out)
    }

    /// [`Chain::jacobian`] without allocating: updates the frames in `data` and writes the
    /// Jacobian into `out`, any 6-row matrix or view with `dof` columns (`Matrix6xX`,
    /// `SMatrix<f64, 6, 7>`, ...).
    ///
    /// ```
    /// use reach_kinematics::{robots, nalgebra::SMatrix};
    /// let chain = robots::panda();
    /// let (mut data, mut j) = (chain.new_data(), SMatrix::<f64, 6, 7>::zeros());
    /// chain.jacobian_into(&robots::PANDA_NEUTRAL, &mut data, &mut j)?;
    /// assert!((j[(5, 0)] - 1.0).abs() < 1e-12);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn jacobian_into<C: Dim, S: StorageMut<f64, U6, C>>(
        &self,
        q: &[f64],
        data: &mut ChainData,
        out: &mut Matrix<f64, U6, C, S>,
    ) -> Result<(), KinematicsError> {
        self.check_columns(out.ncols())?;
        self.update_frames(q, data)?;
        let tool_point = data.tool.translation.vector;
        self.write_jacobian(data, self.dof(), &tool_point, out);
        Ok(())
    }

    /// The geometric Jacobian of a point fixed in frame `frame` (given in that frame), from the
    /// frames already in `data`. Angular rows are the frame's angular velocity; columns of
    /// joints beyond the frame are zero.
    ///
    /// ```
    /// use reach_kinematics::{robots, nalgebra::{Matrix6xX, Point3}};
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// chain.update_frames(&robots::PANDA_NEUTRAL, &mut data)?;
    /// let mut j = Matrix6xX::zeros(7);
    /// // The elbow (frame 4) does not move with joints 5 to 7.
    /// chain.point_jacobian_into(&data, 4, &Point3::origin(), &mut j)?;
    /// assert!(j.columns(4, 3).iter().all(|v| *v == 0.0));
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn point_jacobian_into<C: Dim, S: StorageMut<f64, U6, C>>(
        &self,
        data: &ChainData,
        frame: usize,
        point: &Point3<f64>,
        out: &mut Matrix<f64, U6, C, S>,
    ) -> Result<(), KinematicsError> {
        self.check_columns(out.ncols())?;
        let p = (self.frame_pose(frame, data)? * point).coords;
        let mut root = frame;
        while root > self.dof() {
            root = self.extra_frames[root - self.dof() - 1].parent;
        }
        self.write_jacobian(data, root, &p, out);
        self.add_mimic_columns(data, frame, &p, out);
        Ok(())
    }

    /// Adds, for each extra frame from `frame` down to the chain, the motion of a joint that
    /// mimics a chain joint (`d value / d q_i = multiplier`).
    fn add_mimic_columns<C: Dim, S: StorageMut<f64, U6, C>>(
        &self,
        data: &ChainData,
        mut frame: usize,
        point: &Vector3<f64>,
        out: &mut Matrix<f64, U6, C, S>,
    ) {
        while frame > self.dof() {
            let extra = &self.extra_frames[frame - self.dof() - 1];
            if let JointSource::Chain(i) = extra.source {
                let pose = &data.frames[frame];
                let axis = pose.rotation * extra.axis.into_inner() * extra.multiplier;
                let mut column = out.column_mut(i);
                if extra.kind.is_rotational() {
                    let lever = point - pose.translation.vector;
                    let mut linear = column.fixed_rows_mut::<3>(0);
                    linear += axis.cross(&lever);
                    let mut angular = column.fixed_rows_mut::<3>(3);
                    angular += axis;
                } else {
                    let mut linear = column.fixed_rows_mut::<3>(0);
                    linear += axis;
                }
            }
            frame = extra.parent;
        }
    }

    /// Yoshikawa's manipulability sqrt(det(J J^T)) at the tool for `q` (sqrt(det(J^T J)) for
    /// chains with fewer than six joints); zero at singularities.
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// let ready = chain.manipulability(&robots::PANDA_NEUTRAL, &mut data)?;
    /// let stretched = chain.manipulability(&[0.0; 7], &mut data)?; // singular
    /// assert!(ready > 0.05 && stretched < 1e-6);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn manipulability(&self, q: &[f64], data: &mut ChainData) -> Result<f64, KinematicsError> {
        let mut jacobian = std::mem::take(&mut data.jacobian);
        let result = self.jacobian_into(q, data, &mut jacobian);
        let value = crate::manipulability(&jacobian);
        data.jacobian = jacobian;
        result.map(|()| value)
    }

    fn write_jacobian<C: Dim, S: StorageMut<f64, U6, C>>(
        &self,
        data: &ChainData,
        upto: usize,
        point: &Vector3<f64>,
        out: &mut Matrix<f64, U6, C, S>,
    ) {
        for (i, joint) in self.joints.iter().enumerate() {
            let mut column = out.column_mut(i);
            if i >= upto {
                column.fill(0.0);
                continue;
            }
            let frame = &data.frames[i + 1];
            let axis = world_axis(frame, joint);
            if joint.kind.is_rotational() {
                let lever = point - frame.translation.vector;
                column.fixed_rows_mut::<3>(0).copy_from(&axis.cross(&lever));
                column.fixed_rows_mut::<3>(3).copy_from(&axis);
            } else {
                column.fixed_rows_mut::<3>(0).copy_from(&axis);
                column.fixed_rows_mut::<3>(3).fill(0.0);
            }
        }
    }

    fn frame_pose<'a>(
        &self,
        frame: usize,
        data: &'a ChainData,
    ) -> Result<&'a IsometryMatrix3<f64>, KinematicsError> {
        self.check_data(data)?;
        data.frames.get(frame).ok_or(KinematicsError::UnknownFrame {
            index: frame,
            last: self.frame_count() - 1,
        })
    }

    fn check_len(&self, got: usize) -> Result<(), KinematicsError> {
        if got == self.dof() {
            Ok(())
        } else {
            Err(KinematicsError::WrongLength {
                expected: self.dof(),
                got,
            })
        }
    }

    fn check_columns(&self, got: usize) -> Result<(), KinematicsError> {
        if got == self.dof() {
            Ok(())
        } else {
            Err(KinematicsError::WrongBufferShape {
                expected: self.dof(),
                got,
            })
        }
    }

    fn check_data(&self, data: &ChainData) -> Result<(), KinematicsError> {
        if data.frames.len() == self.frame_count() && data.extra.len() == self.extra_joints.len() {
            Ok(())
        } else {
            Err(KinematicsError::MismatchedData {
                expected: self.frame_count(),
                got: data.frames.len(),
            })
        }
    }

    /// Chain frames plus extra frames.
    fn frame_count(&self) -> usize {
        self.dof() + 1 + self.extra_frames.len()
    }
}

/// A joint's axis in the base frame; for principal axes, a column of the frame's rotation.
#[inline]
fn world_axis(frame: &IsometryMatrix3<f64>, joint: &Joint) -> Vector3<f64> {
    let r = frame.rotation.matrix();
    match joint.axis_kind {
        // The axis is the column that the rotation leaves alone.
        AxisKind::Principal { axis, sign } => r.column(axis.index()) * sign,
        AxisKind::General(a) => r * a,
    }
}
