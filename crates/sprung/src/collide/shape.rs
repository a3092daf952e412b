//! Collider shapes and their signed distance (physics.md §5): infinite plane, sphere,
//! axis-aligned and oriented box, capsule. Geometry is in `f64` whatever the precision.

use glam::{DMat3, DVec3};

use crate::error::{Error, Result, finite3, positive};

/// The solid a collider occupies; particles are kept outside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// The half-space behind a plane through `point` with outward unit `normal`.
    Plane {
        /// A point of the plane, metres.
        point: [f64; 3],
        /// Outward unit normal (the free side).
        normal: [f64; 3],
    },
    /// A ball.
    Sphere {
        /// Centre, metres.
        center: [f64; 3],
        /// Radius, metres.
        radius: f64,
    },
    /// A box with half extents along its axes, rotated by `rotation` (identity: axis-aligned).
    Box {
        /// Centre, metres.
        center: [f64; 3],
        /// Half extents along the box's own axes, metres.
        half_extents: [f64; 3],
        /// Columns are the box's axes in world coordinates (orthonormal).
        rotation: [[f64; 3]; 3],
    },
    /// All points within `radius` of the segment a–b.
    Capsule {
        /// One end of the axis, metres.
        a: [f64; 3],
        /// Other end of the axis, metres.
        b: [f64; 3],
        /// Radius, metres.
        radius: f64,
    },
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl Shape {
    /// The plane through `point` with outward `normal` (normalised here).
    pub fn plane(point: [f64; 3], normal: [f64; 3]) -> Result<Self> {
        finite3("plane point", point)?;
        finite3("plane normal", normal)?;
        let n = DVec3::from(normal);
        if n.length() == 0.0 {
            return Err(Error::invalid(
                "plane normal",
                "must be a non-zero direction",
            ));
        }
        Ok(Shape::Plane {
            point,
            normal: n.normalize().to_array(),
        })
    }

    /// A sphere.
    pub fn sphere(center: [f64; 3], radius: f64) -> Result<Self> {
        finite3("sphere center", center)?;
        positive("sphere radius", radius)?;
        Ok(Shape::Sphere { center, radius })
    }

    /// An axis-aligned box.
    pub fn aabb(center: [f64; 3], half_extents: [f64; 3]) -> Result<Self> {
        Self::oriented_box(center, half_extents, [0.0; 3])
    }

    /// A box rotated by `rotation_deg` = [rx, ry, rz] degrees: about x, then y, then z (world axes).
    pub fn oriented_box(
        center: [f64; 3],
        half_extents: [f64; 3],
        rotation_deg: [f64; 3],
    ) -> Result<Self> {
        finite3("box center", center)?;
        finite3("box rotation", rotation_deg)?;
        for h in half_extents {
            positive("box half_extents", h)?;
        }
        let [rx, ry, rz] = rotation_deg.map(f64::to_radians);
        let m =
            DMat3::from_rotation_z(rz) * DMat3::from_rotation_y(ry) * DMat3::from_rotation_x(rx);
        let rotation = if rotation_deg == [0.0; 3] {
            IDENTITY
        } else {
            m.to_cols_array_2d()
        };
        Ok(Shape::Box {
            center,
            half_extents,
            rotation,
        })
    }

    /// A capsule around the segment a–b.
    pub fn capsule(a: [f64; 3], b: [f64; 3], radius: f64) -> Result<Self> {
        finite3("capsule a", a)?;
        finite3("capsule b", b)?;
        positive("capsule radius", radius)?;
        Ok(Shape::Capsule { a, b, radius })
    }

    /// `plane`, `sphere`, `box` or `capsule`.
    #[must_use]
    pub fn type_name(&self) -> &'static str {
        match self {
            Shape::Plane { .. } => "plane",
            Shape::Sphere { .. } => "sphere",
            Shape::Box { .. } => "box",
            Shape::Capsule { .. } => "capsule",
        }
    }

    /// A ball holding the shape: centre and radius, metres (a plane: its point, radius 0).
    #[must_use]
    pub fn bounding_ball(&self) -> ([f64; 3], f64) {
        match *self {
            Shape::Plane { point, .. } => (point, 0.0),
            Shape::Sphere { center, radius } => (center, radius),
            Shape::Box {
                center,
                half_extents,
                ..
            } => (center, DVec3::from(half_extents).length()),
            Shape::Capsule { a, b, radius } => {
                let (a, b) = (DVec3::from(a), DVec3::from(b));
                (((a + b) * 0.5).to_array(), 0.5 * (b - a).length() + radius)
            }
        }
    }

    /// The same shape moved by `d` metres.
    #[must_use]
    pub fn translated(&self, d: [f64; 3]) -> Shape {
        let add = |p: [f64; 3]| [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
        match *self {
            Shape::Plane { point, normal } => Shape::Plane {
                point: add(point),
                normal,
            },
            Shape::Sphere { center, radius } => Shape::Sphere {
                center: add(center),
                radius,
            },
            Shape::Box {
                center,
                half_extents,
                rotation,
            } => Shape::Box {
                center: add(center),
                half_extents,
                rotation,
            },
            Shape::Capsule { a, b, radius } => Shape::Capsule {
                a: add(a),
                b: add(b),
                radius,
            },
        }
    }

    /// Signed distance from `p` to the surface (negative inside, metres) and the outward
    /// unit normal there, for the shape moved by `offset`.
    #[must_use]
    pub fn distance(&self, p: DVec3, offset: DVec3) -> (f64, DVec3) {
        match *self {
            Shape::Plane { point, normal } => {
                let n = DVec3::from(normal);
                ((p - DVec3::from(point) - offset).dot(n), n)
            }
            Shape::Sphere { center, radius } => ball(p - DVec3::from(center) - offset, radius),
            Shape::Capsule { a, b, radius } => {
                let (a, b) = (DVec3::from(a) + offset, DVec3::from(b) + offset);
                let ab = b - a;
                let len2 = ab.length_squared();
                let s = if len2 > 0.0 {
                    ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                ball(p - (a + ab * s), radius)
            }
            Shape::Box {
                center,
                half_extents,
                rotation,
            } => {
                let r = DMat3::from_cols_array_2d(&rotation);
                let q = r.transpose() * (p - DVec3::from(center) - offset);
                let h = DVec3::from(half_extents);
                let d = q.abs() - h;
                let outside = d.max(DVec3::ZERO);
                if outside.length_squared() > 0.0 {
                    let n_local = DVec3::new(
                        outside.x * q.x.signum(),
                        outside.y * q.y.signum(),
                        outside.z * q.z.signum(),
                    );
                    let len = outside.length();
                    (len, r * (n_local / len))
                } else {
                    // Inside: the nearest face (the largest d); ties go to x, then y, then z.
                    let (axis, depth) = if d.x >= d.y && d.x >= d.z {
                        (0, d.x)
                    } else if d.y >= d.z {
                        (1, d.y)
                    } else {
                        (2, d.z)
                    };
                    let mut n_local = DVec3::ZERO;
                    n_local[axis] = if q[axis] < 0.0 { -1.0 } else { 1.0 };
                    (depth, r * n_local)
                }
            }
        }
    }
}

/// Signed distance and normal of a ball of `radius` centred at the origin, at offset `q`.
fn ball(q: DVec3, radius: f64) -> (f64, DVec3) {
    let len = q.length();
    if len > 0.0 {
        (len - radius, q / len)
    } else {
        (-radius, DVec3::Y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_and_normals() {
        let s = Shape::sphere([0.0; 3], 1.0).unwrap();
        let (d, n) = s.distance(DVec3::new(0.0, 2.0, 0.0), DVec3::ZERO);
        assert_eq!((d, n), (1.0, DVec3::Y));
        let b = Shape::aabb([0.0; 3], [1.0, 2.0, 3.0]).unwrap();
        let (d, n) = b.distance(DVec3::new(0.5, 1.9, 0.0), DVec3::ZERO);
        assert!((d + 0.1).abs() < 1e-12 && n == DVec3::Y, "{d} {n}");
        let (d, _) = b.distance(DVec3::new(2.0, 0.0, 0.0), DVec3::ZERO);
        assert!((d - 1.0).abs() < 1e-12);
        let r = Shape::oriented_box([0.0; 3], [1.0, 1.0, 1.0], [0.0, 0.0, 45.0]).unwrap();
        let (d, _) = r.distance(DVec3::new(2f64.sqrt() + 0.5, 0.0, 0.0), DVec3::ZERO);
        assert!((d - 0.5).abs() < 1e-12, "{d}");
        let c = Shape::capsule([0.0; 3], [0.0, 2.0, 0.0], 0.5).unwrap();
        let (d, n) = c.distance(DVec3::new(1.0, 1.0, 0.0), DVec3::ZERO);
        assert!((d - 0.5).abs() < 1e-12 && n == DVec3::X);
        let p = Shape::plane([0.0, 1.0, 0.0], [0.0, 2.0, 0.0]).unwrap();
        assert_eq!(
            p.distance(DVec3::new(3.0, 0.5, 1.0), DVec3::new(0.0, 1.0, 0.0))
                .0,
            -1.5
        );
    }
}
