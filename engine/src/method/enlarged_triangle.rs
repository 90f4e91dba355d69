//! Formulas (4) and (5): the enlarged triangle A'B'C' and its adjusted normals.
use glam::DVec3;

/// (4): each side extended by its own length, going round A, B, C:
/// A' = 2A - C, B' = 2B - A, C' = 2C - B.
pub fn enlarged_triangle(p: [DVec3; 3]) -> [DVec3; 3] {
    let [a, b, c] = p;
    [2.0 * a - c, 2.0 * b - a, 2.0 * c - b]
}

/// (5): N_A' = 2 (N_A.N_C) N_A - N_C, N_B' = 2 (N_B.N_A) N_B - N_A, N_C' = 2 (N_C.N_B) N_C - N_B:
/// each the previous vertex's normal reflected about this vertex's normal.
pub fn enlarged_normals(n: [DVec3; 3]) -> [DVec3; 3] {
    let [na, nb, nc] = n;
    [
        2.0 * na.dot(nc) * na - nc,
        2.0 * nb.dot(na) * nb - na,
        2.0 * nc.dot(nb) * nc - nb,
    ]
}

/// Barycentric coordinates over A'B'C' from those over ABC (A = (4,1,2)/7, B = (2,4,1)/7,
/// C = (1,2,4)/7).
pub fn to_enlarged(c: DVec3) -> DVec3 {
    DVec3::new(
        4.0 * c.x + 2.0 * c.y + c.z,
        c.x + 4.0 * c.y + 2.0 * c.z,
        2.0 * c.x + c.y + 4.0 * c.z,
    ) / 7.0
}

/// The subdivision rule's test: some pair of the enlarged normals is more than 90 degrees
/// apart.
pub fn needs_split(n: [DVec3; 3]) -> bool {
    let e = enlarged_normals(n);
    e[0].dot(e[1]) < 0.0 || e[1].dot(e[2]) < 0.0 || e[2].dot(e[0]) < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::normal_field::midpoint_normal;

    fn tri() -> [DVec3; 3] {
        [
            DVec3::new(0.1, 0.2, -1.0),
            DVec3::new(1.3, -0.1, -1.2),
            DVec3::new(0.4, 0.9, -0.8),
        ]
    }

    #[test]
    fn seven_times_the_area() {
        let p = tri();
        let e = enlarged_triangle(p);
        let area = |t: [DVec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).length() * 0.5;
        assert!((area(e) / area(p) - 7.0).abs() < 1e-12);
    }

    #[test]
    fn original_vertices_in_enlarged_coordinates() {
        let p = tri();
        let e = enlarged_triangle(p);
        let expect = [[4.0, 1.0, 2.0], [2.0, 4.0, 1.0], [1.0, 2.0, 4.0]];
        for (i, w) in expect.iter().enumerate() {
            let q = (e[0] * w[0] + e[1] * w[1] + e[2] * w[2]) / 7.0;
            assert!((q - p[i]).length() < 1e-12);
            let basis = [DVec3::X, DVec3::Y, DVec3::Z][i];
            assert!((to_enlarged(basis) - DVec3::from_array(*w) / 7.0).length() < 1e-15);
        }
    }

    #[test]
    fn adjusted_normals_are_unit_twice_the_angle_away_and_midpoints_invert() {
        let n = [
            DVec3::new(0.1, 0.2, 1.0).normalize(),
            DVec3::new(-0.3, 0.1, 1.0).normalize(),
            DVec3::new(0.2, -0.4, 1.0).normalize(),
        ];
        let e = enlarged_normals(n);
        // (vertex, previous vertex): B' from (B, A), C' from (C, B), A' from (A, C).
        for (i, prev) in [(0usize, 2usize), (1, 0), (2, 1)] {
            assert!((e[i].length() - 1.0).abs() < 1e-12);
            let a_prev = n[i].dot(n[prev]).clamp(-1.0, 1.0).acos();
            let a_new = e[i].dot(n[prev]).clamp(-1.0, 1.0).acos();
            assert!((a_new - 2.0 * a_prev).abs() < 1e-9);
            // The vertex normal is the spherical midpoint of its neighbours on the extended side.
            assert!((midpoint_normal(n[prev], e[i], DVec3::Z) - n[i]).length() < 1e-12);
        }
    }

    #[test]
    fn split_rule() {
        let flat = [DVec3::Z; 3];
        assert!(!needs_split(flat));
        // Cube corner normals: 70.5 degrees apart, enlarged pairs far beyond 90.
        let s = 1.0 / 3f64.sqrt();
        let cube = [
            DVec3::new(s, s, s),
            DVec3::new(-s, s, s),
            DVec3::new(-s, -s, s),
        ];
        assert!(needs_split(cube));
    }
}
