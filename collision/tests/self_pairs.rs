//! Self-collision pairs the sphere model drops as never touching within the joint limits
//! (the MBM Panda's joints swept over their limited ranges) must never touch: for every
//! pair of the built-in MBM Panda that is checked, a geometry of just those two bodies is
//! checked by parry on the exact primitives and by the spheres; wherever parry finds the
//! two in contact (configurations within the limits, many at a limit), the spheres must
//! too, so a wrongly dropped pair shows as a contact the spheres miss.

use reach_collision::{
    ParryChecker, RobotChecker, RobotGeometry, Scene, SphereChecker, SphereOptions, panda,
};
use reach_kinematics::robots;

/// A small deterministic generator (xorshift64*): uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Configurations within the limits, each joint at one of its limits a quarter of the time
/// (the extremes of a sweep are where the bound is tightest).
fn configuration(rng: &mut Rng, lower: &[f64], upper: &[f64]) -> Vec<f64> {
    lower
        .iter()
        .zip(upper)
        .map(|(&lo, &hi)| match rng.next() {
            u if u < 0.125 => lo,
            u if u < 0.25 => hi,
            _ => lo + (hi - lo) * rng.next(),
        })
        .collect()
}

#[test]
fn pairs_the_spheres_skip_never_touch_under_parry() {
    let chain = robots::panda();
    let full = panda::mbm_geometry().unwrap();
    let options = SphereOptions {
        padding: 0.0,
        overshoot: 0.01,
        ..Default::default()
    };
    let bodies = full.bodies();
    let (mut pairs, mut contacts) = (0, 0);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for i in 0..bodies.len() {
        for j in i + 1..bodies.len() {
            if full.is_allowed(&bodies[i].name, &bodies[j].name) {
                continue;
            }
            let mut two = RobotGeometry::new();
            two.add_body(bodies[i].clone()).unwrap();
            two.add_body(bodies[j].clone()).unwrap();
            two.set_adjacent_allowed(full.adjacent_allowed());
            let exact = RobotChecker::<ParryChecker>::new(
                chain.clone(),
                two.clone(),
                Scene::new(),
                Default::default(),
            );
            let mut exact = exact.unwrap();
            let mut spheres = RobotChecker::<SphereChecker>::new(
                chain.clone(),
                two,
                Scene::new(),
                options.clone(),
            )
            .unwrap();
            pairs += 1;
            for _ in 0..3000 {
                let q = configuration(&mut rng, chain.lower_limits(), chain.upper_limits());
                if !exact.is_free(&q) {
                    contacts += 1;
                    assert!(
                        !spheres.is_free(&q),
                        "{} and {} touch at {q:?}, the spheres call it free",
                        bodies[i].name,
                        bodies[j].name
                    );
                }
            }
        }
    }
    // The check can fail: the pairs checked do come into contact within the limits.
    assert!(
        pairs > 20 && contacts > 100,
        "{pairs} pairs, {contacts} contacts"
    );
}
