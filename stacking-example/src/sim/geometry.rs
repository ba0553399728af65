//! The simulated Panda's collision shapes, all in this one place so they can be swapped for
//! reach-collision's Panda geometry later.
//!
//! The arm links are the capsules of Franka's self-collision model (the same numbers as
//! `reach_collision::panda`), in each URDF link frame. The hand differs on purpose: Franka's
//! capsule reaches 0.08 m down the hand, which in a physics world would press into a block
//! held at the fingertips, so the hand here is a box that ends where the fingers begin
//! (0.0584 m). The wrist camera is a 0.09 x 0.025 x 0.025 m box at `ee_from_camera`.

use crate::sim::convert;
use nalgebra::{Isometry3, Point3};
use rapier3d_f64::prelude::ColliderBuilder;

/// One convex piece of a link.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Primitive {
    /// A capsule around the segment `a`-`b`.
    Capsule {
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
    },
    /// A box at `pose` with the given half extents.
    Cuboid {
        pose: Isometry3<f64>,
        half_extents: [f64; 3],
    },
}

impl Primitive {
    fn capsule(a: [f64; 3], b: [f64; 3], radius: f64) -> Self {
        Primitive::Capsule {
            a: Point3::from(a),
            b: Point3::from(b),
            radius,
        }
    }

    /// A rapier collider builder for the primitive, in its link's frame.
    pub(crate) fn collider(&self) -> ColliderBuilder {
        match self {
            Primitive::Capsule { a, b, radius } => ColliderBuilder::capsule_from_endpoints(
                convert::point(a),
                convert::point(b),
                *radius,
            ),
            Primitive::Cuboid {
                pose,
                half_extents: [x, y, z],
            } => ColliderBuilder::cuboid(*x, *y, *z).position(convert::pose(pose)),
        }
    }
}

/// The shapes of one URDF link.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LinkShapes {
    /// The link's name in the Panda chain.
    pub(crate) link: &'static str,
    /// Its pieces, in the link frame.
    pub(crate) shapes: Vec<Primitive>,
}

/// Half extents of the wrist camera's box in the camera frame.
const CAMERA_HALF_EXTENTS: [f64; 3] = [0.045, 0.0125, 0.0125];

/// Half extents of the hand's box (x across the fingers' width, y along the grip, z down
/// the hand to where the fingers start).
const HAND_HALF_EXTENTS: [f64; 3] = [0.03, 0.1, 0.028];

/// The Panda's links from `panda_link0` to `panda_hand`, with the camera at
/// `hand_from_camera` on the hand. The fingers are separate bodies (see the gripper).
pub(crate) fn panda_link_shapes(hand_from_camera: &Isometry3<f64>) -> Vec<LinkShapes> {
    let c = Primitive::capsule;
    let link = |link, shapes| LinkShapes { link, shapes };
    vec![
        link(
            "panda_link0",
            vec![
                c([-0.09, 0.0, 0.06], [-0.06, 0.0, 0.06], 0.06),
                c([0.0, 0.0, 0.06], [0.0, 0.0, 0.12], 0.06),
            ],
        ),
        link(
            "panda_link1",
            vec![c([0.0, 0.0, -0.19], [0.0, 0.0, -0.05], 0.06)],
        ),
        link(
            "panda_link2",
            vec![c([0.0, 0.0, -0.06], [0.0, 0.0, 0.06], 0.06)],
        ),
        link(
            "panda_link3",
            vec![c([0.0, 0.0, -0.22], [0.0, 0.0, -0.07], 0.06)],
        ),
        link(
            "panda_link4",
            vec![c([0.0, 0.0, -0.06], [0.0, 0.0, 0.06], 0.06)],
        ),
        link(
            "panda_link5",
            vec![
                c([0.0, 0.0, -0.31], [0.0, 0.0, -0.21], 0.06),
                c([0.0, 0.08, -0.20], [0.0, 0.08, -0.06], 0.025),
            ],
        ),
        link(
            "panda_link6",
            vec![c([0.0, 0.0, -0.07], [0.0, 0.0, 0.01], 0.05)],
        ),
        link(
            "panda_link7",
            vec![c([0.0, 0.0, -0.06], [0.0, 0.0, 0.08], 0.04)],
        ),
        link("panda_hand", vec![hand_box(), camera_box(hand_from_camera)]),
    ]
}

fn hand_box() -> Primitive {
    Primitive::Cuboid {
        pose: Isometry3::translation(0.0, 0.0, HAND_HALF_EXTENTS[2]),
        half_extents: HAND_HALF_EXTENTS,
    }
}

fn camera_box(hand_from_camera: &Isometry3<f64>) -> Primitive {
    Primitive::Cuboid {
        pose: *hand_from_camera,
        half_extents: CAMERA_HALF_EXTENTS,
    }
}

/// A finger pad: a box centred on the finger body's origin along the hand's x and z, whose
/// inner face lies on the origin, extending away from the grip (`side` +1 for the left
/// finger, -1 for the right).
pub(crate) fn finger_pad(size: [f64; 3], side: f64) -> Primitive {
    let half = size.map(|s| 0.5 * s);
    Primitive::Cuboid {
        pose: Isometry3::translation(0.0, side * half[1], 0.0),
        half_extents: half,
    }
}
