//! Barycentric coordinates and the inside test (3), in two forms: signed (robust) and the
//! paper's "accelerated" side-length form. Generic over f32 and f64 so that the stability
//! sweeps can run each form in the GPU's precision against the f64 answer.
use glam::DVec3;

/// Signed coordinates of P (in the plane of A, B, C), each linear in P:
/// c_i = n.((Pj - P) x (Pk - P)) / |n|^2 with n = (B - A) x (C - A).
pub fn signed(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let n = (b - a).cross(c - a);
    let inv = 1.0 / n.length_squared();
    DVec3::new(
        n.dot((b - p).cross(c - p)),
        n.dot((c - p).cross(a - p)),
        n.dot((a - p).cross(b - p)),
    ) * inv
}

/// The paper's coordinate of the vertex opposite sub-triangle (P, Pj, Pk), from side lengths:
/// sqrt(tau (a^2 b^2 - (a^2 + b^2 - c^2)^2 / 4)), tau = 1 / (2 area(ABC))^2. Unsigned.
///
/// Guard: the bracket cancels catastrophically when P nears the edge PjPk and can go slightly
/// negative in floating point; it is clamped at 0.
pub fn paper_coordinate(p: DVec3, pj: DVec3, pk: DVec3, tau: f64) -> f64 {
    let a2 = (p - pj).length_squared();
    let b2 = (p - pk).length_squared();
    let c2 = (pj - pk).length_squared();
    let t = a2 + b2 - c2;
    ((a2 * b2 - 0.25 * t * t).max(0.0) * tau).sqrt()
}

/// Barycentric coordinates of `p` in triangle (a, b, c) as the paper writes them (3).
pub fn paper(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let tau = 1.0 / (b - a).cross(c - a).length_squared();
    DVec3::new(
        paper_coordinate(p, b, c, tau),
        paper_coordinate(p, c, a, tau),
        paper_coordinate(p, a, b, tau),
    )
}

/// min(c) >= -eps.
pub fn inside_robust(c: DVec3, eps: f64) -> bool {
    c.min_element() >= -eps
}

/// (3): c1 + c2 + c3 > 1 + eps means outside.
pub fn inside_paper(c: DVec3, eps: f64) -> bool {
    c.x + c.y + c.z <= 1.0 + eps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_agree_inside_and_differ_outside() {
        let (a, b, c) = (
            DVec3::new(0.0, 0.0, -1.0),
            DVec3::new(2.0, 0.1, -1.0),
            DVec3::new(0.3, 1.5, -1.2),
        );
        let p = a * 0.2 + b * 0.3 + c * 0.5;
        let s = signed(p, a, b, c);
        let q = paper(p, a, b, c);
        assert!((s - DVec3::new(0.2, 0.3, 0.5)).length() < 1e-12);
        assert!((s - q).length() < 1e-7);
        assert!(inside_robust(s, 0.0) && inside_paper(q, 1e-9));
        let out = a * -0.2 + b * 0.7 + c * 0.5;
        assert!(!inside_robust(signed(out, a, b, c), 1e-9));
        assert!(!inside_paper(paper(out, a, b, c), 1e-9));
    }

    #[test]
    fn paper_guard_keeps_the_root_real_on_an_edge() {
        // P exactly on edge BC: the sub-triangle is flat; without the clamp the bracket can
        // come out as a tiny negative and the root as NaN.
        let (a, b, c) = (
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1e4, 0.0, 0.0),
            DVec3::new(0.0, 1e-3, 0.0),
        );
        let p = b * 0.37 + c * 0.63;
        let q = paper(p, a, b, c);
        assert!(q.is_finite(), "{q:?}");
    }
}
