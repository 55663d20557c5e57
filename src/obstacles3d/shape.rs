//! The closed set of 3-D obstacle shapes.

use super::{Cuboid, Cylinder, Prism, Projection3, Sphere, P3};
use crate::error::Result;
use crate::obstacles::{Shape, P2};

/// One 3-D obstacle (SPEC "Three dimensions": `kind = "sphere" | "cuboid" |
/// "cylinder" | "prism"`).
#[derive(Debug, Clone)]
pub enum Shape3 {
    /// A ball (parry `Ball`).
    Sphere(Sphere),
    /// A box turned about the vertical (parry `Cuboid`).
    Cuboid(Cuboid),
    /// A vertical cylinder between a floor and a ceiling (parry `Cylinder`).
    Cylinder(Cylinder),
    /// A 2-D shape between a floor and a ceiling (closed form).
    Prism(Prism),
}

impl Shape3 {
    /// A [`Sphere`]: `center` and `radius > 0` (keys `center`, `radius`).
    pub fn sphere(center: P3, radius: f64) -> Result<Self> {
        Sphere::new(center, radius).map(Shape3::Sphere)
    }

    /// A [`Cuboid`]: `center`, `half_extents > 0` and `yaw` (rad) about the vertical.
    pub fn cuboid(center: P3, half_extents: P3, yaw: f64) -> Result<Self> {
        Cuboid::new(center, half_extents, yaw).map(Shape3::Cuboid)
    }

    /// A [`Cylinder`] on the vertical through `axis`, `radius > 0`, from `floor` to
    /// `ceiling > floor`.
    pub fn cylinder(axis: P2, radius: f64, floor: f64, ceiling: f64) -> Result<Self> {
        Cylinder::new(axis, radius, floor, ceiling).map(Shape3::Cylinder)
    }

    /// A [`Prism`]: the 2-D `footprint` from `floor` to `ceiling > floor`.
    pub fn prism(footprint: Shape, floor: f64, ceiling: f64) -> Result<Self> {
        Prism::new(footprint, floor, ceiling).map(Shape3::Prism)
    }

    /// Exact nearest boundary point, distance ρ (eq. 32), inside flag and outward
    /// normal for `p`.
    pub fn project(&self, p: P3) -> Projection3 {
        match self {
            Shape3::Sphere(s) => s.project(p),
            Shape3::Cuboid(s) => s.project(p),
            Shape3::Cylinder(s) => s.project(p),
            Shape3::Prism(s) => s.project(p),
        }
    }

    /// ρ: the distance from `p` to the solid, 0 on or inside it.
    pub fn distance(&self, p: P3) -> f64 {
        self.project(p).distance
    }

    /// The signed distance: ρ outside, and on or inside minus the depth, the distance
    /// from `p` to the nearest point of the boundary surface (so a point 70 ft inside
    /// reads −70 ft). Exact like the projection, and 1-Lipschitz in `p`.
    pub fn signed_distance(&self, p: P3) -> f64 {
        self.project(p).signed_distance(p)
    }

    /// Whether `p` is on or inside the (closed) solid; the same as
    /// `signed_distance(p) <= 0`.
    pub fn contains(&self, p: P3) -> bool {
        self.project(p).inside
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn aabb(&self) -> (P3, P3) {
        match self {
            Shape3::Sphere(s) => s.aabb(),
            Shape3::Cuboid(s) => s.aabb(),
            Shape3::Cylinder(s) => s.aabb(),
            Shape3::Prism(s) => s.aabb(),
        }
    }

    /// A reference centre: the sphere's and the cuboid's centre, the mid-point of the
    /// cylinder's axis, and the footprint's [`Shape::center`] at mid-height for a prism.
    pub fn center(&self) -> P3 {
        match self {
            Shape3::Sphere(s) => s.center(),
            Shape3::Cuboid(s) => s.center(),
            Shape3::Cylinder(s) => s.center(),
            Shape3::Prism(s) => {
                let c = s.footprint().center();
                [c[0], c[1], 0.5 * s.floor() + 0.5 * s.ceiling()]
            }
        }
    }
}
