//! The albedo texture at a sample, in f64: the texture coordinates at its barycentric
//! coordinates, their screen-space gradients over the sample's share of the footprint, and a
//! trilinear fetch with Vulkan's level of detail. Twin of `textured_at` in
//! shaders/include/footprint_shading.glsl and `albedo` in shaders/include/texture.glsl, with
//! `--texture-filter trilinear` (an anisotropic filter is the device's own: the twin has none).
use std::sync::Arc;

use glam::{DVec2, DVec3};

use super::footprint::{barycentric_jacobian, plane_jacobian, Screen};
use super::pixel::PreparedTriangle;
use crate::scene::texture::Texture;
use crate::scene::Material;

/// The textures of a scene's objects and the texture coordinates of its triangles, indexed as
/// the twin's scene triangles are.
#[derive(Clone, Debug, Default)]
pub struct SceneAlbedo {
    /// Each object's texture (None: untextured).
    pub textures: Vec<Option<Arc<Texture>>>,
    /// Each scene triangle's corners' texture coordinates (None: its object is untextured).
    pub uvs: Vec<Option<[DVec2; 3]>>,
}

/// The share of the footprint of one of `k` samples over the disk of `radius` pixels, in pixel
/// widths: the side of a square of the disk's area over k (1 for the pixel centre alone).
pub fn share(radius: f64, k: u32) -> f64 {
    if k > 1 {
        radius * (std::f64::consts::PI / k as f64).sqrt()
    } else {
        1.0
    }
}

impl SceneAlbedo {
    /// `m` with kd and ka times the albedo at the sample `at` (as `textured_at`), `m` itself
    /// where its object is untextured.
    pub fn apply(&self, m: &Material, at: SampleAt<'_>, screen: &Screen) -> Material {
        self.albedo(at, screen).map_or(*m, |a| m.with_albedo(a))
    }

    /// The albedo at `at` (None where its object is untextured).
    pub fn albedo(&self, at: SampleAt<'_>, screen: &Screen) -> Option<DVec3> {
        let SampleAt {
            object,
            triangle: t,
            tri,
            c,
            p,
            s,
            share,
        } = at;
        let (Some(Some(texture)), Some(Some(uv))) =
            (self.textures.get(object as usize), self.uvs.get(t as usize))
        else {
            return None;
        };
        let uv_at = uv[0] * c.x + uv[1] * c.y + uv[2] * c.z;
        // The plane's Jacobian along the sample's ray (plane_jacobian's t is -p.z: the view
        // ray of s has z = -1), through the triangle's barycentric gradients.
        let dp = plane_jacobian(screen, s, p, tri.face);
        let [a, b, cc] = tri.p;
        let dc = barycentric_jacobian(dp, a, b, cc);
        let grad = |d: DVec3| (uv[0] * d.x + uv[1] * d.y + uv[2] * d.z) * share;
        let (gx, gy) = (grad(dc[0]), grad(dc[1]));
        // As the shader: a triangle without a plane (NaN gradients) fetches the finest level.
        let (gx, gy) = if (gx + gy).is_nan() {
            (DVec2::ZERO, DVec2::ZERO)
        } else {
            (gx, gy)
        };
        Some(texture.trilinear(uv_at, gx, gy))
    }
}

/// Where a sample is shaded: its object, its scene triangle (`tri`), its coordinates `c` and
/// view-space point `p` there, its screen point `s`, and its share of the footprint in pixel
/// widths ([`share`]).
#[derive(Clone, Copy, Debug)]
pub struct SampleAt<'a> {
    /// The object.
    pub object: u32,
    /// The scene triangle.
    pub triangle: u32,
    /// Its prepared form (view space).
    pub tri: &'a PreparedTriangle,
    /// The coordinates on it.
    pub c: DVec3,
    /// The view-space point.
    pub p: DVec3,
    /// The screen point.
    pub s: DVec2,
    /// The share of the footprint, pixel widths.
    pub share: f64,
}
