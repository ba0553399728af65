//! Test helpers: a small damped-least-squares IK and Cartesian straight-line trajectories,
//! so the sim tests need only reach-kinematics.
#![allow(dead_code, unreachable_pub)]

use nalgebra::{Isometry3, Matrix6, SMatrix, UnitQuaternion, Vector3, Vector6};
use reach_kinematics::{Chain, ChainData};
use reach_stacking::trajectory::{Interpolation, WaypointTrajectory};

/// The tool pointing straight down, the hand's y (the grip axis) turned `yaw` from world -y.
pub fn down(position: Vector3<f64>, yaw: f64) -> Isometry3<f64> {
    let flip = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    Isometry3::from_parts(position.into(), turn * flip)
}

/// Joint positions putting the tool at `target` (world frame of `chain`), from `seed`.
pub fn ik(
    chain: &Chain,
    data: &mut ChainData,
    target: &Isometry3<f64>,
    seed: [f64; 7],
) -> [f64; 7] {
    let mut q = seed;
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    for _ in 0..200 {
        let tool = chain.forward_kinematics(&q, data).unwrap();
        let dp = target.translation.vector - tool.translation.vector;
        let dr = (target.rotation * tool.rotation.inverse()).scaled_axis();
        let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        if dp.norm() < 1e-10 && dr.norm() < 1e-10 {
            break;
        }
        chain.jacobian_into(&q, data, &mut j).unwrap();
        let jjt = j * j.transpose() + Matrix6::identity() * 1e-6;
        let dq = j.transpose() * jjt.try_inverse().unwrap() * e;
        for i in 0..7 {
            q[i] += dq[i];
        }
        chain.clamp_to_limits(&mut q);
    }
    let tool = chain.forward_kinematics(&q, data).unwrap();
    assert!(
        (tool.translation.vector - target.translation.vector).norm() < 1e-5,
        "IK did not reach {target}"
    );
    q
}

/// A straight line of the tool from `from` to `to` (rotation slerped), along a quintic time
/// law whose peak speed is `speed` (m/s), sampled every millisecond (the controller's
/// period, so the arm's finite differences see the smooth law) through IK from `seed`.
pub fn line(
    chain: &Chain,
    from: &Isometry3<f64>,
    to: &Isometry3<f64>,
    seed: [f64; 7],
    speed: f64,
) -> WaypointTrajectory {
    let mut data = chain.new_data();
    let length = (to.translation.vector - from.translation.vector)
        .norm()
        .max(0.02);
    let steps = (1.875 * length / speed / 0.001).ceil() as usize;
    let duration = steps as f64 * 0.001;
    let (mut times, mut points) = (Vec::new(), Vec::new());
    let mut q = seed;
    for k in 0..=steps {
        let tau = k as f64 / steps as f64;
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let pose = from.lerp_slerp(to, s);
        q = ik(chain, &mut data, &pose, q);
        times.push(tau * duration);
        points.push(q);
    }
    WaypointTrajectory::new(times, points, Interpolation::Linear).unwrap()
}
