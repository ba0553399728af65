//! The robot a MotionBenchMaker run plans for: the built-in MBM Panda
//! ([`panda::mbm_geometry`]) or a robot read from its description files (URDF, optional
//! SRDF, mesh packages), with spheres fitted to its collision geometry by the collision
//! crate's fitter.

use reach_collision::{
    MeshMode, PackageMap, ParryChecker, ParryOptions, RobotChecker, RobotGeometry, RobotModel,
    RobotSpheres, Scene, SphereChecker, SphereFitOptions, SphereFitTarget, SphereOptions, panda,
};
use reach_kinematics::{Chain, robots};
use std::path::{Path, PathBuf};

/// Where a description-file robot comes from (`--urdf`, `--srdf`, `--package`, `--base`,
/// `--tip`).
#[derive(Debug, Clone, Default)]
pub struct Description {
    /// The URDF file.
    pub urdf: PathBuf,
    /// The SRDF file, whose `disable_collisions` pairs become the allowed-collision matrix.
    pub srdf: Option<PathBuf>,
    /// `package://NAME/...` resolutions: (NAME, folder).
    pub packages: Vec<(String, PathBuf)>,
    /// Base link of the chain.
    pub base: String,
    /// Tip link of the chain.
    pub tip: String,
    /// Largest distance a fitted sphere reaches past the geometry (m), when `spheres` is
    /// `None`.
    pub overshoot: f64,
    /// At most this many spheres over the whole robot (the fitter picks the overshoot).
    pub spheres: Option<usize>,
}

/// The robot of a run: chain, geometry, the sphere model's options, the exact re-check's
/// options and a line saying what it is.
#[derive(Debug, Clone)]
pub struct Robot {
    chain: Chain,
    geometry: RobotGeometry,
    exact: ParryOptions,
    /// The planning checker in an empty scene: a scene's checker is a copy of it moved to
    /// that scene ([`RobotChecker::set_scene`]), which builds only the obstacles.
    planning: RobotChecker<SphereChecker>,
    label: String,
}

/// The planning checker of `chain` and `geometry` in an empty scene.
fn planning_checker(
    chain: &Chain,
    geometry: &RobotGeometry,
    spheres: SphereOptions,
) -> Result<RobotChecker<SphereChecker>, String> {
    RobotChecker::new(chain.clone(), geometry.clone(), Scene::new(), spheres)
        .map_err(|e| e.to_string())
}

impl Robot {
    /// The built-in MBM Panda: Franka's capsules and finger boxes, fingers 6.5 cm apart,
    /// covered with spheres reaching at most `overshoot` past them, padded by `padding`.
    ///
    /// # Errors
    /// A bad padding or overshoot.
    pub fn built_in(padding: f64, overshoot: f64) -> Result<Robot, String> {
        let geometry = panda::mbm_geometry().map_err(|e| e.to_string())?;
        let spheres = SphereOptions {
            padding,
            overshoot,
            ..Default::default()
        };
        let chain = robots::panda();
        let mut robot = Robot {
            planning: planning_checker(&chain, &geometry, spheres)?,
            chain,
            geometry,
            exact: ParryOptions::default(),
            label: String::new(),
        };
        let count = robot.sphere_count();
        robot.label = format!(
            "built-in MBM Panda (reach_collision::panda::mbm_geometry: Franka's capsules, two cut \
             to MBM's meshes, boxes around the hand's and fingers' meshes, fingers 6.5 cm apart, \
             no camera), sphere model of {count} spheres ({overshoot} m \
             overshoot), padding {padding} m; re-check: parry on the same primitives unpadded"
        );
        Ok(robot)
    }

    /// A robot from its description files: the chain `base`..`tip` of the URDF, its
    /// collision geometry (meshes through the packages), the SRDF's allowed-collision
    /// matrix, and spheres fitted to every body at `overshoot`, padded by `padding`.
    ///
    /// # Errors
    /// A message naming the file (or link) that could not be read or used.
    pub fn from_description(d: &Description, padding: f64) -> Result<Robot, String> {
        let mut packages = PackageMap::new();
        for (name, dir) in &d.packages {
            packages.insert(name, dir);
        }
        let urdf = d.urdf.display();
        let model = RobotModel::from_urdf_file(&d.urdf, &packages, &d.base, &d.tip)
            .map_err(|e| format!("--urdf {urdf}: {e}"))?;
        let model = match &d.srdf {
            Some(srdf) => model
                .with_srdf(srdf)
                .map_err(|e| format!("--srdf {}: {e}", srdf.display()))?,
            None => model,
        };
        let target = match d.spheres {
            Some(n) => SphereFitTarget::TotalSpheres(n),
            None => SphereFitTarget::MaxOvershoot(d.overshoot),
        };
        let fit = SphereFitOptions {
            target,
            ..Default::default()
        };
        let target = match d.spheres {
            Some(n) => format!("at most {n} spheres over the robot"),
            None => format!("{} m overshoot", d.overshoot),
        };
        let t0 = std::time::Instant::now();
        let (fitted, _) = RobotSpheres::fit(model.geometry(), &fit)
            .map_err(|e| format!("--urdf {urdf}: sphere fit: {e}"))?;
        let fit_s = t0.elapsed().as_secs_f64();
        if std::env::var_os("MBM_DEBUG").is_some() {
            for l in &fitted.links {
                eprintln!("{}: {:?}", l.link, l.spheres);
            }
        }
        let count = fitted.sphere_count();
        let srdf = d
            .srdf
            .as_ref()
            .map_or("no SRDF (adjacent links allowed)".into(), |s| {
                format!("SRDF {} (its matrix)", s.display())
            });
        let (chain, geometry) = model.into_parts();
        let label = format!(
            "robot from {urdf} ({} to {}, {} joints), {srdf}; {count} spheres fitted to its \
             collision geometry by reach_collision::RobotSpheres::fit ({target}, fitted in \
             {fit_s:.1} s), padding {padding} m; re-check: parry on the URDF's collision \
             geometry unpadded, meshes as {}",
            d.base,
            d.tip,
            chain.dof(),
            match std::env::var_os("MBM_MESH_RECHECK") {
                Some(_) => "triangle meshes",
                None => "their convex hulls (which contain them)",
            }
        );
        let spheres = SphereOptions {
            padding,
            spheres: Some(fitted),
            ..Default::default()
        };
        Ok(Robot {
            planning: planning_checker(&chain, &geometry, spheres)
                .map_err(|e| format!("--urdf {urdf}: {e}"))?,
            chain,
            geometry,
            exact: ParryOptions {
                // Hulls contain the meshes: an edge free of them is free of the meshes, and
                // the check is several times faster. MBM_MESH_RECHECK: the meshes themselves.
                mesh: match std::env::var_os("MBM_MESH_RECHECK") {
                    Some(_) => MeshMode::TriMesh,
                    None => MeshMode::ConvexHull,
                },
                ..Default::default()
            },
            label,
        })
    }

    /// What the robot is, its sphere model and padding, and the re-check.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The kinematic chain (its joint order is the order of the query files' vectors).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Spheres of the planning model.
    pub fn sphere_count(&self) -> usize {
        self.planning.backend().sphere_count()
    }

    /// The planning checker (padded spheres) in `scene`.
    ///
    /// # Errors
    /// A scene or model the checker rejects.
    pub fn sphere_checker(&self, scene: &Scene) -> Result<RobotChecker<SphereChecker>, String> {
        let mut checker = self.planning.clone();
        checker
            .set_scene(scene.clone())
            .map_err(|e| e.to_string())?;
        Ok(checker)
    }

    /// The exact re-check (parry, unpadded) in `scene`.
    ///
    /// # Errors
    /// A scene or model parry rejects.
    pub fn exact_checker(&self, scene: &Scene) -> Result<RobotChecker<ParryChecker>, String> {
        RobotChecker::new(
            self.chain.clone(),
            self.geometry.clone(),
            scene.clone(),
            self.exact.clone(),
        )
        .map_err(|e| e.to_string())
    }
}

/// `NAME=DIR` of `--package`.
///
/// # Errors
/// No `=`, or an empty name.
pub fn parse_package(arg: &str) -> Result<(String, PathBuf), String> {
    match arg.split_once('=') {
        Some((name, dir)) if !name.is_empty() && !dir.is_empty() => {
            Ok((name.to_owned(), Path::new(dir).to_path_buf()))
        }
        _ => Err(format!("--package {arg}: expected NAME=DIR")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../collision/tests/fixtures/vamp_panda")
    }

    #[test]
    fn package_arguments() {
        assert_eq!(
            parse_package("meshes=/a/b").unwrap(),
            ("meshes".to_owned(), PathBuf::from("/a/b"))
        );
        assert!(parse_package("meshes").unwrap_err().contains("NAME=DIR"));
        assert!(parse_package("=x").is_err());
    }

    #[test]
    fn description_errors_name_the_file_or_link() {
        let d = Description {
            urdf: "no/such/robot.urdf".into(),
            base: "a".into(),
            tip: "b".into(),
            overshoot: 0.01,
            ..Default::default()
        };
        let err = Robot::from_description(&d, 0.0).unwrap_err();
        assert!(err.contains("no/such/robot.urdf"), "{err}");
        let d = Description {
            urdf: fixture().join("panda.urdf"),
            packages: vec![("meshes".into(), fixture().join("meshes"))],
            base: "panda_link0".into(),
            tip: "no_such_link".into(),
            overshoot: 0.01,
            ..Default::default()
        };
        let err = Robot::from_description(&d, 0.0).unwrap_err();
        assert!(
            err.contains("panda.urdf") && err.contains("no_such_link"),
            "{err}"
        );
        let d = Description {
            tip: "panda_hand".into(),
            srdf: Some("no/such.srdf".into()),
            ..d
        };
        let err = Robot::from_description(&d, 0.0).unwrap_err();
        assert!(err.contains("no/such.srdf"), "{err}");
        // Without the mesh package the meshes cannot be found: the error names the URDF.
        let d = Description {
            srdf: None,
            packages: Vec::new(),
            ..d
        };
        let err = Robot::from_description(&d, 0.0).unwrap_err();
        assert!(err.contains("panda.urdf"), "{err}");
    }
}
