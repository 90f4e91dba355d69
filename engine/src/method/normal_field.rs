//! Formula (2): the quadratic normal field over a triangle, and the linear one.
use glam::DVec3;

/// N_ij = (Ni + Nj) / sqrt(2 (1 + Ni.Nj)) = normalize(Ni + Nj).
///
/// Guard: Ni.Nj -> -1 (opposite normals) makes the denominator vanish. Then the midpoint is
/// the face normal made perpendicular to Ni, or the face normal itself (as in the shader).
pub fn midpoint_normal(ni: DVec3, nj: DVec3, face: DVec3) -> DVec3 {
    let s = ni + nj;
    let l2 = s.length_squared();
    if l2 < 1e-12 {
        let p = face - face.dot(ni) * ni;
        let p2 = p.length_squared();
        return if p2 > 1e-12 { p / p2.sqrt() } else { face };
    }
    s / l2.sqrt()
}

/// The six nodes of the quadratic field: vertex normals and midpoint normals
/// (`m[0]` = N12, `m[1]` = N23, `m[2]` = N31).
#[derive(Clone, Copy, Debug)]
pub struct QuadraticField {
    /// Vertex normals N1, N2, N3.
    pub n: [DVec3; 3],
    /// Midpoint normals N12, N23, N31.
    pub m: [DVec3; 3],
}

impl QuadraticField {
    /// The field of vertex normals `n` on a triangle with unit face normal `face` (2).
    pub fn new(n: [DVec3; 3], face: DVec3) -> QuadraticField {
        QuadraticField {
            n,
            m: [
                midpoint_normal(n[0], n[1], face),
                midpoint_normal(n[1], n[2], face),
                midpoint_normal(n[2], n[0], face),
            ],
        }
    }

    /// N(c) of formula (2), not normalised.
    pub fn quadratic(&self, c: DVec3) -> DVec3 {
        let [n1, n2, n3] = self.n;
        let [m12, m23, m31] = self.m;
        n1 * (c.x * (2.0 * c.x - 1.0))
            + n2 * (c.y * (2.0 * c.y - 1.0))
            + n3 * (c.z * (2.0 * c.z - 1.0))
            + 4.0 * (m12 * (c.x * c.y) + m23 * (c.y * c.z) + m31 * (c.z * c.x))
    }

    /// Linear interpolation of the vertex normals, not normalised.
    pub fn linear(&self, c: DVec3) -> DVec3 {
        self.n[0] * c.x + self.n[1] * c.y + self.n[2] * c.z
    }
}

/// Unit normal for shading; guard: a vanishing field falls back to the face normal.
pub fn unit_normal(n: DVec3, face: DVec3) -> DVec3 {
    let l2 = n.length_squared();
    if l2 > 1e-20 {
        n / l2.sqrt()
    } else {
        face
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z).normalize()
    }

    #[test]
    fn passes_through_vertex_and_midpoint_normals() {
        let n = [
            unit(0.1, 0.2, 1.0),
            unit(-0.3, 0.1, 1.0),
            unit(0.2, -0.4, 1.0),
        ];
        let f = QuadraticField::new(n, DVec3::Z);
        for (i, e) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
            assert!((f.quadratic(e) - n[i]).length() < 1e-12);
        }
        let mids = [
            DVec3::new(0.5, 0.5, 0.0),
            DVec3::new(0.0, 0.5, 0.5),
            DVec3::new(0.5, 0.0, 0.5),
        ];
        for (i, c) in mids.into_iter().enumerate() {
            assert!((f.quadratic(c) - f.m[i]).length() < 1e-12);
            assert!((f.m[i].length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn midpoint_formula_matches_its_closed_form() {
        let (a, b) = (unit(1.0, 0.2, 0.3), unit(-0.2, 1.0, 0.5));
        let closed = (a + b) / (2.0 * (1.0 + a.dot(b))).sqrt();
        assert!((midpoint_normal(a, b, DVec3::Z) - closed).length() < 1e-12);
    }

    #[test]
    fn shared_edge_agrees_between_neighbours() {
        // Two triangles sharing the edge (v1, v2) with the same vertex normals there.
        let n1 = unit(0.3, 0.1, 1.0);
        let n2 = unit(-0.2, 0.3, 1.0);
        let a = QuadraticField::new([unit(0.0, 0.5, 1.0), n1, n2], DVec3::Z);
        let b = QuadraticField::new([n2, n1, unit(0.4, -0.5, 1.0)], DVec3::Z);
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            let na = a.quadratic(DVec3::new(0.0, 1.0 - t, t));
            let nb = b.quadratic(DVec3::new(t, 1.0 - t, 0.0));
            assert!((na - nb).length() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn opposite_normals_give_a_finite_unit_midpoint() {
        // Guard test: without the guard this is 0/0 = NaN.
        let m = midpoint_normal(DVec3::X, -DVec3::X, DVec3::new(0.6, 0.0, 0.8));
        assert!(m.is_finite());
        assert!((m.length() - 1.0).abs() < 1e-12);
        assert!(m.dot(DVec3::X).abs() < 1e-12);
        // Face normal parallel to Ni: falls back to the face normal itself.
        let m = midpoint_normal(DVec3::X, -DVec3::X, DVec3::X);
        assert_eq!(m, DVec3::X);
    }

    #[test]
    fn unit_normal_guard() {
        assert_eq!(unit_normal(DVec3::ZERO, DVec3::Y), DVec3::Y);
        assert!((unit_normal(DVec3::new(0.0, 3.0, 4.0), DVec3::Y).length() - 1.0).abs() < 1e-15);
    }
}
