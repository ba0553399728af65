use crate::builder::JointSpec;
use crate::joint::{JointKind, JointLimits};
use crate::{Chain, ChainBuilder, KinematicsError};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use std::collections::HashMap;
use std::path::Path;

impl Chain {
    /// The serial chain from `base_link` to `tip_link` of a URDF robot.
    ///
    /// The chain is extracted from the kinematic tree; fixed joints fold into neighbouring
    /// transforms (those after the last moving joint into the tool transform, so the tool frame
    /// is `tip_link`); links on other branches are ignored, as are visuals, collisions,
    /// inertials, transmissions and `<gazebo>` / `<ros2_control>` tags. Mimic, floating and
    /// planar joints between the two links are errors naming the joint.
    ///
    /// ```
    /// use reach_kinematics::Chain;
    /// let xml = r#"<robot name="arm">
    ///   <link name="base"/><link name="l1"/><link name="tcp"/>
    ///   <joint name="j1" type="revolute">
    ///     <parent link="base"/><child link="l1"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    ///     <limit lower="-1" upper="1" effort="10" velocity="2"/>
    ///   </joint>
    ///   <joint name="tcp_joint" type="fixed">
    ///     <parent link="l1"/><child link="tcp"/><origin xyz="0.3 0 0"/>
    ///   </joint>
    /// </robot>"#;
    /// let chain = Chain::from_urdf_str(xml, "base", "tcp")?;
    /// assert_eq!(chain.dof(), 1);
    /// let tool = chain.forward_kinematics(&[std::f64::consts::FRAC_PI_2], &mut chain.new_data())?;
    /// assert!((tool.translation.vector - nalgebra::Vector3::new(0.0, 0.3, 0.5)).norm() < 1e-12);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn from_urdf_str(
        xml: &str,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Chain, KinematicsError> {
        let robot = urdf_rs::read_from_string(xml).map_err(|e| KinematicsError::Urdf {
            message: e.to_string(),
        })?;
        chain_from_robot(&robot, base_link, tip_link)
    }

    /// [`Chain::from_urdf_str`] on a file.
    ///
    /// ```
    /// use reach_kinematics::{Chain, KinematicsError};
    /// let missing = Chain::from_urdf_file("/no/such/robot.urdf", "base", "tool");
    /// assert!(matches!(missing, Err(KinematicsError::Io { .. })));
    /// ```
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Chain, KinematicsError> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|source| KinematicsError::Io {
            path: path.to_owned(),
            source,
        })?;
        Chain::from_urdf_str(&xml, base_link, tip_link)
    }
}

fn chain_from_robot(
    robot: &urdf_rs::Robot,
    base_link: &str,
    tip_link: &str,
) -> Result<Chain, KinematicsError> {
    let declared = |name: &str| robot.links.iter().any(|l| l.name == name);
    for name in [base_link, tip_link] {
        if !declared(name) {
            return Err(KinematicsError::UnknownLink {
                name: name.to_owned(),
            });
        }
    }
    let path = joint_path(robot, base_link, tip_link)?;
    // Other tools (the `k` crate among them) silently drop a joint whose link is missing.
    for joint in &path {
        for link in [&joint.parent.link, &joint.child.link] {
            if !declared(link) {
                return Err(KinematicsError::UndeclaredLink {
                    joint: joint.name.clone(),
                    link: link.clone(),
                });
            }
        }
    }
    let mut builder = ChainBuilder::new().name(&robot.name).base_link(base_link);
    for joint in path {
        builder = builder.joint(joint_spec(joint)?);
    }
    builder.build()
}

/// The joints from `base` down to `tip`, in that order.
fn joint_path<'a>(
    robot: &'a urdf_rs::Robot,
    base: &str,
    tip: &str,
) -> Result<Vec<&'a urdf_rs::Joint>, KinematicsError> {
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for joint in &robot.joints {
        if let Some(first) = parent_joint.insert(&joint.child.link, joint) {
            return Err(KinematicsError::NotATree {
                link: joint.child.link.clone(),
                first: first.name.clone(),
                second: joint.name.clone(),
            });
        }
    }
    let mut path = Vec::new();
    let mut link = tip;
    while link != base {
        let Some(joint) = parent_joint.get(link) else {
            return Err(KinematicsError::TipNotBelowBase {
                base: base.to_owned(),
                tip: tip.to_owned(),
            });
        };
        // A cycle would make the walk endless; a tree has at most as many steps as joints.
        if path.len() > robot.joints.len() {
            return Err(KinematicsError::Urdf {
                message: format!("the joints above link `{tip}` form a cycle"),
            });
        }
        path.push(*joint);
        link = &joint.parent.link;
    }
    path.reverse();
    Ok(path)
}

fn joint_spec(joint: &urdf_rs::Joint) -> Result<JointSpec, KinematicsError> {
    let kind = match joint.joint_type {
        urdf_rs::JointType::Revolute => Some(JointKind::Revolute),
        urdf_rs::JointType::Continuous => Some(JointKind::Continuous),
        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
        urdf_rs::JointType::Fixed => None,
        ref other => {
            return Err(KinematicsError::UnsupportedJoint {
                joint: joint.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            });
        }
    };
    if let (Some(mimic), Some(_)) = (&joint.mimic, kind) {
        return Err(KinematicsError::MimicJoint {
            joint: joint.name.clone(),
            mimicked: mimic.joint.clone(),
        });
    }
    let [x, y, z] = joint.origin.xyz.0;
    let [roll, pitch, yaw] = joint.origin.rpy.0;
    let origin = IsometryMatrix3::from_parts(
        Translation3::new(x, y, z),
        Rotation3::from_euler_angles(roll, pitch, yaw),
    );
    let axis = Vector3::from(joint.axis.xyz.0);
    let spec =
        JointSpec::from_matrix(&joint.name, kind, origin, axis).with_child_link(&joint.child.link);
    // Continuous joints keep the velocity and acceleration limits; building drops the bounds.
    Ok(match kind {
        Some(_) => spec.with_limits(limits(&joint.limit)),
        None => spec,
    })
}

fn limits(limit: &urdf_rs::JointLimit) -> JointLimits {
    // URDF writes "no limit" as 0 (velocity, before 1.2) or infinity (1.2 and later).
    let positive = |v: f64| (v > 0.0 && v.is_finite()).then_some(v);
    JointLimits {
        lower: limit.lower,
        upper: limit.upper,
        velocity: positive(limit.velocity),
        acceleration: positive(limit.acceleration),
    }
}
