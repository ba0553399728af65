//! The stacking match (under construction): for now, the Panda's forward kinematics.

fn main() -> anyhow::Result<()> {
    let chain = reach_kinematics::robots::panda();
    let tool = chain.forward_kinematics(
        &reach_kinematics::robots::PANDA_NEUTRAL,
        &mut chain.new_data(),
    )?;
    println!(
        "Panda tool at the neutral pose: {:.4?}",
        tool.translation.vector
    );
    Ok(())
}
