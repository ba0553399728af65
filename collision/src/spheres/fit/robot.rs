//! Sphere models of whole robots: one fit per body, a budget shared over the robot, and
//! the SRDF form (`<link_sphere_approximation>`).

use super::{FitShape, LinkFit, LinkSphereReport, SphereFitOptions, SphereFitTarget, greedy};
use crate::error::CollisionError;
use crate::geometry::RobotGeometry;
use nalgebra::Point3;
use std::fmt::Write;

/// A link's name and its spheres as (centre, radius): the plain form of [`LinkSpheres`].
pub type SpherePairs = (String, Vec<(Point3<f64>, f64)>);

/// The spheres of one link (or body), in its link frame.
///
/// ```
/// use reach_collision::LinkSpheres;
/// let l = LinkSpheres { link: "panda_link1".into(), spheres: vec![(nalgebra::Point3::origin(), 0.06)] };
/// assert_eq!(l.spheres.len(), 1);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpheres {
    /// The body's name (for a robot read from a URDF, its link's name).
    pub link: String,
    /// (centre in the link frame, radius).
    pub spheres: Vec<(Point3<f64>, f64)>,
}

/// A sphere model of a robot: spheres per body, for
/// [`SphereOptions::spheres`](crate::SphereOptions::spheres), fitted with
/// [`RobotSpheres::fit`] or read back from SRDF (`(link, spheres)` pairs).
///
/// ```
/// use reach_collision::{Body, Primitive, RobotGeometry, RobotSpheres, Shape, SphereFitOptions, SphereFitTarget};
/// let mut g = RobotGeometry::new();
/// g.add_body(Body::new("upper_arm", "link3", vec![Primitive::at(Shape::capsule(0.06, 0.15)?, [0.0, 0.0, -0.1])]))?;
/// g.add_body(Body::new("hand", "link7", vec![Primitive::at(Shape::cuboid([0.03, 0.1, 0.03])?, [0.0; 3])]))?;
/// let options = SphereFitOptions { target: SphereFitTarget::TotalSpheres(8), ..Default::default() };
/// let (model, reports) = RobotSpheres::fit(&g, &options)?;
/// assert!(model.sphere_count() <= 8 && model.links.len() == 2);
/// assert!(reports.iter().all(|r| r.vertex_misses == 0));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotSpheres {
    /// One entry per body.
    pub links: Vec<LinkSpheres>,
}

impl RobotSpheres {
    /// Fits spheres to every body of `geometry` (its primitives and meshes, in the link
    /// frame). [`SphereFitTarget::TotalSpheres`] shares the budget over the robot with one
    /// price per sphere for every body; the other targets apply to each body alone.
    ///
    /// # Errors
    /// Bad options or a body's geometry the fitter cannot take.
    pub fn fit(
        geometry: &RobotGeometry,
        options: &SphereFitOptions,
    ) -> Result<(RobotSpheres, Vec<LinkSphereReport>), CollisionError> {
        let shapes: Vec<(String, Vec<FitShape<'_>>)> = geometry
            .bodies()
            .iter()
            .map(|b| {
                (
                    b.name.clone(),
                    b.primitives.iter().map(FitShape::Primitive).collect(),
                )
            })
            .collect();
        RobotSpheres::fit_shapes(&shapes, options)
    }

    /// [`RobotSpheres::fit`] on bodies given as (name, shapes in the link frame).
    ///
    /// # Errors
    /// Bad options or a body's geometry the fitter cannot take.
    ///
    /// ```
    /// use reach_collision::{FitShape, Primitive, RobotSpheres, Shape, SphereFitOptions, SphereFitTarget};
    /// let a = Primitive::at(Shape::capsule(0.05, 0.2)?, [0.0; 3]);
    /// let b = Primitive::at(Shape::cuboid([0.05, 0.02, 0.1])?, [0.0; 3]);
    /// let bodies = vec![("a".to_string(), vec![FitShape::Primitive(&a)]), ("b".to_string(), vec![FitShape::Primitive(&b)])];
    /// let options = SphereFitOptions { target: SphereFitTarget::TotalSpheres(6), ..Default::default() };
    /// let (model, reports) = RobotSpheres::fit_shapes(&bodies, &options)?;
    /// assert!(model.sphere_count() <= 6 && reports[1].link == "b");
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn fit_shapes(
        bodies: &[(String, Vec<FitShape<'_>>)],
        options: &SphereFitOptions,
    ) -> Result<(RobotSpheres, Vec<LinkSphereReport>), CollisionError> {
        let fits = bodies
            .iter()
            .map(|(_, shapes)| LinkFit::new(shapes, options))
            .collect::<Result<Vec<_>, _>>()?;
        let finished: Vec<_> = match options.target {
            SphereFitTarget::TotalSpheres(n) => {
                let tables: Vec<greedy::Table> = fits.iter().map(LinkFit::count_table).collect();
                let total = |p: f64| {
                    fits.iter()
                        .zip(&tables)
                        .map(|(f, t)| t.cover(&f.samples, p * f.solid.area()).len())
                        .sum()
                };
                let price = super::search_price(n, total);
                fits.iter()
                    .zip(&tables)
                    .map(|(f, t)| f.finish(t, price * f.solid.area(), options.padding))
                    .collect()
            }
            _ => fits.iter().map(|f| f.fit(options)).collect(),
        };
        let mut model = RobotSpheres::default();
        let mut reports = Vec::new();
        for ((name, _), mut fit) in bodies.iter().zip(finished) {
            fit.report.link.clone_from(name);
            reports.push(fit.report);
            model.links.push(LinkSpheres {
                link: name.clone(),
                spheres: fit.spheres,
            });
        }
        Ok((model, reports))
    }

    /// The spheres of `link`, if the model has them.
    ///
    /// ```
    /// let m = reach_collision::RobotSpheres::from_pairs(vec![("a".into(), vec![])]);
    /// assert!(m.link("a").is_some() && m.link("b").is_none());
    /// ```
    pub fn link(&self, link: &str) -> Option<&LinkSpheres> {
        self.links.iter().find(|l| l.link == link)
    }

    /// Number of spheres over all links.
    ///
    /// ```
    /// use nalgebra::Point3;
    /// let m = reach_collision::RobotSpheres::from_pairs(vec![("a".into(), vec![(Point3::origin(), 0.1); 3])]);
    /// assert_eq!(m.sphere_count(), 3);
    /// ```
    pub fn sphere_count(&self) -> usize {
        self.links.iter().map(|l| l.spheres.len()).sum()
    }

    /// The model from `(link, [(centre, radius)])` pairs (what an SRDF reader gives).
    ///
    /// ```
    /// use nalgebra::Point3;
    /// let pairs = vec![("hand".to_string(), vec![(Point3::new(0.0, 0.0, 0.05), 0.04)])];
    /// let m = reach_collision::RobotSpheres::from_pairs(pairs.clone());
    /// assert_eq!(m.to_pairs(), pairs);
    /// ```
    pub fn from_pairs(pairs: Vec<SpherePairs>) -> RobotSpheres {
        RobotSpheres {
            links: pairs
                .into_iter()
                .map(|(link, spheres)| LinkSpheres { link, spheres })
                .collect(),
        }
    }

    /// The model as `(link, [(centre, radius)])` pairs.
    ///
    /// ```
    /// assert!(reach_collision::RobotSpheres::default().to_pairs().is_empty());
    /// ```
    pub fn to_pairs(&self) -> Vec<SpherePairs> {
        self.links
            .iter()
            .map(|l| (l.link.clone(), l.spheres.clone()))
            .collect()
    }

    /// The `<link_sphere_approximation>` elements of an SRDF (MoveIt's form: one
    /// `<sphere center="x y z" radius="r"/>` per sphere), each on its own lines, with
    /// full precision so reading them back gives the same numbers.
    ///
    /// ```
    /// use nalgebra::Point3;
    /// let m = reach_collision::RobotSpheres::from_pairs(vec![("hand".into(), vec![(Point3::new(0.0, 0.0, 0.05), 0.04)])]);
    /// let xml = m.to_srdf_elements();
    /// assert!(xml.contains(r#"<link_sphere_approximation link="hand">"#));
    /// assert!(xml.contains(r#"<sphere center="0 0 0.05" radius="0.04"/>"#));
    /// ```
    pub fn to_srdf_elements(&self) -> String {
        let mut out = String::new();
        for l in &self.links {
            let _ = writeln!(
                out,
                "  <link_sphere_approximation link=\"{}\">",
                xml_escape(&l.link)
            );
            for (c, r) in &l.spheres {
                let _ = writeln!(
                    out,
                    "    <sphere center=\"{} {} {}\" radius=\"{}\"/>",
                    c.x, c.y, c.z, r
                );
            }
            let _ = writeln!(out, "  </link_sphere_approximation>");
        }
        out
    }
}

impl RobotSpheres {
    /// The model as SRDF `<link_sphere_approximation>` entries (to put in an
    /// [`Srdf`](crate::Srdf) and write out with the robot).
    ///
    /// ```
    /// use nalgebra::Point3;
    /// use reach_collision::{RobotSpheres, Srdf};
    /// let m = RobotSpheres::from_pairs(vec![("hand".into(), vec![(Point3::new(0.0, 0.01, 0.05), 0.04)])]);
    /// let srdf = Srdf { sphere_approximations: m.to_srdf(), ..Default::default() };
    /// let back = Srdf::from_str(&srdf.to_xml_string())?;
    /// assert_eq!(RobotSpheres::from_srdf(&back.sphere_approximations), m);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn to_srdf(&self) -> Vec<crate::LinkSphereApproximation> {
        self.links
            .iter()
            .map(|l| crate::LinkSphereApproximation {
                link: l.link.clone(),
                spheres: l
                    .spheres
                    .iter()
                    .map(|(c, r)| crate::SrdfSphere {
                        center: [c.x, c.y, c.z],
                        radius: *r,
                    })
                    .collect(),
            })
            .collect()
    }

    /// The model from SRDF `<link_sphere_approximation>` entries (see
    /// [`RobotSpheres::to_srdf`]).
    pub fn from_srdf(approximations: &[crate::LinkSphereApproximation]) -> RobotSpheres {
        RobotSpheres {
            links: approximations
                .iter()
                .map(|a| LinkSpheres {
                    link: a.link.clone(),
                    spheres: a
                        .spheres
                        .iter()
                        .map(|s| (Point3::from(s.center), s.radius))
                        .collect(),
                })
                .collect(),
        }
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl LinkFit {
    /// The cover for a per-link target.
    pub(super) fn fit(&self, options: &SphereFitOptions) -> super::FittedSpheres {
        match options.target {
            SphereFitTarget::MaxOvershoot(d) => {
                let table = greedy::Table::new(&self.candidates, &self.samples, d);
                self.finish(&table, f64::INFINITY, options.padding)
            }
            SphereFitTarget::Spheres(n) | SphereFitTarget::TotalSpheres(n) => {
                let table = self.count_table();
                let price = super::search_price(n, |p| table.cover(&self.samples, p).len());
                self.finish(&table, price, options.padding)
            }
        }
    }
}
