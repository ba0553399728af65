use crate::joint::Joint;
use crate::math::{AxisKind, Frame, sin_cos_all, to_isometry, to_matrix_isometry};
use crate::{ChainBuilder, KinematicsError};
use nalgebra::{
    Dim, Isometry3, IsometryMatrix3, Matrix, Matrix6xX, Point3, StorageMut, U6, Vector3,
};

/// A named link of the robot, rigidly attached to one of the chain's frames.
///
/// URDF links that fixed joints join to a moving link (a flange, a hand, a TCP frame) keep
/// their names here, so geometry and points can be attached to them.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    pub(crate) name: String,
    pub(crate) frame: usize,
    pub(crate) frame_from_link: IsometryMatrix3<f64>,
}

impl Link {
    /// The link's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Index of the chain frame the link moves with: 0 is the base, `i` moves with joint `i`.
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The link's pose in that frame.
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
}

/// The scratch buffers of one [`Chain`]'s evaluations: every frame's pose and the tool pose.
///
/// Made by [`Chain::new_data`]; reused across calls so forward kinematics and Jacobians
/// allocate nothing. Its contents are those of the last call that updated the frames.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainData {
    frames: Vec<IsometryMatrix3<f64>>,
    tool: IsometryMatrix3<f64>,
    jacobian: Matrix6xX<f64>,
    sin_cos: Vec<(f64, f64)>,
}

impl ChainData {
    /// Pose of every frame in the chain's base frame (`dof + 1` entries), as of the last update.
    pub fn frames(&self) -> &[IsometryMatrix3<f64>] {
        &self.frames
    }

    /// Pose of frame `index` in the chain's base frame, if the chain has that frame.
    pub fn frame(&self, index: usize) -> Option<&IsometryMatrix3<f64>> {
        self.frames.get(index)
    }

    /// The tool pose in the chain's base frame (`base_from_tool`), as of the last update.
    pub fn tool_pose(&self) -> &IsometryMatrix3<f64> {
        &self.tool
    }
}

impl Chain {
    /// Starts a [`ChainBuilder`] for a chain described joint by joint.
    pub fn builder() -> ChainBuilder {
        ChainBuilder::new()
    }

    /// The chain's name (the URDF robot name, or what the builder was given).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Pose of the first joint's parent (the root link) in the chain's base frame.
    pub fn base(&self) -> &IsometryMatrix3<f64> {
        &self.base
    }

    /// Pose of the tool frame in the last joint's frame.
    pub fn tool(&self) -> &IsometryMatrix3<f64> {
        &self.tool
    }

    /// The named links, in chain order.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The link of that name, if the chain has it.
    pub fn link(&self, name: &str) -> Option<&Link> {
        self.links.iter().find(|l| l.name == name)
    }

    /// Lower position limit of every joint.
    pub fn lower_limits(&self) -> &[f64] {
        &self.lower
    }

    /// Upper position limit of every joint.
    pub fn upper_limits(&self) -> &[f64] {
        &self.upper
    }

    /// The joint-centre points, one per joint, each in its joint's frame (the seed's Eq. 4).
    pub fn joint_centre_points(&self) -> &[Point3<f64>] {
        &self.joint_centres
    }

    /// The same chain placed at another base pose (`reference_from_root`).
    pub fn with_base(mut self, base: Isometry3<f64>) -> Result<Chain, KinematicsError> {
        crate::builder::check_finite("base transform", &base)?;
        self.base = to_matrix_isometry(&base);
        Ok(self)
    }

    /// The same chain with another tool transform (`last_frame_from_tool`).
    pub fn with_tool(mut self, tool: Isometry3<f64>) -> Result<Chain, KinematicsError> {
        crate::builder::check_finite("tool transform", &tool)?;
        self.tool = to_matrix_isometry(&tool);
        Ok(self)
    }

    /// The same chain with other joint-centre points, one per joint in its joint's frame.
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

    /// Fresh scratch buffers for this chain.
    pub fn new_data(&self) -> ChainData {
        ChainData {
            frames: vec![self.base; self.dof() + 1],
            tool: self.base * self.tool,
            jacobian: Matrix6xX::zeros(self.dof()),
            sin_cos: vec![(0.0, 1.0); self.dof()],
        }
    }

    /// Checks that `q` has one finite value per joint.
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
    pub fn within_limits(&self, q: &[f64]) -> bool {
        self.check_limits(q).is_ok()
    }

    /// Clamps each value of `q` into its joint's position limits (NaN stays NaN).
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        for ((v, lo), hi) in q.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// The middle of each joint's position range (0 for unlimited joints).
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
    /// [`ChainData::tool_pose`].
    pub fn update_frames(&self, q: &[f64], data: &mut ChainData) -> Result<(), KinematicsError> {
        self.check_joints(q)?;
        self.check_data(data)?;
        self.update_frames_unchecked(q, data);
        Ok(())
    }

    fn update_frames_unchecked(&self, q: &[f64], data: &mut ChainData) {
        // All sines and cosines first: they are independent, so they pipeline, while the
        // frame products below form one dependent chain.
        sin_cos_all(q, |i| self.joints[i].offset, &mut data.sin_cos);
        // The running pose stays in registers; each frame is stored as it is passed.
        let mut frame = Frame::from_isometry(&self.base);
        data.frames[0] = self.base;
        let steps = self.joints.iter().zip(q).zip(&data.sin_cos);
        for (((joint, &v), &sc), out) in steps.zip(&mut data.frames[1..]) {
            joint.apply(&mut frame, v + joint.offset, sc);
            frame.write_to(out);
        }
        data.tool = data.frames[self.dof()] * self.tool;
    }

    /// Forward kinematics: the tool pose in the chain's base frame (`base_from_tool`) for `q`.
    /// Every frame pose is left in `data`.
    pub fn forward_kinematics(
        &self,
        q: &[f64],
        data: &mut ChainData,
    ) -> Result<Isometry3<f64>, KinematicsError> {
        self.update_frames(q, data)?;
        Ok(to_isometry(&data.tool))
    }

    /// Pose of a named link in the chain's base frame, from the frames in `data`.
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
    pub fn point_jacobian_into<C: Dim, S: StorageMut<f64, U6, C>>(
        &self,
        data: &ChainData,
        frame: usize,
        point: &Point3<f64>,
        out: &mut Matrix<f64, U6, C, S>,
    ) -> Result<(), KinematicsError> {
        self.check_columns(out.ncols())?;
        let p = (self.frame_pose(frame, data)? * point).coords;
        self.write_jacobian(data, frame, &p, out);
        Ok(())
    }

    /// Yoshikawa's manipulability sqrt(det(J J^T)) at the tool for `q` (sqrt(det(J^T J)) for
    /// chains with fewer than six joints); zero at singularities.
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
            last: self.dof(),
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
        if data.frames.len() == self.dof() + 1 {
            Ok(())
        } else {
            Err(KinematicsError::MismatchedData {
                expected: self.dof() + 1,
                got: data.frames.len(),
            })
        }
    }
}

/// A joint's axis in the base frame; for principal axes, a column of the frame's rotation.
#[inline]
fn world_axis(frame: &IsometryMatrix3<f64>, joint: &Joint) -> Vector3<f64> {
    let r = frame.rotation.matrix();
    match joint.axis_kind {
        // The axis is the column that the rotation leaves alone.
        AxisKind::Principal {
            first,
            second,
            sign,
        } => r.column(3 - first - second) * sign,
        AxisKind::General(a) => r * a,
    }
}
