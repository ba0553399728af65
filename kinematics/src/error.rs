use std::path::PathBuf;

/// Everything that can go wrong while building a chain or evaluating it.
///
/// Building validates the whole model, so on a built [`Chain`](crate::Chain) only the
/// per-call checks remain: a joint vector of the wrong length or with a non-finite entry,
/// an output buffer of the wrong shape, or an index that names no frame.
///
/// ```
/// use reach_kinematics::{robots, KinematicsError};
/// let chain = robots::panda();
/// let err = chain.forward_kinematics(&[0.0; 3], &mut chain.new_data()).unwrap_err();
/// assert!(matches!(err, KinematicsError::WrongLength { expected: 7, got: 3 }));
/// assert_eq!(err.to_string(), "expected 7 joint values, got 3");
/// ```
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The URDF text could not be parsed.
    #[error("malformed URDF: {message}")]
    Urdf {
        /// The parser's description of the problem.
        message: String,
    },
    /// A URDF file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// No link of the robot has this name.
    #[error("the robot has no link named `{name}`")]
    UnknownLink {
        /// The name that was asked for.
        name: String,
    },
    /// A joint on the chain names a link that the URDF never declares.
    #[error("joint `{joint}` refers to link `{link}`, which the URDF does not declare")]
    UndeclaredLink {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// The tip link is not a descendant of the base link in the kinematic tree.
    #[error("link `{tip}` is not below link `{base}` in the kinematic tree")]
    TipNotBelowBase {
        /// The requested base link.
        base: String,
        /// The requested tip link.
        tip: String,
    },
    /// A link is the child of more than one joint, so the URDF is not a tree.
    #[error("link `{link}` has more than one parent joint (`{first}` and `{second}`)")]
    NotATree {
        /// The link with two parents.
        link: String,
        /// One parent joint.
        first: String,
        /// Another parent joint.
        second: String,
    },
    /// A joint type that a serial chain of one-axis joints cannot hold.
    #[error("joint `{joint}` is {kind}, which a serial chain does not support")]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its type, as written in the model (`floating`, `planar`, ...).
        kind: String,
    },
    /// A mimic joint on the base-to-tip path (its motion is not an independent coordinate).
    /// Mimic joints off the path are supported (see [`Chain::extra_frames`](crate::Chain::extra_frames)).
    #[error(
        "joint `{joint}` mimics `{mimicked}`; mimic joints on the base-to-tip path are not supported"
    )]
    MimicJoint {
        /// The mimic joint's name.
        joint: String,
        /// The joint it follows.
        mimicked: String,
    },
    /// A joint axis that is zero (shorter than 1e-9) or not finite. Other lengths are
    /// normalised, as KDL and MoveIt do.
    #[error("joint `{joint}` has axis {axis:?}, which is zero or not finite")]
    InvalidAxis {
        /// The joint's name.
        joint: String,
        /// The axis as given.
        axis: [f64; 3],
    },
    /// Position limits with `lower > upper`, a NaN bound, or a negative or NaN
    /// velocity or acceleration limit.
    #[error("joint `{joint}` has invalid limits: {reason}")]
    InvalidLimits {
        /// The joint's name.
        joint: String,
        /// Which limit is wrong and how.
        reason: String,
    },
    /// A transform (joint origin, base, tool, DH parameter) with a non-finite entry.
    #[error("{what} is not finite")]
    NonFiniteTransform {
        /// Which transform or parameter.
        what: String,
    },
    /// A chain with no moving joint (an empty DH table, or base and tip joined only by fixed
    /// joints).
    #[error("the chain has no moving joint")]
    EmptyChain,
    /// A joint vector (or another per-joint slice) of the wrong length.
    #[error("expected {expected} joint values, got {got}")]
    WrongLength {
        /// The chain's number of degrees of freedom.
        expected: usize,
        /// The length that was passed.
        got: usize,
    },
    /// A joint value that is NaN or infinite.
    #[error("joint value {index} is {value}, not a finite number")]
    NonFiniteJoint {
        /// Index of the offending joint.
        index: usize,
        /// The value that was passed.
        value: f64,
    },
    /// A joint value outside its position limits (only reported by the checks that ask).
    #[error("joint value {index} is {value}, outside its limits [{lower}, {upper}]")]
    OutOfLimits {
        /// Index of the offending joint.
        index: usize,
        /// The value that was passed.
        value: f64,
        /// The joint's lower limit.
        lower: f64,
        /// The joint's upper limit.
        upper: f64,
    },
    /// A frame index beyond the chain's frames.
    #[error("frame {index} does not exist: the chain has frames 0..={last}")]
    UnknownFrame {
        /// The index that was asked for.
        index: usize,
        /// The last valid frame index.
        last: usize,
    },
    /// An output buffer whose shape does not match the chain.
    #[error("output buffer has {got} columns, expected {expected}")]
    WrongBufferShape {
        /// Columns the chain needs.
        expected: usize,
        /// Columns the buffer has.
        got: usize,
    },
    /// A `ChainData` made for a chain of another size.
    #[error(
        "the ChainData holds {got} frames, this chain needs {expected}: make it with `chain.new_data()`"
    )]
    MismatchedData {
        /// Frames the chain needs.
        expected: usize,
        /// Frames the data holds.
        got: usize,
    },
    /// A mimic joint off the path whose `<mimic>` cannot be followed.
    #[error("joint `{joint}` mimics `{mimicked}`: {reason}")]
    InvalidMimic {
        /// The mimic joint.
        joint: String,
        /// The joint it names.
        mimicked: String,
        /// Why it cannot be followed (no such joint, a fixed joint, a cycle, a non-finite
        /// multiplier or offset).
        reason: String,
    },
    /// A revolute or prismatic joint without a `<limit>` element (URDF requires one; reading
    /// it as `[0, 0]` would lock the joint silently). Write the limits, or make the joint
    /// `continuous`.
    #[error("joint `{joint}` is {kind} but has no <limit> element: add one, or make it continuous")]
    MissingLimits {
        /// The joint's name.
        joint: String,
        /// Its type, `revolute` or `prismatic`.
        kind: String,
    },
    /// A xacro file (by its `.xacro` extension or by xacro elements or `${...}` in the text),
    /// which must be expanded to URDF first.
    #[error(
        "{what} is a xacro file: expand it first (`xacro file.urdf.xacro > file.urdf`), then load the URDF"
    )]
    Xacro {
        /// The file's path, or `the URDF text` for a string.
        what: String,
    },
    /// An XML document whose root element is not `<robot>`.
    #[error("the document's root element is <{root}>, not <robot>: this is not a URDF")]
    NotARobot {
        /// The root element's name.
        root: String,
    },
    /// An extra joint name that the chain does not know.
    #[error("the chain has no extra joint named `{name}`")]
    UnknownExtraJoint {
        /// The name that was asked for.
        name: String,
    },
    /// An extra-joint position that is NaN or infinite.
    #[error("extra joint `{joint}` was given {value}, not a finite number")]
    NonFiniteExtraPosition {
        /// The extra joint.
        joint: String,
        /// The value that was passed.
        value: f64,
    },
    /// An extra-joint position outside its limits.
    #[error("extra joint `{joint}` was given {value}, outside its limits [{lower}, {upper}]")]
    ExtraOutOfLimits {
        /// The extra joint.
        joint: String,
        /// The value that was passed.
        value: f64,
        /// The joint's lower limit.
        lower: f64,
        /// The joint's upper limit.
        upper: f64,
    },
}
