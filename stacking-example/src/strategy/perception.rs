//! From the camera's detections to blocks in the world, and a cube's grasp yaws.
//!
//! A detection is `camera_from_block`; the camera rides on the hand, so its pose in the
//! world comes from forward kinematics of the measured joints and the calibration:
//! `world_from_block = world_from_ee * ee_from_camera * camera_from_block`.

use crate::hardware::Detection;
use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A block as the strategy believes it is: its tag and its pose in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockEstimate {
    /// The block's tag.
    pub id: usize,
    /// Pose of its centre in the world.
    pub pose: Isometry3<f64>,
}

/// The world pose of a detected block.
///
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// use reach_stacking::strategy::perception::world_from_block;
/// let ee = Isometry3::translation(0.5, 0.0, 0.4);
/// let camera = Isometry3::translation(0.05, 0.0, -0.06);
/// let seen = Isometry3::translation(0.0, 0.0, 0.3);
/// let block = world_from_block(&ee, &camera, &seen);
/// assert!((block.translation.vector - Vector3::new(0.55, 0.0, 0.64)).norm() < 1e-12);
/// ```
pub fn world_from_block(
    world_from_ee: &Isometry3<f64>,
    ee_from_camera: &Isometry3<f64>,
    camera_from_block: &Isometry3<f64>,
) -> Isometry3<f64> {
    world_from_ee * ee_from_camera * camera_from_block
}

/// Every detection as a block in the world, the camera at `world_from_ee * ee_from_camera`.
pub fn estimates(
    world_from_ee: &Isometry3<f64>,
    ee_from_camera: &Isometry3<f64>,
    detections: &[Detection],
) -> Vec<BlockEstimate> {
    detections
        .iter()
        .map(|d| BlockEstimate {
            id: d.id,
            pose: world_from_block(world_from_ee, ee_from_camera, &d.camera_from_block),
        })
        .collect()
}

/// Index (0, 1 or 2) of the block axis nearest the world's vertical: the axis of the face
/// that points up, whichever face that is.
pub fn vertical_axis(rotation: &UnitQuaternion<f64>) -> usize {
    let m = rotation.to_rotation_matrix().into_inner();
    (0..3)
        .max_by(|&a, &b| m[(2, a)].abs().total_cmp(&m[(2, b)].abs()))
        .unwrap_or(2)
}

/// The yaw of the block's horizontal axes, in [0, pi/2): the cube's four side faces face
/// this yaw plus multiples of a quarter turn. For a block lying on any face, the axes used are
/// the two that are not (nearly) vertical.
///
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// use reach_stacking::strategy::perception::face_yaw;
/// // On its side: rolled a quarter turn about x, then turned 0.3 rad about z.
/// let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3)
///     * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
/// assert!((face_yaw(&r) - 0.3).abs() < 1e-12);
/// ```
pub fn face_yaw(rotation: &UnitQuaternion<f64>) -> f64 {
    let m = rotation.to_rotation_matrix().into_inner();
    let up = vertical_axis(rotation);
    let (a, b) = (m.column((up + 1) % 3), m.column((up + 2) % 3));
    // The flatter of the two side axes gives the cleaner yaw on a tilted block.
    let side = if a[2].abs() <= b[2].abs() { a } else { b };
    side[1].atan2(side[0]).rem_euclid(FRAC_PI_2)
}

/// The four tool yaws (see [`top_down`]) whose fingers close across two vertical faces of
/// a block with this rotation, each in (-pi, pi].
///
/// ```
/// use nalgebra::UnitQuaternion;
/// use reach_stacking::strategy::perception::grasp_yaws;
/// let yaws = grasp_yaws(&UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2));
/// assert!((yaws[0] - 0.2).abs() < 1e-12 && (yaws[2] - (0.2 - std::f64::consts::PI)).abs() < 1e-12);
/// ```
pub fn grasp_yaws(rotation: &UnitQuaternion<f64>) -> [f64; 4] {
    let yaw = face_yaw(rotation);
    [0.0, 1.0, 2.0, 3.0].map(|k| wrap_angle(yaw + k * FRAC_PI_2))
}

/// `angle` in (-pi, pi].
///
/// ```
/// let a = reach_stacking::strategy::perception::wrap_angle(3.0 * std::f64::consts::PI);
/// assert!((a - std::f64::consts::PI).abs() < 1e-12);
/// ```
pub fn wrap_angle(angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU);
    if a > PI { a - TAU } else { a }
}

/// The tool pointing straight down at `position`, its x axis at `yaw` about the world's z
/// (its y, the fingers' closing axis, a quarter turn behind). At yaw 0 this is the Panda's
/// neutral tool orientation, `diag(1, -1, -1)`.
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use reach_stacking::strategy::perception::top_down;
/// let pose = top_down(&Vector3::new(0.5, 0.0, 0.3), 0.0);
/// let m = pose.rotation.to_rotation_matrix().into_inner();
/// assert!((m - Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))).norm() < 1e-12);
/// ```
pub fn top_down(position: &Vector3<f64>, yaw: f64) -> Isometry3<f64> {
    let (s, c) = yaw.sin_cos();
    let m = Matrix3::new(c, s, 0.0, s, -c, 0.0, 0.0, 0.0, -1.0);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Isometry3::from_parts((*position).into(), rotation)
}

/// The yaw of a tool pose's x axis about the world's z (what [`top_down`] takes).
pub fn tool_yaw(pose: &Isometry3<f64>) -> f64 {
    let x = pose.rotation * Vector3::x();
    x.y.atan2(x.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    #[test]
    fn a_detection_converts_to_the_true_world_pose() {
        // A camera looking down from 0.4 m above a block, the block turned 0.5 rad.
        let world_from_ee = top_down(&Vector3::new(0.6, 1.1, 0.55), 0.3);
        let ee_from_camera = reach_collision::panda::sim_ee_from_camera();
        let block = Isometry3::from_parts(
            Translation3::new(0.58, 1.13, 0.2254),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
        );
        let camera_from_block = (world_from_ee * ee_from_camera).inverse() * block;
        assert!(
            camera_from_block.translation.z > 0.0,
            "in front of the camera"
        );
        let detection = Detection {
            id: 3,
            camera_from_block,
        };
        let [seen] = estimates(&world_from_ee, &ee_from_camera, &[detection])[..] else {
            panic!("one detection in, one estimate out");
        };
        assert_eq!(seen.id, 3);
        let error = seen.pose.inverse() * block;
        assert!(error.translation.vector.norm() < 1e-12 && error.rotation.angle() < 1e-12);
    }

    #[test]
    fn a_block_on_its_side_grasps_across_its_vertical_faces() {
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.1);
        for tip in [
            UnitQuaternion::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), PI),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
        ] {
            let r = turn * tip;
            let up = vertical_axis(&r);
            assert!((r * Vector3::ith(up, 1.0)).z.abs() > 0.999);
            for yaw in grasp_yaws(&r) {
                // The closing axis must be normal to two of the block's faces (parallel to a
                // horizontal block axis), never to the top face.
                let closing = top_down(&Vector3::zeros(), yaw).rotation * Vector3::y();
                let along = (0..3)
                    .filter(|&i| (r * Vector3::ith(i, 1.0)).dot(&closing).abs() > 1.0 - 1e-9)
                    .collect::<Vec<_>>();
                assert_eq!(along.len(), 1, "yaw {yaw} for {tip:?}");
                assert_ne!(along[0], up);
            }
        }
    }

    #[test]
    fn tool_yaw_inverts_top_down() {
        for yaw in [-3.0, -1.0, 0.0, 0.4, 2.9] {
            assert!((tool_yaw(&top_down(&Vector3::zeros(), yaw)) - yaw).abs() < 1e-12);
        }
    }
}
