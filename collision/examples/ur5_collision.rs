//! Collision checking for a robot that is not built in: the UR5-class arm of
//! `kinematics/robots/ur5.urdf` with the primitive geometry of `ur5_collision.toml` next to
//! it, on a table with a box, under the exact parry backend and the sphere backend.
//!
//! `cargo run --release -p reach-collision --example ur5_collision`

use reach_collision::nalgebra::{Isometry3, IsometryMatrix3, Translation3, UnitQuaternion};
use reach_collision::{
    ParryChecker, ParryOptions, Primitive, RobotChecker, RobotGeometry, Scene, Shape,
    SphereChecker, SphereOptions,
};
use reach_kinematics::Chain;
use std::error::Error;
use std::f64::consts::FRAC_PI_2;

const ROBOTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../kinematics/robots");

/// Elbow up, the gripper pointing down, 0.28 m above the table.
const WORKING: [f64; 6] = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];

fn main() -> Result<(), Box<dyn Error>> {
    // The chain ends at the fingertips, 0.15 m beyond the flange frame `tool0`; the geometry
    // file hangs the gripper on `tool0`, which keeps its name in the chain.
    let chain = Chain::from_urdf_file(format!("{ROBOTS}/ur5.urdf"), "base_link", "tool0")?;
    let fingertips = flange_to_fingertips(chain.tool());
    let chain = chain.with_tool(fingertips)?;
    let geometry = RobotGeometry::from_path(format!("{ROBOTS}/ur5_collision.toml"))?;

    // A table whose top is the base's plane, and a 0.4 m tall box in front of the arm, to
    // its right.
    let mut scene = Scene::new();
    scene.add(
        "table",
        Primitive::at(Shape::cuboid([0.6, 0.8, 0.02])?, [0.3, 0.0, -0.02]),
    )?;
    scene.add(
        "box",
        Primitive::at(Shape::cuboid([0.06, 0.06, 0.2])?, [0.5, -0.15, 0.2]),
    )?;

    let mut exact = RobotChecker::<ParryChecker>::new(
        chain.clone(),
        geometry.clone(),
        scene.clone(),
        ParryOptions::default(),
    )?;
    let padding = 0.01;
    let options = SphereOptions {
        padding,
        ..Default::default()
    };
    let mut spheres = RobotChecker::<SphereChecker>::new(chain, geometry, scene, options)?;
    println!(
        "{} bodies, {} spheres in the sphere model ({padding} m padding)",
        exact.geometry().bodies().len(),
        spheres.backend().sphere_count()
    );

    let configurations = [
        ("working pose", WORKING),
        (
            "fingers in the box",
            [-0.5, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0],
        ),
        (
            "folded onto itself",
            [0.0, -FRAC_PI_2, 2.9, 0.0, -FRAC_PI_2, 0.0],
        ),
        (
            "down through the table",
            [0.0, 0.3, 0.0, 0.0, -FRAC_PI_2, 0.0],
        ),
    ];
    println!(
        "{:<24} {:>8} {:>10} {:>13}",
        "configuration", "parry", "spheres", "parry dist (m)"
    );
    for (name, q) in &configurations {
        let distance = exact.distance(q)?.unwrap_or(f64::NAN);
        let (a, b) = (exact.is_free(q), spheres.is_free(q));
        println!(
            "{name:<24} {:>8} {:>10} {distance:>13.4}",
            label(a),
            label(b)
        );
        // The sphere model is conservative: whatever parry finds in contact, it does too.
        assert!(a || !b, "{name}: the sphere model missed a contact");
    }

    let tool = exact
        .chain()
        .forward_kinematics(&WORKING, &mut exact.chain().new_data())?;
    let tip = tool.translation.vector;
    println!(
        "fingertips at the working pose: ({:.4}, {:.4}, {:.4}) m",
        tip.x, tip.y, tip.z
    );

    // A whole edge at once: turning the base half a turn swings the arm through the box.
    let mut turned = WORKING;
    turned[0] = -1.2;
    let states = 64;
    println!(
        "edge {:+.1} -> {:+.1} rad about the base, {states} states: spheres {}, parry {}",
        WORKING[0],
        turned[0],
        label(spheres.edge_is_free(&WORKING, &turned, states)),
        label(exact.edge_is_free(&WORKING, &turned, states)),
    );
    Ok(())
}

/// The chain's tool transform is `wrist_3_from_tool`: compose the URDF's `wrist_3_from_tool0`
/// with the gripper's 0.15 m along the flange axis.
fn flange_to_fingertips(wrist_3_from_tool0: &IsometryMatrix3<f64>) -> Isometry3<f64> {
    let rotation = UnitQuaternion::from_rotation_matrix(&wrist_3_from_tool0.rotation);
    Isometry3::from_parts(wrist_3_from_tool0.translation, rotation)
        * Translation3::new(0.0, 0.0, 0.15)
}

fn label(free: bool) -> &'static str {
    if free { "free" } else { "collides" }
}
