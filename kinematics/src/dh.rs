use crate::builder::JointSpec;
use crate::joint::{JointKind, JointLimits};
use crate::{Chain, ChainBuilder, KinematicsError};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};

/// Which Denavit-Hartenberg convention a table follows.
///
/// ```
/// use reach_kinematics::{Chain, DhConvention, DhRow};
/// // One link of length 1 with a twist: both conventions place its end at x = 1 ...
/// let row = [DhRow::revolute(1.0, 0.5, 0.0, 0.0)];
/// let standard = Chain::from_dh(&row, DhConvention::Standard)?;
/// let tool = standard.forward_kinematics(&[0.0], &mut standard.new_data())?;
/// assert!((tool.translation.x - 1.0).abs() < 1e-12);
/// // ... but in modified DH the length comes before the joint, so it does not swing.
/// let modified = Chain::from_dh(&row, DhConvention::Modified)?;
/// let tool = modified.forward_kinematics(&[1.0], &mut modified.new_data())?;
/// assert!((tool.translation.x - 1.0).abs() < 1e-12);
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DhConvention {
    /// Standard (distal) DH: `T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`; joint `i` moves
    /// about or along `z_{i-1}`.
    Standard,
    /// Modified (proximal, Craig) DH: `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`;
    /// row `i` holds `a_{i-1}`, `alpha_{i-1}`, `d_i`, `theta_i` and joint `i` moves about or
    /// along `z_i`.
    Modified,
}

/// One row of a DH table (metres and radians).
///
/// For a revolute row, `theta = q + theta_offset` and `d` is constant; for a prismatic row,
/// `d = q + d` and `theta_offset` is the constant theta.
///
/// ```
/// use reach_kinematics::{DhRow, JointKind};
/// let row = DhRow::revolute(0.0, -std::f64::consts::FRAC_PI_2, 0.333, 0.0);
/// assert_eq!(row.kind, JointKind::Revolute);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhRow {
    /// Link length `a`.
    pub a: f64,
    /// Link twist `alpha`.
    pub alpha: f64,
    /// Link offset `d` (the constant part of `d` for a prismatic row).
    pub d: f64,
    /// Joint-angle offset (the constant `theta` for a prismatic row).
    pub theta_offset: f64,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// The joint's limits.
    pub limits: JointLimits,
}

impl DhRow {
    /// A revolute row without position limits.
    ///
    /// ```
    /// use reach_kinematics::DhRow;
    /// let row = DhRow::revolute(0.0825, std::f64::consts::FRAC_PI_2, 0.316, 0.0);
    /// assert_eq!(row.d, 0.316);
    /// ```
    pub fn revolute(a: f64, alpha: f64, d: f64, theta_offset: f64) -> Self {
        DhRow {
            a,
            alpha,
            d,
            theta_offset,
            kind: JointKind::Revolute,
            limits: JointLimits::unlimited(),
        }
    }

    /// A prismatic row without position limits: `d = q + d_offset`.
    ///
    /// ```
    /// use reach_kinematics::{DhRow, JointKind};
    /// assert_eq!(DhRow::prismatic(0.0, 0.0, 0.0, 0.1).kind, JointKind::Prismatic);
    /// ```
    pub fn prismatic(a: f64, alpha: f64, theta: f64, d_offset: f64) -> Self {
        DhRow {
            a,
            alpha,
            d: d_offset,
            theta_offset: theta,
            kind: JointKind::Prismatic,
            limits: JointLimits::unlimited(),
        }
    }

    /// The same row with these limits.
    ///
    /// ```
    /// use reach_kinematics::{DhRow, JointLimits};
    /// let row = DhRow::revolute(0.0, 0.0, 0.3, 0.0).with_limits(JointLimits::new(-1.0, 1.0));
    /// assert_eq!(row.limits.upper, 1.0);
    /// ```
    pub fn with_limits(mut self, limits: JointLimits) -> Self {
        self.limits = limits;
        self
    }
}

fn rot_x(alpha: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::x_axis(), alpha),
    )
}

fn rot_z(theta: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::z_axis(), theta),
    )
}

fn trans(x: f64, z: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(Translation3::new(x, 0.0, z), Rotation3::identity())
}

impl Chain {
    /// A chain from a DH table, one moving joint per row, each named `joint{i}` (from 1); the
    /// DH frames are the links `link0` (the base) to `link{n}`.
    ///
    /// ```
    /// use reach_kinematics::{Chain, DhConvention, DhRow};
    /// // Two 1 m links in a plane: at q = 0 the tool is at x = 2.
    /// let rows = [DhRow::revolute(1.0, 0.0, 0.0, 0.0), DhRow::revolute(1.0, 0.0, 0.0, 0.0)];
    /// let chain = Chain::from_dh(&rows, DhConvention::Standard)?;
    /// let tool = chain.forward_kinematics(&[0.0, 0.0], &mut chain.new_data())?;
    /// assert!((tool.translation.x - 2.0).abs() < 1e-12);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn from_dh(rows: &[DhRow], convention: DhConvention) -> Result<Chain, KinematicsError> {
        let mut builder = ChainBuilder::new().name("dh").base_link("link0");
        for (i, row) in rows.iter().enumerate() {
            let name = format!("joint{}", i + 1);
            if ![row.a, row.alpha, row.d, row.theta_offset]
                .iter()
                .all(|v| v.is_finite())
            {
                return Err(KinematicsError::NonFiniteTransform {
                    what: format!("DH row {}", i + 1),
                });
            }
            let (before, after) = row_parts(row, convention);
            let spec = JointSpec::from_matrix(&name, Some(row.kind), before, Vector3::z())
                .with_limits(row.limits)
                .with_offset(match row.kind {
                    JointKind::Prismatic => row.d,
                    _ => row.theta_offset,
                });
            // The DH frame `i` sits after the row's constant part: name it on the fixed spec.
            let frame = JointSpec::from_matrix(&format!("{name}_fixed"), None, after, Vector3::z())
                .with_child_link(&format!("link{}", i + 1));
            builder = builder.joint(spec).joint(frame);
        }
        builder.build()
    }
}

/// A row's constant transforms before and after the joint's own motion about / along z.
fn row_parts(
    row: &DhRow,
    convention: DhConvention,
) -> (IsometryMatrix3<f64>, IsometryMatrix3<f64>) {
    let prismatic = row.kind == JointKind::Prismatic;
    // Rz(theta) and Tz(d) commute, so the constant one of the pair may sit on either side.
    let constant_z = if prismatic {
        rot_z(row.theta_offset)
    } else {
        trans(0.0, row.d)
    };
    match convention {
        DhConvention::Standard => {
            let twist = trans(row.a, 0.0) * rot_x(row.alpha);
            if prismatic {
                (constant_z, twist)
            } else {
                (IsometryMatrix3::identity(), constant_z * twist)
            }
        }
        DhConvention::Modified => {
            let twist = rot_x(row.alpha) * trans(row.a, 0.0);
            if prismatic {
                (twist * constant_z, IsometryMatrix3::identity())
            } else {
                (twist, constant_z)
            }
        }
    }
}
