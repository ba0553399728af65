use crate::builder::JointSpec;
use crate::chain::Link;
use crate::extra::{ExtraFrame, ExtraJoint, JointSource};
use crate::joint::{JointKind, JointLimits, unit_axis};
use crate::{Chain, ChainBuilder, KinematicsError};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use std::collections::{HashMap, HashSet, VecDeque};
use std::path::Path;

impl Chain {
    /// The serial chain from `base_link` to `tip_link` of a URDF robot.
    ///
    /// The chain's joints are the moving joints on the path between the two links; fixed
    /// joints on it fold into neighbouring transforms (those after the last moving joint into
    /// the tool transform, so the tool frame is `tip_link`). Visuals, collisions, inertials,
    /// transmissions and `<gazebo>` / `<ros2_control>` tags are ignored.
    ///
    /// Links off the path are kept in [`Chain::links`]:
    /// - links fixed (through any number of fixed joints) to a path link, or fixed above the
    ///   base (a `world` link), ride on that link's frame;
    /// - links moved by revolute, continuous or prismatic joints off the path get frames of
    ///   their own, after the chain frames ([`Chain::extra_frames`]). Such a joint that mimics
    ///   a chain joint follows `q`; one that mimics nothing is an extra joint
    ///   ([`Chain::extra_joints`], set with [`Chain::set_extra_position`]); a mimic of a mimic
    ///   composes the multipliers and offsets;
    /// - links below floating, planar or spherical joints off the path are left out.
    ///
    /// Checks made on the way, each a typed error: the root element is `<robot>`
    /// ([`KinematicsError::NotARobot`]); no xacro elements or `${...}` substitutions
    /// ([`KinematicsError::Xacro`]); revolute and prismatic joints that are used have a
    /// `<limit>` ([`KinematicsError::MissingLimits`]); axes are non-zero and finite (other
    /// lengths are normalised); no mimic, floating or planar joint on the path
    /// ([`KinematicsError::MimicJoint`], [`KinematicsError::UnsupportedJoint`]); mimics off
    /// the path name a moving joint ([`KinematicsError::InvalidMimic`]).
    ///
    /// ```
    /// use reach_kinematics::Chain;
    /// let xml = r#"<robot name="arm">
    ///   <link name="base"/><link name="l1"/><link name="tcp"/><link name="camera"/>
    ///   <joint name="j1" type="revolute">
    ///     <parent link="base"/><child link="l1"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    ///     <limit lower="-1" upper="1" effort="10" velocity="2"/>
    ///   </joint>
    ///   <joint name="tcp_joint" type="fixed">
    ///     <parent link="l1"/><child link="tcp"/><origin xyz="0.3 0 0"/>
    ///   </joint>
    ///   <joint name="camera_joint" type="fixed">
    ///     <parent link="l1"/><child link="camera"/><origin xyz="0 0.1 0"/>
    ///   </joint>
    /// </robot>"#;
    /// let chain = Chain::from_urdf_str(xml, "base", "tcp")?;
    /// assert_eq!(chain.dof(), 1);
    /// let mut data = chain.new_data();
    /// let tool = chain.forward_kinematics(&[std::f64::consts::FRAC_PI_2], &mut data)?;
    /// assert!((tool.translation.vector - nalgebra::Vector3::new(0.0, 0.3, 0.5)).norm() < 1e-12);
    /// // The camera is off the path, fixed to l1: it turns with joint 1.
    /// let camera = chain.link_pose(chain.link("camera").unwrap(), &data)?;
    /// assert!((camera.translation.vector - nalgebra::Vector3::new(-0.1, 0.0, 0.5)).norm() < 1e-12);
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn from_urdf_str(
        xml: &str,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Chain, KinematicsError> {
        load(xml, "the URDF text", base_link, tip_link)
    }

    /// [`Chain::from_urdf_str`] on a file. A `.xacro` file is refused before it is read.
    ///
    /// ```
    /// use reach_kinematics::{Chain, KinematicsError};
    /// let missing = Chain::from_urdf_file("/no/such/robot.urdf", "base", "tool");
    /// assert!(matches!(missing, Err(KinematicsError::Io { ref path, .. }) if path.ends_with("robot.urdf")));
    /// let xacro = Chain::from_urdf_file("/no/such/robot.urdf.xacro", "base", "tool");
    /// assert!(matches!(xacro, Err(KinematicsError::Xacro { .. })));
    /// ```
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Chain, KinematicsError> {
        let path = path.as_ref();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("xacro"))
        {
            return Err(KinematicsError::Xacro {
                what: path.display().to_string(),
            });
        }
        let xml = std::fs::read_to_string(path).map_err(|source| KinematicsError::Io {
            path: path.to_owned(),
            source,
        })?;
        load(&xml, &path.display().to_string(), base_link, tip_link)
    }
}

fn load(xml: &str, what: &str, base: &str, tip: &str) -> Result<Chain, KinematicsError> {
    let facts = XmlFacts::read(xml, what)?;
    let robot = urdf_rs::read_from_string(xml).map_err(|e| KinematicsError::Urdf {
        message: e.to_string(),
    })?;
    chain_from_robot(&robot, &facts, base, tip)
}

/// What urdf-rs does not tell: it reads any root element as a robot, and a joint without
/// `<limit>` as limits `[0, 0]`.
struct XmlFacts {
    joints_without_limit: HashSet<String>,
}

impl XmlFacts {
    fn read(xml: &str, what: &str) -> Result<Self, KinematicsError> {
        if looks_like_xacro(xml) {
            return Err(KinematicsError::Xacro {
                what: what.to_owned(),
            });
        }
        let root: xml::Element = xml.parse().map_err(|e| KinematicsError::Urdf {
            message: format!("{e}"),
        })?;
        if root.name != "robot" {
            return Err(KinematicsError::NotARobot { root: root.name });
        }
        let joints_without_limit = root
            .children
            .iter()
            .filter_map(|c| match c {
                xml::Xml::ElementNode(e) if e.name == "joint" => Some(e),
                _ => None,
            })
            .filter(|e| !e.children.iter().any(|c| is_element(c, "limit")))
            .filter_map(|e| e.get_attribute("name", None).map(str::to_owned))
            .collect();
        Ok(XmlFacts {
            joints_without_limit,
        })
    }

    fn check_limits(&self, joint: &urdf_rs::Joint) -> Result<(), KinematicsError> {
        if self.joints_without_limit.contains(&joint.name) {
            return Err(KinematicsError::MissingLimits {
                joint: joint.name.clone(),
                kind: format!("{:?}", joint.joint_type).to_lowercase(),
            });
        }
        Ok(())
    }
}

fn is_element(node: &xml::Xml, name: &str) -> bool {
    matches!(node, xml::Xml::ElementNode(e) if e.name == name)
}

/// Xacro elements (`<xacro:macro>`, `<xacro:include>`, ...) or `${...}` substitutions outside
/// comments. A bare `xmlns:xacro` declaration is not enough: xacro's own output keeps it.
fn looks_like_xacro(xml: &str) -> bool {
    let mut rest = xml;
    while !rest.is_empty() {
        let (text, after) = match rest.find("<!--") {
            Some(start) => {
                let end = rest[start..]
                    .find("-->")
                    .map_or(rest.len(), |e| start + e + 3);
                (&rest[..start], &rest[end..])
            }
            None => (rest, ""),
        };
        if text.contains("<xacro:") || text.contains("${") {
            return true;
        }
        rest = after;
    }
    false
}

fn chain_from_robot(
    robot: &urdf_rs::Robot,
    facts: &XmlFacts,
    base_link: &str,
    tip_link: &str,
) -> Result<Chain, KinematicsError> {
    let tree = Tree::new(robot)?;
    for name in [base_link, tip_link] {
        if !tree.declared(name) {
            return Err(KinematicsError::UnknownLink {
                name: name.to_owned(),
            });
        }
    }
    let path = tree.path(base_link, tip_link)?;
    // Other tools (the `k` crate among them) silently drop a joint whose link is missing.
    for joint in &path {
        tree.check_declared(joint)?;
    }
    let mut builder = ChainBuilder::new().name(&robot.name).base_link(base_link);
    for joint in &path {
        builder = builder.joint(joint_spec(joint, facts)?);
    }
    let mut chain = builder.build()?;
    OffPath::new(&tree, facts, &path, chain.dof()).attach(&mut chain, base_link)?;
    Ok(chain)
}

/// The kinematic tree of a URDF robot, indexed by link and joint name.
struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    links: HashSet<&'a str>,
    joints: HashMap<&'a str, &'a urdf_rs::Joint>,
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    child_joints: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, KinematicsError> {
        let mut tree = Tree {
            robot,
            links: robot.links.iter().map(|l| l.name.as_str()).collect(),
            joints: HashMap::new(),
            parent_joint: HashMap::new(),
            child_joints: HashMap::new(),
        };
        for joint in &robot.joints {
            tree.joints.insert(&joint.name, joint);
            tree.child_joints
                .entry(&joint.parent.link)
                .or_default()
                .push(joint);
            if let Some(first) = tree.parent_joint.insert(&joint.child.link, joint) {
                return Err(KinematicsError::NotATree {
                    link: joint.child.link.clone(),
                    first: first.name.clone(),
                    second: joint.name.clone(),
                });
            }
        }
        Ok(tree)
    }

    fn declared(&self, link: &str) -> bool {
        self.links.contains(link)
    }

    fn check_declared(&self, joint: &urdf_rs::Joint) -> Result<(), KinematicsError> {
        for link in [&joint.parent.link, &joint.child.link] {
            if !self.declared(link) {
                return Err(KinematicsError::UndeclaredLink {
                    joint: joint.name.clone(),
                    link: link.clone(),
                });
            }
        }
        Ok(())
    }

    /// The joints from `base` down to `tip`, in that order.
    fn path(&self, base: &str, tip: &str) -> Result<Vec<&'a urdf_rs::Joint>, KinematicsError> {
        let mut path = Vec::new();
        let mut link = tip;
        while link != base {
            let Some(joint) = self.parent_joint.get(link) else {
                return Err(KinematicsError::TipNotBelowBase {
                    base: base.to_owned(),
                    tip: tip.to_owned(),
                });
            };
            // A cycle would make the walk endless; a tree has at most as many steps as joints.
            if path.len() > self.robot.joints.len() {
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
}

/// The links and joints off the base-to-tip path, gathered outwards from the path.
struct OffPath<'t, 'a> {
    tree: &'t Tree<'a>,
    facts: &'t XmlFacts,
    on_path: HashSet<&'a str>,
    chain_index: HashMap<&'a str, usize>,
    dof: usize,
    visited: HashSet<&'a str>,
    queue: VecDeque<(&'a str, usize, IsometryMatrix3<f64>)>,
    links: Vec<Link>,
    extra_joints: Vec<ExtraJoint>,
    extra_frames: Vec<ExtraFrame>,
}

impl<'t, 'a> OffPath<'t, 'a> {
    fn new(
        tree: &'t Tree<'a>,
        facts: &'t XmlFacts,
        path: &[&'a urdf_rs::Joint],
        dof: usize,
    ) -> Self {
        let moving = path.iter().filter(|j| moving_kind(j).is_some());
        OffPath {
            tree,
            facts,
            on_path: path.iter().map(|j| j.name.as_str()).collect(),
            chain_index: moving
                .enumerate()
                .map(|(i, j)| (j.name.as_str(), i))
                .collect(),
            dof,
            visited: HashSet::new(),
            queue: VecDeque::new(),
            links: Vec::new(),
            extra_joints: Vec::new(),
            extra_frames: Vec::new(),
        }
    }

    /// Adds the off-path links, extra joints and extra frames to `chain`.
    fn attach(mut self, chain: &mut Chain, base: &str) -> Result<(), KinematicsError> {
        for link in &chain.links {
            if let Some(&name) = self.tree.links.get(link.name.as_str()) {
                self.visited.insert(name);
                self.queue
                    .push_back((name, link.frame, link.frame_from_link));
            }
        }
        if let Some(&base) = self.tree.links.get(base) {
            self.above_base(base);
        }
        while let Some((link, frame, frame_from_link)) = self.queue.pop_front() {
            self.below(link, frame, frame_from_link)?;
        }
        chain.links.append(&mut self.links);
        // Stable: within a frame, the path's links keep their chain order ahead of the others.
        chain.links.sort_by_key(|l| l.frame);
        chain.extra_joints = self.extra_joints;
        chain.extra_frames = self.extra_frames;
        Ok(())
    }

    /// Links above the base through fixed joints (a `world` link) ride on frame 0.
    fn above_base(&mut self, base: &'a str) {
        let (mut link, mut frame_from_link) = (base, IsometryMatrix3::identity());
        while let Some(joint) = self.tree.parent_joint.get(link) {
            let parent = joint.parent.link.as_str();
            if !is_fixed(joint) || !self.tree.declared(parent) || !self.visited.insert(parent) {
                break;
            }
            // base_from_parent = (parent_from_base)^-1, and parent_from_base is the origin.
            frame_from_link *= origin(joint).inverse();
            self.add_link(parent, 0, frame_from_link);
            link = parent;
        }
    }

    fn add_link(&mut self, name: &'a str, frame: usize, frame_from_link: IsometryMatrix3<f64>) {
        self.links.push(Link {
            name: name.to_owned(),
            frame,
            frame_from_link,
        });
        self.queue.push_back((name, frame, frame_from_link));
    }

    fn below(
        &mut self,
        link: &'a str,
        frame: usize,
        frame_from_link: IsometryMatrix3<f64>,
    ) -> Result<(), KinematicsError> {
        let Some(joints) = self.tree.child_joints.get(link) else {
            return Ok(());
        };
        for &joint in joints {
            let child = joint.child.link.as_str();
            if self.on_path.contains(joint.name.as_str()) || self.visited.contains(child) {
                continue;
            }
            // Floating, planar and spherical joints off the path carry no links here.
            if moving_kind(joint).is_none() && !is_fixed(joint) {
                continue;
            }
            self.tree.check_declared(joint)?;
            self.visited.insert(child);
            let joint_origin = frame_from_link * origin(joint);
            check_origin(joint, &joint_origin)?;
            match moving_kind(joint) {
                None => self.add_link(child, frame, joint_origin),
                Some(kind) => {
                    let index = self.add_frame(joint, kind, frame, joint_origin)?;
                    self.add_link(child, index, IsometryMatrix3::identity());
                }
            }
        }
        Ok(())
    }

    /// Adds the extra frame that `joint` moves; returns its index among the data's frames.
    fn add_frame(
        &mut self,
        joint: &'a urdf_rs::Joint,
        kind: JointKind,
        parent: usize,
        origin: IsometryMatrix3<f64>,
    ) -> Result<usize, KinematicsError> {
        let axis = unit_axis(&joint.name, Vector3::from(joint.axis.xyz.0))?;
        let (source, multiplier, offset) = self.driver(joint)?;
        self.extra_frames.push(ExtraFrame {
            joint: joint.name.clone(),
            kind,
            parent,
            origin,
            axis,
            source,
            multiplier,
            offset,
        });
        Ok(self.dof + self.extra_frames.len())
    }

    /// What moves `joint`: follows its `<mimic>` chain to a chain joint or an extra joint,
    /// composing `value = multiplier * source + offset` on the way.
    fn driver(
        &mut self,
        joint: &'a urdf_rs::Joint,
    ) -> Result<(JointSource, f64, f64), KinematicsError> {
        let (mut multiplier, mut offset, mut current) = (1.0, 0.0, joint);
        for _ in 0..=self.tree.robot.joints.len() {
            let Some(mimic) = &current.mimic else {
                return Ok((self.extra_source(current)?, multiplier, offset));
            };
            let bad = |reason: &str| KinematicsError::InvalidMimic {
                joint: current.name.clone(),
                mimicked: mimic.joint.clone(),
                reason: reason.to_owned(),
            };
            let (m, o) = (mimic.multiplier.unwrap_or(1.0), mimic.offset.unwrap_or(0.0));
            if !m.is_finite() || !o.is_finite() {
                return Err(bad("its multiplier or offset is not finite"));
            }
            // value(joint) = multiplier * (m * value(target) + o) + offset
            offset += multiplier * o;
            multiplier *= m;
            let target = self
                .tree
                .joints
                .get(mimic.joint.as_str())
                .ok_or_else(|| bad("the robot has no joint of that name"))?;
            if moving_kind(target).is_none() {
                return Err(bad("that joint is not revolute, continuous or prismatic"));
            }
            if let Some(&i) = self.chain_index.get(target.name.as_str()) {
                return Ok((JointSource::Chain(i), multiplier, offset));
            }
            current = target;
        }
        Err(KinematicsError::InvalidMimic {
            joint: joint.name.clone(),
            mimicked: joint
                .mimic
                .as_ref()
                .map_or(String::new(), |m| m.joint.clone()),
            reason: "the mimic joints form a cycle".into(),
        })
    }

    /// The extra joint for an off-path moving joint that mimics nothing, added on first use.
    fn extra_source(&mut self, joint: &urdf_rs::Joint) -> Result<JointSource, KinematicsError> {
        if let Some(i) = self.extra_joints.iter().position(|e| e.name == joint.name) {
            return Ok(JointSource::Extra(i));
        }
        let kind = moving_kind(joint).expect("the caller checked that the joint moves");
        let limits = match kind {
            JointKind::Continuous => JointLimits {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                ..limits(&joint.limit)
            },
            _ => {
                self.facts.check_limits(joint)?;
                limits(&joint.limit)
            }
        };
        limits.validate(&joint.name)?;
        self.extra_joints.push(ExtraJoint {
            name: joint.name.clone(),
            kind,
            limits,
            default: 0.0_f64.clamp(limits.lower, limits.upper),
        });
        Ok(JointSource::Extra(self.extra_joints.len() - 1))
    }
}

fn moving_kind(joint: &urdf_rs::Joint) -> Option<JointKind> {
    match joint.joint_type {
        urdf_rs::JointType::Revolute => Some(JointKind::Revolute),
        urdf_rs::JointType::Continuous => Some(JointKind::Continuous),
        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
        _ => None,
    }
}

fn is_fixed(joint: &urdf_rs::Joint) -> bool {
    matches!(joint.joint_type, urdf_rs::JointType::Fixed)
}

fn origin(joint: &urdf_rs::Joint) -> IsometryMatrix3<f64> {
    let [x, y, z] = joint.origin.xyz.0;
    let [roll, pitch, yaw] = joint.origin.rpy.0;
    IsometryMatrix3::from_parts(
        Translation3::new(x, y, z),
        Rotation3::from_euler_angles(roll, pitch, yaw),
    )
}

fn check_origin(
    joint: &urdf_rs::Joint,
    pose: &IsometryMatrix3<f64>,
) -> Result<(), KinematicsError> {
    let finite = pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.matrix().iter().all(|v| v.is_finite());
    if finite {
        Ok(())
    } else {
        Err(KinematicsError::NonFiniteTransform {
            what: format!("origin of joint `{}`", joint.name),
        })
    }
}

fn joint_spec(joint: &urdf_rs::Joint, facts: &XmlFacts) -> Result<JointSpec, KinematicsError> {
    let kind = moving_kind(joint);
    if kind.is_none() && !is_fixed(joint) {
        return Err(KinematicsError::UnsupportedJoint {
            joint: joint.name.clone(),
            kind: format!("{:?}", joint.joint_type).to_lowercase(),
        });
    }
    if let (Some(mimic), Some(_)) = (&joint.mimic, kind) {
        return Err(KinematicsError::MimicJoint {
            joint: joint.name.clone(),
            mimicked: mimic.joint.clone(),
        });
    }
    if matches!(kind, Some(JointKind::Revolute | JointKind::Prismatic)) {
        facts.check_limits(joint)?;
    }
    let axis = Vector3::from(joint.axis.xyz.0);
    let spec = JointSpec::from_matrix(&joint.name, kind, origin(joint), axis)
        .with_child_link(&joint.child.link);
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
