//! The exact surfaces that builtin meshes tessellate, for the analytic ground truth. Both the
//! mesh (which may carry one) and the builtins (which make them) depend on this, not on each
//! other.
use std::f64::consts::{PI, TAU};

use glam::{DVec2, DVec3};

/// The exact surface a builtin mesh tessellates, for the analytic ground truth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    /// Unit normal = the direction from the centre.
    Sphere,
    /// A torus about the y axis.
    Torus {
        /// Radius of the centre circle.
        major: f64,
        /// Radius of the tube.
        minor: f64,
    },
    /// y = amplitude sin(k (z + size)) over x, z in [-size, size].
    Wavy {
        /// Half-width of the square.
        size: f64,
        /// Ripple height.
        amplitude: f64,
        /// Ripple wave number.
        k: f64,
    },
}

impl Surface {
    /// The exact unit normal (object space) at surface parameters (u, v).
    pub fn normal(&self, uv: DVec2) -> DVec3 {
        match *self {
            Surface::Sphere => {
                let (phi, theta) = (uv.x * TAU, uv.y * PI);
                DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                )
            }
            Surface::Torus { .. } => {
                let (a, b) = (uv.x * TAU, uv.y * TAU);
                DVec3::new(b.cos() * a.cos(), b.sin(), -b.cos() * a.sin())
            }
            Surface::Wavy { size, amplitude, k } => {
                let z = size - 2.0 * size * uv.y;
                let dydz = amplitude * k * (k * (z + size)).cos();
                DVec3::new(0.0, 1.0, -dydz).normalize()
            }
        }
    }
}
