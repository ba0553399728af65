//! Properties over random configurations and random chains: the two Panda models agree, the
//! Jacobian is the derivative of FK, and a chain from the builder equals the same chain from
//! URDF text.

use proptest::prelude::*;
use reach_kinematics::nalgebra::{
    Isometry3, IsometryMatrix3, Matrix6xX, Point3, Rotation3, Translation3, UnitQuaternion,
    Vector3, Vector6,
};
use reach_kinematics::{
    Chain, ChainBuilder, DhConvention, DhRow, JointKind, JointLimits, JointSpec, robots,
};

fn panda_q() -> impl Strategy<Value = [f64; 7]> {
    let ranges: Vec<_> = (0..7)
        .map(|i| robots::PANDA_LOWER[i]..=robots::PANDA_UPPER[i])
        .collect();
    ranges.prop_map(|v| std::array::from_fn(|i| v[i]))
}

fn kind() -> impl Strategy<Value = JointKind> {
    prop_oneof![
        Just(JointKind::Revolute),
        Just(JointKind::Continuous),
        Just(JointKind::Prismatic)
    ]
}

fn dh_row() -> impl Strategy<Value = DhRow> {
    (
        -0.5..0.5f64,
        -3.2..3.2f64,
        -0.5..0.5f64,
        -3.2..3.2f64,
        kind(),
    )
        .prop_map(|(a, alpha, d, offset, kind)| match kind {
            JointKind::Prismatic => DhRow::prismatic(a, alpha, offset, d),
            _ => DhRow {
                kind,
                ..DhRow::revolute(a, alpha, d, offset)
            },
        })
}

fn unit_axis() -> impl Strategy<Value = Vector3<f64>> {
    prop_oneof![
        Just(Vector3::x()),
        Just(-Vector3::y()),
        Just(Vector3::z()),
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_filter("not too short", |(x, y, z)| x * x + y * y + z * z > 0.01)
            .prop_map(|(x, y, z)| Vector3::new(x, y, z).normalize()),
    ]
}

/// A joint as a URDF would state it: origin xyz and rpy, axis, type (None = fixed).
#[derive(Clone, Debug)]
struct RandomJoint {
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: Vector3<f64>,
    kind: Option<JointKind>,
}

fn random_joint() -> impl Strategy<Value = RandomJoint> {
    let kind = prop_oneof![kind().prop_map(Some), Just(None)];
    (
        prop::array::uniform3(-0.4..0.4f64),
        prop::array::uniform3(-3.1..3.1f64),
        unit_axis(),
        kind,
    )
        .prop_map(|(xyz, rpy, axis, kind)| RandomJoint {
            xyz,
            rpy,
            axis,
            kind,
        })
}

fn random_chain() -> impl Strategy<Value = Vec<RandomJoint>> {
    prop::collection::vec(random_joint(), 1..9).prop_filter("at least one moving joint", |j| {
        j.iter().any(|j| j.kind.is_some())
    })
}

fn origin(j: &RandomJoint) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(Vector3::from(j.xyz)),
        UnitQuaternion::from_euler_angles(j.rpy[0], j.rpy[1], j.rpy[2]),
    )
}

fn from_builder(joints: &[RandomJoint]) -> Chain {
    let mut b = ChainBuilder::new().base_link("l0");
    for (i, j) in joints.iter().enumerate() {
        let name = format!("j{i}");
        let spec = match j.kind {
            Some(JointKind::Revolute) => JointSpec::revolute(&name, origin(j), j.axis),
            Some(JointKind::Continuous) => JointSpec::continuous(&name, origin(j), j.axis),
            Some(JointKind::Prismatic) => JointSpec::prismatic(&name, origin(j), j.axis),
            None => JointSpec::fixed(&name, origin(j)),
        };
        b = b.joint(spec.with_limits(JointLimits::new(-4.0, 4.0)));
    }
    b.build().unwrap()
}

fn to_urdf(joints: &[RandomJoint]) -> String {
    let mut xml = String::from("<robot name=\"random\">\n");
    for i in 0..=joints.len() {
        xml += &format!("  <link name=\"l{i}\"/>\n");
    }
    for (i, j) in joints.iter().enumerate() {
        let kind = match j.kind {
            Some(JointKind::Revolute) => "revolute",
            Some(JointKind::Continuous) => "continuous",
            Some(JointKind::Prismatic) => "prismatic",
            None => "fixed",
        };
        let [x, y, z] = j.xyz;
        let [r, p, w] = j.rpy;
        xml += &format!(
            "  <joint name=\"j{i}\" type=\"{kind}\"><parent link=\"l{i}\"/><child link=\"l{}\"/>\
             <origin xyz=\"{x:e} {y:e} {z:e}\" rpy=\"{r:e} {p:e} {w:e}\"/>\
             <axis xyz=\"{:e} {:e} {:e}\"/><limit lower=\"-4\" upper=\"4\" effort=\"1\" velocity=\"1\"/></joint>\n",
            i + 1,
            j.axis.x,
            j.axis.y,
            j.axis.z
        );
    }
    xml + "</robot>\n"
}

fn q_for(chain: &Chain, seed: &[f64]) -> Vec<f64> {
    (0..chain.dof()).map(|i| seed[i % seed.len()]).collect()
}

/// Central differences of the pose of frame `frame`'s point `p` in joint `i`: linear velocity
/// and the angular velocity from the rotation difference.
fn numeric_column(
    chain: &Chain,
    q: &[f64],
    frame: usize,
    p: &Point3<f64>,
    i: usize,
) -> Vector6<f64> {
    let h = 1e-6;
    let pose = |dq: f64| -> (Point3<f64>, Rotation3<f64>) {
        let mut q = q.to_vec();
        q[i] += dq;
        let mut data = chain.new_data();
        chain.update_frames(&q, &mut data).unwrap();
        let f: IsometryMatrix3<f64> = if frame > chain.dof() {
            *data.tool_pose()
        } else {
            *data.frame(frame).unwrap()
        };
        (f * p, f.rotation)
    };
    let ((p1, r1), (p0, r0)) = (pose(h), pose(-h));
    let v = (p1 - p0) / (2.0 * h);
    // For a rotation this small, the skew part of R is sin(theta) * axis to within 1e-18, and
    // it is well conditioned where the trace formula behind `scaled_axis` is not.
    let d = (r1 * r0.inverse()).into_inner();
    let w = Vector3::new(
        d[(2, 1)] - d[(1, 2)],
        d[(0, 2)] - d[(2, 0)],
        d[(1, 0)] - d[(0, 1)],
    ) / (4.0 * h);
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

fn assert_jacobian_matches(chain: &Chain, q: &[f64]) -> Result<(), TestCaseError> {
    let mut data = chain.new_data();
    let j = chain.jacobian(q, &mut data).unwrap();
    for i in 0..chain.dof() {
        let numeric = numeric_column(chain, q, chain.dof() + 1, &Point3::origin(), i);
        let err = (j.column(i) - numeric).amax();
        prop_assert!(err < 1e-6, "column {i}: {} vs {numeric}", j.column(i));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn panda_dh_and_urdf_agree(q in panda_q()) {
        let (dh, urdf) = (robots::panda_dh(), robots::panda());
        let (mut a, mut b) = (dh.new_data(), urdf.new_data());
        let ta = dh.forward_kinematics(&q, &mut a).unwrap();
        let tb = urdf.forward_kinematics(&q, &mut b).unwrap();
        prop_assert!((ta.to_homogeneous() - tb.to_homogeneous()).abs().max() < 1e-12);
        let ca = dh.joint_centres(&q, &mut a).unwrap();
        let cb = urdf.joint_centres(&q, &mut b).unwrap();
        for (x, y) in ca.iter().zip(&cb) {
            prop_assert!((x - y).norm() < 1e-12);
        }
    }

    #[test]
    fn panda_jacobian_is_the_derivative_of_fk(q in panda_q()) {
        assert_jacobian_matches(&robots::panda(), &q)?;
    }

    #[test]
    fn dh_jacobian_is_the_derivative_of_fk(
        rows in prop::collection::vec(dh_row(), 1..9),
        modified in any::<bool>(),
        seed in prop::collection::vec(-3.0..3.0f64, 8),
    ) {
        let convention = if modified { DhConvention::Modified } else { DhConvention::Standard };
        let chain = Chain::from_dh(&rows, convention).unwrap();
        assert_jacobian_matches(&chain, &q_for(&chain, &seed))?;
    }

    #[test]
    fn builder_jacobian_is_the_derivative_of_fk(
        joints in random_chain(),
        seed in prop::collection::vec(-3.0..3.0f64, 8),
    ) {
        let chain = from_builder(&joints);
        assert_jacobian_matches(&chain, &q_for(&chain, &seed))?;
    }

    #[test]
    fn point_jacobian_on_an_inner_link(
        joints in random_chain(),
        seed in prop::collection::vec(-3.0..3.0f64, 8),
        point in prop::array::uniform3(-0.3..0.3f64),
        pick in 0usize..8,
    ) {
        let chain = from_builder(&joints);
        let q = q_for(&chain, &seed);
        let frame = pick % (chain.dof() + 1);
        let p = Point3::from(point);
        let mut data = chain.new_data();
        chain.update_frames(&q, &mut data).unwrap();
        let mut j = Matrix6xX::zeros(chain.dof());
        chain.point_jacobian_into(&data, frame, &p, &mut j).unwrap();
        for i in 0..chain.dof() {
            let numeric = numeric_column(&chain, &q, frame, &p, i);
            prop_assert!((j.column(i) - numeric).amax() < 1e-6, "frame {frame} column {i}");
        }
        let expected = data.frame(frame).unwrap() * p;
        prop_assert!((chain.point_position(&data, frame, &p).unwrap() - expected).norm() < 1e-15);
    }

    #[test]
    fn builder_chain_equals_the_same_chain_from_urdf(
        joints in random_chain(),
        seed in prop::collection::vec(-3.0..3.0f64, 8),
    ) {
        let built = from_builder(&joints);
        let parsed = Chain::from_urdf_str(&to_urdf(&joints), "l0", &format!("l{}", joints.len())).unwrap();
        prop_assert_eq!(built.dof(), parsed.dof());
        let q = q_for(&built, &seed);
        let a = built.forward_kinematics(&q, &mut built.new_data()).unwrap();
        let b = parsed.forward_kinematics(&q, &mut parsed.new_data()).unwrap();
        prop_assert!((a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-12);
    }
}

#[test]
fn manipulability_of_a_planar_two_link_arm() {
    let (l1, l2) = (0.7, 0.4);
    let rows = [
        DhRow::revolute(l1, 0.0, 0.0, 0.0),
        DhRow::revolute(l2, 0.0, 0.0, 0.0),
    ];
    let chain = Chain::from_dh(&rows, DhConvention::Standard).unwrap();
    let mut data = chain.new_data();
    for (q1, q2) in [(0.4f64, 0.0f64), (0.4, 0.3), (-1.0, 1.2), (2.0, -2.0)] {
        // Columns (v_i, z): v1 the tip velocity for joint 1, v2 for joint 2.
        let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
        let v1 = [-l1 * s1 - l2 * s12, l1 * c1 + l2 * c12];
        let v2 = [-l2 * s12, l2 * c12];
        let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
        let det = (dot(v1, v1) + 1.0) * (dot(v2, v2) + 1.0) - (dot(v1, v2) + 1.0).powi(2);
        let m = chain.manipulability(&[q1, q2], &mut data).unwrap();
        assert!(
            (m * m - det).abs() < 1e-14,
            "q {q1} {q2}: {m} vs {}",
            det.sqrt()
        );
        // The translational part alone is Yoshikawa's l1 l2 |sin q2|.
        let mut linear = chain.jacobian(&[q1, q2], &mut data).unwrap();
        linear.fixed_rows_mut::<3>(3).fill(0.0);
        let m = reach_kinematics::manipulability(&linear);
        // Compared squared: the square root amplifies rounding near the singularity.
        assert!(
            (m * m - (l1 * l2 * q2.sin()).powi(2)).abs() < 1e-14,
            "q2 {q2}: {m}"
        );
    }
    // The Panda stretched straight up is singular.
    let panda = robots::panda();
    let m = panda
        .manipulability(&[0.0; 7], &mut panda.new_data())
        .unwrap();
    assert!(m * m < 1e-14, "{m}");
}
