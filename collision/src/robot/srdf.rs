//! SRDF, the semantic robot description: groups, group states, end effectors, pairs of
//! links whose collisions are disabled, and sphere approximations of links.

use crate::error::CollisionError;
use roxmltree::{Document, Node};
use std::fmt::Write as _;
use std::path::Path;

/// A group of joints and links: chains from a base to a tip link, links, joints, and other
/// groups.
///
/// ```
/// let srdf = reach_collision::Srdf::from_str(r#"<robot name="r"><group name="arm">
///   <chain base_link="base" tip_link="tool0"/></group></robot>"#)?;
/// assert_eq!(srdf.groups[0].chains, vec![("base".to_string(), "tool0".to_string())]);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SrdfGroup {
    /// The group's name.
    pub name: String,
    /// `(base_link, tip_link)` of each `<chain>`.
    pub chains: Vec<(String, String)>,
    /// `<link name>` entries.
    pub links: Vec<String>,
    /// `<joint name>` entries.
    pub joints: Vec<String>,
    /// `<group name>` entries (subgroups).
    pub subgroups: Vec<String>,
}

/// A named joint configuration of a group.
///
/// ```
/// let srdf = reach_collision::Srdf::from_str(r#"<robot name="r"><group_state name="home" group="arm">
///   <joint name="j1" value="0.5"/></group_state></robot>"#)?;
/// assert_eq!(srdf.group_states[0].joints, vec![("j1".to_string(), vec![0.5])]);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GroupState {
    /// The state's name.
    pub name: String,
    /// The group it is a state of (empty when the file gives none, as some real SRDFs do).
    pub group: String,
    /// Each joint's value(s) (several for multi-DOF joints).
    pub joints: Vec<(String, Vec<f64>)>,
}

/// An end effector: a group attached to a parent link.
///
/// ```
/// let srdf = reach_collision::Srdf::from_str(r#"<robot name="r">
///   <end_effector name="hand" parent_link="link8" group="hand" parent_group="arm"/></robot>"#)?;
/// assert_eq!(srdf.end_effectors[0].parent_group.as_deref(), Some("arm"));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EndEffector {
    /// Its name.
    pub name: String,
    /// The link it is attached to.
    pub parent_link: String,
    /// The group of its links.
    pub group: String,
    /// The group the parent link belongs to, if given.
    pub parent_group: Option<String>,
}

/// Why a pair of links is never checked (MoveIt's setup assistant's reasons).
///
/// ```
/// use reach_collision::DisableReason;
/// assert_eq!(DisableReason::parse("Never"), DisableReason::Never);
/// assert_eq!(DisableReason::parse("made up").as_str(), "made up");
/// ```
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum DisableReason {
    /// The links are joined by a joint (links without geometry in between do not count).
    Adjacent,
    /// In collision in the default configuration.
    Default,
    /// In collision in (nearly) every sampled configuration.
    Always,
    /// In collision in no sampled configuration.
    Never,
    /// Any other reason text (`User`, or none).
    Other(String),
}

impl DisableReason {
    /// The reason for an SRDF `reason` attribute.
    ///
    /// ```
    /// assert_eq!(reach_collision::DisableReason::parse("Adjacent"), reach_collision::DisableReason::Adjacent);
    /// ```
    pub fn parse(text: &str) -> DisableReason {
        match text {
            "Adjacent" => DisableReason::Adjacent,
            "Default" => DisableReason::Default,
            "Always" => DisableReason::Always,
            "Never" => DisableReason::Never,
            other => DisableReason::Other(other.to_owned()),
        }
    }

    /// The text written in the SRDF.
    ///
    /// ```
    /// assert_eq!(reach_collision::DisableReason::Always.as_str(), "Always");
    /// ```
    pub fn as_str(&self) -> &str {
        match self {
            DisableReason::Adjacent => "Adjacent",
            DisableReason::Default => "Default",
            DisableReason::Always => "Always",
            DisableReason::Never => "Never",
            DisableReason::Other(text) => text,
        }
    }
}

/// A `<disable_collisions>` entry: two links never checked against each other.
///
/// ```
/// use reach_collision::{DisableReason, DisabledCollision};
/// let pair = DisabledCollision::new("a", "b", DisableReason::Never);
/// assert!(pair.names("b", "a"));
/// ```
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct DisabledCollision {
    /// One link.
    pub link1: String,
    /// The other link.
    pub link2: String,
    /// Why.
    pub reason: DisableReason,
}

impl DisabledCollision {
    /// The pair `link1`, `link2`.
    ///
    /// ```
    /// let p = reach_collision::DisabledCollision::new("x", "y", reach_collision::DisableReason::Adjacent);
    /// assert_eq!(p.link2, "y");
    /// ```
    pub fn new(link1: &str, link2: &str, reason: DisableReason) -> DisabledCollision {
        DisabledCollision {
            link1: link1.to_owned(),
            link2: link2.to_owned(),
            reason,
        }
    }

    /// Whether this entry is the pair `a`, `b` (in either order).
    ///
    /// ```
    /// let p = reach_collision::DisabledCollision::new("x", "y", reach_collision::DisableReason::Never);
    /// assert!(p.names("x", "y") && p.names("y", "x") && !p.names("x", "z"));
    /// ```
    pub fn names(&self, a: &str, b: &str) -> bool {
        (self.link1 == a && self.link2 == b) || (self.link1 == b && self.link2 == a)
    }
}

/// One sphere of a link's sphere approximation, in the link's frame.
///
/// ```
/// let s = reach_collision::SrdfSphere { center: [0.0, 0.0, 0.1], radius: 0.05 };
/// assert_eq!(s.radius, 0.05);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SrdfSphere {
    /// Centre (m), in the link frame.
    pub center: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

/// A `<link_sphere_approximation>`: spheres standing for a link's geometry.
///
/// ```
/// let srdf = reach_collision::Srdf::from_str(r#"<robot name="r"><link_sphere_approximation link="l">
///   <sphere center="0 0 0.1" radius="0.05"/></link_sphere_approximation></robot>"#)?;
/// assert_eq!(srdf.sphere_approximations[0].spheres[0].center, [0.0, 0.0, 0.1]);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinkSphereApproximation {
    /// The link.
    pub link: String,
    /// Its spheres.
    pub spheres: Vec<SrdfSphere>,
}

/// An SRDF document: what this crate reads of it and writes back.
///
/// Virtual and passive joints and other elements are not kept.
///
/// ```
/// use reach_collision::{DisableReason, DisabledCollision, Srdf};
/// let mut srdf = Srdf::new("arm");
/// srdf.disabled_collisions.push(DisabledCollision::new("l1", "l2", DisableReason::Adjacent));
/// let text = srdf.to_xml_string();
/// assert_eq!(Srdf::from_str(&text)?, srdf);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Srdf {
    /// The robot's name (the `<robot name>`).
    pub robot_name: String,
    /// Groups.
    pub groups: Vec<SrdfGroup>,
    /// Named group states.
    pub group_states: Vec<GroupState>,
    /// End effectors.
    pub end_effectors: Vec<EndEffector>,
    /// The allowed-collision matrix.
    pub disabled_collisions: Vec<DisabledCollision>,
    /// Sphere approximations of links.
    pub sphere_approximations: Vec<LinkSphereApproximation>,
}

type Parsed<T> = Result<T, String>;

impl Srdf {
    /// An empty SRDF of robot `name`.
    ///
    /// ```
    /// assert_eq!(reach_collision::Srdf::new("ur5").robot_name, "ur5");
    /// ```
    pub fn new(name: &str) -> Srdf {
        Srdf {
            robot_name: name.to_owned(),
            ..Srdf::default()
        }
    }

    /// Parses SRDF text.
    ///
    /// ```
    /// use reach_collision::{CollisionError, Srdf};
    /// assert!(matches!(Srdf::from_str("<robot"), Err(CollisionError::Srdf { .. })));
    /// assert!(matches!(Srdf::from_str("<scene/>"), Err(CollisionError::Srdf { .. })));
    /// ```
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str) -> Result<Srdf, CollisionError> {
        Srdf::from_str_named(text, "<string>")
    }

    /// Reads an SRDF file.
    ///
    /// ```
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// let srdf = reach_collision::Srdf::from_file(format!("{dir}/panda.srdf"))?;
    /// assert_eq!(srdf.groups[0].chains[0].1, "panda_link8");
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_file(path: impl AsRef<Path>) -> Result<Srdf, CollisionError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| CollisionError::Io {
            path: path.to_owned(),
            source,
        })?;
        Srdf::from_str_named(&text, &path.display().to_string())
    }

    pub(crate) fn from_str_named(text: &str, source: &str) -> Result<Srdf, CollisionError> {
        parse(text).map_err(|message| CollisionError::Srdf {
            source_name: source.to_owned(),
            message,
        })
    }

    /// The SRDF as XML text, which [`Srdf::from_str`] reads back to an equal value.
    ///
    /// ```
    /// let text = reach_collision::Srdf::new("r").to_xml_string();
    /// assert!(text.contains(r#"<robot name="r">"#));
    /// ```
    pub fn to_xml_string(&self) -> String {
        write(self)
    }

    /// Writes the SRDF to a file.
    ///
    /// ```
    /// let path = std::env::temp_dir().join(format!("reach_doc_{}.srdf", std::process::id()));
    /// reach_collision::Srdf::new("r").write_file(&path)?;
    /// assert_eq!(reach_collision::Srdf::from_file(&path)?.robot_name, "r");
    /// # std::fs::remove_file(&path).unwrap();
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn write_file(&self, path: impl AsRef<Path>) -> Result<(), CollisionError> {
        let path = path.as_ref();
        std::fs::write(path, self.to_xml_string()).map_err(|source| CollisionError::Io {
            path: path.to_owned(),
            source,
        })
    }

    /// Checks that every link the SRDF names is one that `known` accepts.
    ///
    /// ```
    /// use reach_collision::{CollisionError, Srdf};
    /// let srdf = Srdf::from_str(r#"<robot name="r"><disable_collisions link1="a" link2="b"/></robot>"#)?;
    /// assert!(srdf.check_links(|l| l == "a" || l == "b").is_ok());
    /// assert!(matches!(srdf.check_links(|l| l == "a"), Err(CollisionError::SrdfUnknownLink { link, .. }) if link == "b"));
    /// # Ok::<(), CollisionError>(())
    /// ```
    pub fn check_links(&self, known: impl Fn(&str) -> bool) -> Result<(), CollisionError> {
        let check = |element: &str, link: &str| {
            if known(link) {
                Ok(())
            } else {
                Err(CollisionError::SrdfUnknownLink {
                    element: element.to_owned(),
                    link: link.to_owned(),
                })
            }
        };
        for g in &self.groups {
            for (base, tip) in &g.chains {
                check("chain", base)?;
                check("chain", tip)?;
            }
            g.links.iter().try_for_each(|l| check("group link", l))?;
        }
        for e in &self.end_effectors {
            check("end_effector", &e.parent_link)?;
        }
        for d in &self.disabled_collisions {
            check("disable_collisions", &d.link1)?;
            check("disable_collisions", &d.link2)?;
        }
        for s in &self.sphere_approximations {
            check("link_sphere_approximation", &s.link)?;
        }
        Ok(())
    }
}

fn attr<'a>(node: Node<'a, '_>, name: &str) -> Parsed<&'a str> {
    node.attribute(name).ok_or_else(|| {
        format!(
            "<{}> at byte {} lacks attribute `{name}`",
            node.tag_name().name(),
            node.range().start
        )
    })
}

fn numbers(node: Node<'_, '_>, name: &str) -> Parsed<Vec<f64>> {
    let text = attr(node, name)?;
    text.split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "<{}> attribute `{name}` = `{text}` is not a list of finite numbers",
                        node.tag_name().name()
                    )
                })
        })
        .collect()
}

fn children<'a, 'i>(node: Node<'a, 'i>, tag: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == tag)
}

fn parse(text: &str) -> Parsed<Srdf> {
    let doc = Document::parse(text).map_err(|e| e.to_string())?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(format!(
            "the root element is <{}>, not <robot>",
            root.tag_name().name()
        ));
    }
    let mut srdf = Srdf::new(attr(root, "name")?);
    for node in root.children().filter(Node::is_element) {
        match node.tag_name().name() {
            "group" => srdf.groups.push(group(node)?),
            "group_state" => srdf.group_states.push(group_state(node)?),
            "end_effector" => srdf.end_effectors.push(EndEffector {
                name: attr(node, "name")?.to_owned(),
                parent_link: attr(node, "parent_link")?.to_owned(),
                group: attr(node, "group")?.to_owned(),
                parent_group: node.attribute("parent_group").map(str::to_owned),
            }),
            "disable_collisions" => srdf.disabled_collisions.push(DisabledCollision::new(
                attr(node, "link1")?,
                attr(node, "link2")?,
                DisableReason::parse(node.attribute("reason").unwrap_or("")),
            )),
            "link_sphere_approximation" => srdf.sphere_approximations.push(spheres(node)?),
            _ => {}
        }
    }
    Ok(srdf)
}

fn group(node: Node<'_, '_>) -> Parsed<SrdfGroup> {
    let names = |tag| -> Parsed<Vec<String>> {
        children(node, tag)
            .map(|c| attr(c, "name").map(str::to_owned))
            .collect()
    };
    Ok(SrdfGroup {
        name: attr(node, "name")?.to_owned(),
        chains: children(node, "chain")
            .map(|c| {
                Ok((
                    attr(c, "base_link")?.to_owned(),
                    attr(c, "tip_link")?.to_owned(),
                ))
            })
            .collect::<Parsed<_>>()?,
        links: names("link")?,
        joints: names("joint")?,
        subgroups: names("group")?,
    })
}

fn group_state(node: Node<'_, '_>) -> Parsed<GroupState> {
    Ok(GroupState {
        name: attr(node, "name")?.to_owned(),
        group: node.attribute("group").unwrap_or("").to_owned(),
        joints: children(node, "joint")
            .map(|j| Ok((attr(j, "name")?.to_owned(), numbers(j, "value")?)))
            .collect::<Parsed<_>>()?,
    })
}

fn spheres(node: Node<'_, '_>) -> Parsed<LinkSphereApproximation> {
    let sphere = |s: Node<'_, '_>| -> Parsed<SrdfSphere> {
        let c = numbers(s, "center")?;
        let r = numbers(s, "radius")?;
        match (c.as_slice(), r.as_slice()) {
            (&[x, y, z], &[radius]) if radius >= 0.0 => Ok(SrdfSphere {
                center: [x, y, z],
                radius,
            }),
            _ => Err(format!(
                "<sphere> at byte {} needs a centre of 3 numbers and one radius of at least 0",
                s.range().start
            )),
        }
    };
    Ok(LinkSphereApproximation {
        link: attr(node, "link")?.to_owned(),
        spheres: children(node, "sphere")
            .map(sphere)
            .collect::<Parsed<_>>()?,
    })
}

/// `text` with the five XML special characters escaped, for an attribute value.
fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Numbers joined by spaces; Rust's shortest round-trip form, so they read back equal.
fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

// `write!` into a String cannot fail: the results are ignored on purpose.
fn write(srdf: &Srdf) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    let _ = writeln!(s, "<robot name=\"{}\">", esc(&srdf.robot_name));
    for g in &srdf.groups {
        let _ = writeln!(s, "  <group name=\"{}\">", esc(&g.name));
        for (base, tip) in &g.chains {
            let _ = writeln!(
                s,
                "    <chain base_link=\"{}\" tip_link=\"{}\"/>",
                esc(base),
                esc(tip)
            );
        }
        for (tag, names) in [
            ("link", &g.links),
            ("joint", &g.joints),
            ("group", &g.subgroups),
        ] {
            for n in names {
                let _ = writeln!(s, "    <{tag} name=\"{}\"/>", esc(n));
            }
        }
        s.push_str("  </group>\n");
    }
    for st in &srdf.group_states {
        let _ = write!(s, "  <group_state name=\"{}\"", esc(&st.name));
        if !st.group.is_empty() {
            let _ = write!(s, " group=\"{}\"", esc(&st.group));
        }
        s.push_str(">\n");
        for (joint, values) in &st.joints {
            let _ = writeln!(
                s,
                "    <joint name=\"{}\" value=\"{}\"/>",
                esc(joint),
                join(values)
            );
        }
        s.push_str("  </group_state>\n");
    }
    for e in &srdf.end_effectors {
        let _ = write!(
            s,
            "  <end_effector name=\"{}\" parent_link=\"{}\" group=\"{}\"",
            esc(&e.name),
            esc(&e.parent_link),
            esc(&e.group)
        );
        if let Some(pg) = &e.parent_group {
            let _ = write!(s, " parent_group=\"{}\"", esc(pg));
        }
        s.push_str("/>\n");
    }
    for d in &srdf.disabled_collisions {
        let _ = writeln!(
            s,
            "  <disable_collisions link1=\"{}\" link2=\"{}\" reason=\"{}\"/>",
            esc(&d.link1),
            esc(&d.link2),
            esc(d.reason.as_str())
        );
    }
    for a in &srdf.sphere_approximations {
        let _ = writeln!(s, "  <link_sphere_approximation link=\"{}\">", esc(&a.link));
        for sp in &a.spheres {
            let _ = writeln!(
                s,
                "    <sphere center=\"{}\" radius=\"{}\"/>",
                join(&sp.center),
                sp.radius
            );
        }
        s.push_str("  </link_sphere_approximation>\n");
    }
    s.push_str("</robot>\n");
    s
}
