//! Forward kinematics of the Franka Panda at the seed report's reference configuration:
//! the tool pose, the seed's joint positions, the Jacobian and the manipulability.
//!
//! `cargo run --release -p reach-kinematics --example panda_fk`

use reach_kinematics::{KinematicsError, robots};

fn main() -> Result<(), KinematicsError> {
    let chain = robots::panda();
    let mut data = chain.new_data();
    let q = robots::PANDA_SEED_CONFIGURATION;

    let tool = chain.forward_kinematics(&q, &mut data)?;
    println!("Franka Panda ({} joints), q = {q:.4?}", chain.dof());
    let t = tool.translation.vector;
    println!("tool position (m): ({:.4}, {:.4}, {:.4})", t.x, t.y, t.z);
    println!(
        "tool rotation:{:.4}",
        tool.rotation.to_rotation_matrix().matrix()
    );

    println!("joint positions (seed Eq. 3 and 4):");
    for (i, p) in chain.joint_centres(&q, &mut data)?.iter().enumerate() {
        let label = if i < chain.dof() {
            format!("joint {}", i + 1)
        } else {
            "tool".into()
        };
        println!("  {label:>8}: ({:.4}, {:.4}, {:.4})", p.x, p.y, p.z);
    }

    let jacobian = chain.jacobian(&q, &mut data)?;
    println!("geometric Jacobian at the tool:{jacobian:.4}");
    println!(
        "manipulability: {:.5}",
        chain.manipulability(&q, &mut data)?
    );

    let dh = robots::panda_dh();
    let from_dh = dh.forward_kinematics(&q, &mut dh.new_data())?;
    let gap = (from_dh.to_homogeneous() - tool.to_homogeneous())
        .abs()
        .max();
    println!("URDF chain vs the seed's DH table: largest entry difference {gap:.1e}");
    Ok(())
}
