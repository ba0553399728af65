//! The simulated Panda's collision shapes: reach-collision's Panda geometry
//! ([`reach_collision::panda::geometry`]), the same model the strategy plans with, with one
//! change made on purpose.
//!
//! The arm links are the capsules of Franka's self-collision model, the wrist camera the
//! 0.09 x 0.025 x 0.025 m box at `ee_from_camera`. The hand differs: Franka's capsule reaches
//! 0.08 m down the hand, which in a physics world would press into a block held at the
//! fingertips, so the simulated hand is a box that ends where the fingers begin (0.0584 m).
//! The planner keeps the longer capsule, so it is the more careful of the two. The fingers
//! are separate dynamic bodies (see the gripper), so reach-collision's finger boxes are left
//! out here.

use crate::sim::{SimError, convert};
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::prelude::ColliderBuilder;
use reach_collision::panda::{self, PandaGeometryOptions};
use reach_collision::{Primitive, Shape};
use reach_kinematics::robots::PANDA_FINGER_TRAVEL;
use std::f64::consts::FRAC_PI_2;

/// The links the simulated arm has a body for, base to hand (static names, as contacts
/// report them).
const LINKS: [&str; 9] = [
    "panda_link0",
    "panda_link1",
    "panda_link2",
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_hand",
];

/// reach-collision's bodies the simulator replaces with its own.
const REPLACED: [&str; 3] = ["panda_hand", "panda_leftfinger", "panda_rightfinger"];

/// The shapes of one URDF link.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LinkShapes {
    /// The link's name in the Panda chain.
    pub(crate) link: &'static str,
    /// Its pieces, in the link frame.
    pub(crate) shapes: Vec<Primitive>,
}

/// Half extents of the hand's box (x across the fingers' width, y along the grip, z down
/// the hand to where the fingers start).
const HAND_HALF_EXTENTS: [f64; 3] = [0.03, 0.1, 0.028];

/// The Panda's links from `panda_link0` to `panda_hand`, with the camera at
/// `ee_from_camera` in the tool frame.
///
/// # Errors
/// [`SimError::Internal`] if reach-collision rejects the camera pose (a scene that
/// validated has a rigid one).
pub(crate) fn panda_link_shapes(
    ee_from_camera: &Isometry3<f64>,
) -> Result<Vec<LinkShapes>, SimError> {
    let options = PandaGeometryOptions {
        finger_width: 2.0 * PANDA_FINGER_TRAVEL,
        ee_from_camera: Some(*ee_from_camera),
    };
    let geometry = panda::geometry(&options)
        .map_err(|_| SimError::Internal("reach-collision rejected the Panda geometry"))?;
    let mut links: Vec<LinkShapes> = LINKS
        .iter()
        .map(|&link| LinkShapes {
            link,
            shapes: Vec::new(),
        })
        .collect();
    for body in geometry.bodies() {
        if REPLACED.contains(&body.name.as_str()) {
            continue;
        }
        let slot = links
            .iter_mut()
            .find(|l| l.link == body.link)
            .ok_or(SimError::Internal("a Panda body on an unknown link"))?;
        slot.shapes.extend(body.primitives.iter().cloned());
    }
    let hand = links.last_mut().ok_or(SimError::Internal("no hand link"))?;
    hand.shapes.insert(0, hand_box()?);
    Ok(links)
}

fn hand_box() -> Result<Primitive, SimError> {
    let shape = Shape::cuboid(HAND_HALF_EXTENTS).map_err(|_| SimError::Internal("bad hand box"))?;
    Ok(Primitive::at(shape, [0.0, 0.0, HAND_HALF_EXTENTS[2]]))
}

/// A rapier collider builder for a primitive, in its link's frame. Capsules and cylinders
/// lie along the primitive's z (rapier's cylinder lies along its y, so it is turned).
pub(crate) fn collider(primitive: &Primitive) -> Result<ColliderBuilder, SimError> {
    let builder = match &primitive.shape {
        Shape::Sphere { radius } => ColliderBuilder::ball(*radius),
        Shape::Cuboid { half_extents: h } => ColliderBuilder::cuboid(h.x, h.y, h.z),
        Shape::Capsule {
            radius,
            half_length,
        } => ColliderBuilder::capsule_z(*half_length, *radius),
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            let along_z = Isometry3::rotation(Vector3::new(FRAC_PI_2, 0.0, 0.0));
            let pose = primitive.pose * along_z;
            return Ok(
                ColliderBuilder::cylinder(*half_length, *radius).position(convert::pose(&pose))
            );
        }
        Shape::ConvexHull { points } => {
            let points: Vec<_> = points.iter().map(convert::point).collect();
            ColliderBuilder::convex_hull(&points).ok_or(SimError::Internal("a flat convex hull"))?
        }
        _ => return Err(SimError::Internal("a shape the simulator cannot build")),
    };
    Ok(builder.position(convert::pose(&primitive.pose)))
}

/// A finger pad: a box centred on the finger body's origin along the hand's x and z, whose
/// inner face lies on the origin, extending away from the grip (`side` +1 for the left
/// finger, -1 for the right).
pub(crate) fn finger_pad(size: [f64; 3], side: f64) -> Result<Primitive, SimError> {
    let half = size.map(|s| 0.5 * s);
    let shape = Shape::cuboid(half).map_err(|_| SimError::Internal("bad finger pad"))?;
    Ok(Primitive::at(shape, [0.0, side * half[1], 0.0]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_link_has_shapes_and_the_hand_ends_where_the_fingers_begin() {
        let links = panda_link_shapes(&panda::sim_ee_from_camera()).unwrap();
        assert_eq!(links.len(), 9);
        assert!(links.iter().all(|l| !l.shapes.is_empty()));
        let hand = &links[8];
        assert_eq!(hand.shapes.len(), 2, "the box and the camera");
        let (lo, hi) = hand.shapes[0].shape.local_aabb();
        let bottom = hand.shapes[0].pose.translation.z + hi.z;
        assert!(lo.z < 0.0 && (bottom - 0.056).abs() < 1e-12);
        assert!(bottom < panda::FINGER_BASE);
    }
}
