//! Level sets of collision shapes: signed distance phi (negative inside, zero on the
//! surface) with its gradient and a fast projection to the surface (METHOD.md
//! section 4): p <- p - phi(p) grad phi(p) / |grad phi|^2, repeated until |phi| is small.
//!
//! Shapes are in their own frame, with URDF's conventions: a box by its full size, a
//! cylinder and a capsule along z (length of the cylindrical part), a sphere by radius.

/// A point or direction in a shape's frame (f64: samples must lie within 1e-3 r).
pub type P3 = nalgebra::Vector3<f64>;

/// A signed distance function with bounds.
pub trait LevelSet: Send + Sync {
    /// Signed distance (or a function with the same zero set and |grad| near 1).
    fn phi(&self, p: &P3) -> f64;

    /// Gradient of phi; central differences unless a shape knows better.
    fn grad(&self, p: &P3) -> P3 {
        let (lo, hi) = self.bounds();
        let e = 1e-7 * (hi - lo).norm().max(1e-9);
        let d = |a: usize| {
            let mut u = P3::zeros();
            u[a] = e;
            (self.phi(&(p + u)) - self.phi(&(p - u))) / (2.0 * e)
        };
        P3::new(d(0), d(1), d(2))
    }

    /// Axis-aligned box holding the zero set.
    fn bounds(&self) -> (P3, P3);

    /// Projects `p` onto the zero set; `None` where the iteration does not converge to
    /// within `tol` (on a medial axis, where the gradient vanishes).
    fn project(&self, mut p: P3, tol: f64) -> Option<P3> {
        for _ in 0..64 {
            let f = self.phi(&p);
            if f.abs() <= tol {
                return Some(p);
            }
            let g = self.grad(&p);
            let g2 = g.norm_squared();
            if !(g2 > 1e-12) {
                return None;
            }
            p -= g * (f / g2);
        }
        None
    }
}

/// A collision primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    /// Full extents along x, y, z.
    Box {
        size: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
    /// Along z; `length` is the full height.
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// Along z; `length` is the cylindrical part, caps of `radius` beyond it.
    Capsule {
        radius: f64,
        length: f64,
    },
}

impl Primitive {
    /// Area of the surface.
    pub fn area(&self) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Primitive::Box { size: [a, b, c] } => 2.0 * (a * b + b * c + c * a),
            Primitive::Sphere { radius } => 4.0 * PI * radius * radius,
            Primitive::Cylinder { radius, length } => 2.0 * PI * radius * (length + radius),
            Primitive::Capsule { radius, length } => 2.0 * PI * radius * length + 4.0 * PI * radius * radius,
        }
    }

    /// Enclosed volume.
    pub fn volume(&self) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Primitive::Box { size: [a, b, c] } => a * b * c,
            Primitive::Sphere { radius } => 4.0 / 3.0 * PI * radius.powi(3),
            Primitive::Cylinder { radius, length } => PI * radius * radius * length,
            Primitive::Capsule { radius, length } => PI * radius * radius * length + 4.0 / 3.0 * PI * radius.powi(3),
        }
    }
}

impl LevelSet for Primitive {
    fn phi(&self, p: &P3) -> f64 {
        match *self {
            Primitive::Box { size } => {
                let q = P3::new(p.x.abs() - size[0] / 2.0, p.y.abs() - size[1] / 2.0, p.z.abs() - size[2] / 2.0);
                let outside = P3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0)).norm();
                outside + q.x.max(q.y).max(q.z).min(0.0)
            }
            Primitive::Sphere { radius } => p.norm() - radius,
            Primitive::Cylinder { radius, length } => {
                let dr = (p.x * p.x + p.y * p.y).sqrt() - radius;
                let dz = p.z.abs() - length / 2.0;
                dr.max(dz).min(0.0) + (dr.max(0.0).powi(2) + dz.max(0.0).powi(2)).sqrt()
            }
            Primitive::Capsule { radius, length } => {
                let z = p.z.clamp(-length / 2.0, length / 2.0);
                (p - P3::new(0.0, 0.0, z)).norm() - radius
            }
        }
    }

    fn grad(&self, p: &P3) -> P3 {
        match *self {
            Primitive::Sphere { .. } | Primitive::Capsule { .. } => {
                let c = match *self {
                    Primitive::Capsule { length, .. } => P3::new(0.0, 0.0, p.z.clamp(-length / 2.0, length / 2.0)),
                    _ => P3::zeros(),
                };
                let d = p - c;
                let n = d.norm();
                if n > 0.0 {
                    d / n
                } else {
                    P3::z()
                }
            }
            Primitive::Box { size } => {
                let s = |x: f64| if x < 0.0 { -1.0 } else { 1.0 };
                let q = P3::new(p.x.abs() - size[0] / 2.0, p.y.abs() - size[1] / 2.0, p.z.abs() - size[2] / 2.0);
                let out = P3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0));
                let n = out.norm();
                if n > 0.0 {
                    P3::new(s(p.x) * out.x, s(p.y) * out.y, s(p.z) * out.z) / n
                } else {
                    let a = if q.x >= q.y && q.x >= q.z {
                        0
                    } else if q.y >= q.z {
                        1
                    } else {
                        2
                    };
                    let mut g = P3::zeros();
                    g[a] = s(p[a]);
                    g
                }
            }
            Primitive::Cylinder { .. } => {
                // Central differences serve the rims; the shape is cheap.
                let e = 1e-9;
                let d = |a: usize| {
                    let mut u = P3::zeros();
                    u[a] = e;
                    (self.phi(&(p + u)) - self.phi(&(p - u))) / (2.0 * e)
                };
                P3::new(d(0), d(1), d(2))
            }
        }
    }

    fn bounds(&self) -> (P3, P3) {
        let h = match *self {
            Primitive::Box { size } => P3::new(size[0], size[1], size[2]) / 2.0,
            Primitive::Sphere { radius } => P3::repeat(radius),
            Primitive::Cylinder { radius, length } => P3::new(radius, radius, length / 2.0),
            Primitive::Capsule { radius, length } => P3::new(radius, radius, length / 2.0 + radius),
        };
        (-h, h)
    }
}

/// The level set phi - iso of another: its zero set is the iso-surface phi = iso (an
/// inward offset for iso < 0).
pub struct Offset<'a> {
    pub base: &'a dyn LevelSet,
    pub iso: f64,
}

impl LevelSet for Offset<'_> {
    fn phi(&self, p: &P3) -> f64 {
        self.base.phi(p) - self.iso
    }
    fn grad(&self, p: &P3) -> P3 {
        self.base.grad(p)
    }
    fn bounds(&self) -> (P3, P3) {
        let (lo, hi) = self.base.bounds();
        let m = P3::repeat(self.iso.max(0.0));
        (lo - m, hi + m)
    }
}

/// A flat square patch of side 2 `half` in the plane z = 0, centred on the origin: an
/// unsigned distance whose zero set is the patch (used to sample a piece of flat wall).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatPatch {
    pub half: f64,
}

impl LevelSet for FlatPatch {
    fn phi(&self, p: &P3) -> f64 {
        let dx = (p.x.abs() - self.half).max(0.0);
        let dy = (p.y.abs() - self.half).max(0.0);
        (dx * dx + dy * dy + p.z * p.z).sqrt()
    }
    fn grad(&self, p: &P3) -> P3 {
        let d = P3::new(
            p.x.signum() * (p.x.abs() - self.half).max(0.0),
            p.y.signum() * (p.y.abs() - self.half).max(0.0),
            p.z,
        );
        let n = d.norm();
        if n > 0.0 {
            d / n
        } else {
            P3::z()
        }
    }
    fn bounds(&self) -> (P3, P3) {
        (P3::new(-self.half, -self.half, 0.0), P3::new(self.half, self.half, 0.0))
    }
}
