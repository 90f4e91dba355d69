//! Ground truth: a supersampled f64 CPU renderer. Per pixel S x S samples over a pixel filter
//! (the box over the pixel square, stratified and jittered; or the disk of the footprint, on
//! the antithetic spiral), each a ray that finds its own triangle and is shaded with formula
//! (1) using the chosen normal field: `linear`, `quadratic` (formula (2)) or `analytic` (the
//! exact normal of a builtin's surface at the sample's interpolated surface parameters).
//! Deterministic (seeded), threaded (rayon), cached on disk by a hash of everything it reads.
use std::path::{Path, PathBuf};

use glam::{DMat3, DVec2, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{EngineError, Result};
use crate::method::footprint::Screen;
use crate::method::normal_field::unit_normal;
use crate::method::pattern::disk_sample;
use crate::prepare::PreparedScene;
use crate::reference::{scene_triangles, Bvh, ReferenceImage};
use crate::renderer::Frame;
use crate::shading::shade;

choice!(
    /// The pixel filter of the truth.
    Filter { Box = "box", Disk = "disk" }
);
choice!(
    /// The normal field of the truth.
    TruthNormals { Linear = "linear", Quadratic = "quadratic", Analytic = "analytic" }
);

/// Largest S (S x S samples per pixel).
pub const MAX_SPP_SIDE: u32 = 64;

#[derive(Clone, Debug, Serialize)]
pub struct TruthOptions {
    /// S: S x S samples per pixel.
    pub spp_side: u32,
    pub filter: Filter,
    pub normals: TruthNormals,
    /// Jitter inside each stratum (box) or rotate the spiral per pixel (disk).
    pub jitter: bool,
    pub seed: u64,
    /// Disk filter radius, pixels.
    pub radius: f64,
}

impl Default for TruthOptions {
    fn default() -> Self {
        TruthOptions {
            spp_side: 16,
            filter: Filter::Box,
            normals: TruthNormals::Quadratic,
            jitter: true,
            seed: 1,
            radius: 1.0 / std::f64::consts::PI.sqrt(),
        }
    }
}

impl TruthOptions {
    pub fn validate(&self, scene: &PreparedScene) -> Result<()> {
        if !(1..=MAX_SPP_SIDE).contains(&self.spp_side) {
            return Err(EngineError::Options(format!(
                "--spp {} is out of range; S must be from 1 to {MAX_SPP_SIDE} (S x S samples per pixel)",
                self.spp_side
            )));
        }
        if !(self.radius.is_finite() && self.radius > 0.0 && self.radius <= 64.0) {
            return Err(EngineError::Options(format!(
                "--radius {} must be in (0, 64]",
                self.radius
            )));
        }
        if self.normals == TruthNormals::Analytic {
            if let Some(o) = scene.objects.iter().find(|o| !o.mesh.has_surface()) {
                return Err(EngineError::Options(format!(
                    "--truth analytic needs builtin meshes with a known surface; '{}' has none",
                    o.name
                )));
            }
        }
        Ok(())
    }

    /// Where in the pixel the samples of filter `self` lie, relative to the pixel centre.
    fn offsets(&self, pixel: u64) -> Vec<DVec2> {
        let s = self.spp_side;
        match self.filter {
            Filter::Box => (0..s * s)
                .map(|i| {
                    let (a, b) = (i % s, i / s);
                    let (ja, jb) = if self.jitter {
                        (
                            unit_random(self.seed, pixel, 2 * i as u64),
                            unit_random(self.seed, pixel, 2 * i as u64 + 1),
                        )
                    } else {
                        (0.5, 0.5)
                    };
                    DVec2::new(
                        (a as f64 + ja) / s as f64 - 0.5,
                        (b as f64 + jb) / s as f64 - 0.5,
                    )
                })
                .collect(),
            Filter::Disk => {
                let rot = if self.jitter {
                    unit_random(self.seed, pixel, u64::MAX) * std::f64::consts::TAU
                } else {
                    0.0
                };
                (0..s * s)
                    .map(|i| disk_sample(i, s * s, rot) * self.radius)
                    .collect()
            }
        }
    }
}

/// A deterministic uniform number in [0, 1) from (seed, pixel, index) (splitmix64).
fn unit_random(seed: u64, pixel: u64, index: u64) -> f64 {
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(pixel.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(index.wrapping_mul(0x94D0_49BB_1331_11EB));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Render the truth. `progress` shows a bar on a terminal for long renders.
pub fn render(scene: &PreparedScene, o: &TruthOptions, progress: bool) -> Result<ReferenceImage> {
    o.validate(scene)?;
    let (w, h) = (scene.width, scene.height);
    let tris = scene_triangles(scene);
    let bvh = Bvh::build(&tris);
    let lights = scene.view_lights();
    let screen = Screen::of(&scene.camera, w, h);
    let normal_mats: Vec<DMat3> = scene
        .objects
        .iter()
        .map(|ob| {
            DMat3::from_mat4(scene.view * ob.transform)
                .inverse()
                .transpose()
        })
        .collect();
    let n = o.spp_side * o.spp_side;
    let bar = (progress && (w as u64 * h as u64 * n as u64) > 20_000_000).then(|| {
        let b = indicatif::ProgressBar::new(h as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("truth {bar:40} {pos}/{len} rows, {eta} left")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let rows: Vec<Vec<[f32; 4]>> = (0..h)
        .into_par_iter()
        .map(|y| {
            let row = (0..w)
                .map(|x| {
                    let pixel = y as u64 * w as u64 + x as u64;
                    let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    let mut sum = DVec3::ZERO;
                    let mut hits = 0u32;
                    for off in o.offsets(pixel) {
                        let d = screen.ray(centre + off);
                        let Some((ti, t, c)) = bvh.intersect(
                            &tris,
                            DVec3::ZERO,
                            d,
                            scene.camera.near,
                            scene.camera.far,
                        ) else {
                            continue;
                        };
                        let tri = &tris[ti as usize];
                        let field = &tri.prepared.field;
                        let normal = match (o.normals, tri.uv) {
                            (TruthNormals::Linear, _) => field.linear(c),
                            (TruthNormals::Quadratic, _) => field.quadratic(c),
                            (TruthNormals::Analytic, Some(uv)) => {
                                let p = uv[0] * c.x + uv[1] * c.y + uv[2] * c.z;
                                let ob = &scene.objects[tri.object as usize];
                                let surface = ob.mesh.surface.as_ref();
                                let n_obj = surface.map_or(field.quadratic(c), |s| s.normal(p));
                                normal_mats[tri.object as usize] * n_obj
                            }
                            (TruthNormals::Analytic, None) => field.quadratic(c),
                        };
                        let normal = unit_normal(normal, tri.prepared.face);
                        let m = &scene.objects[tri.object as usize].material;
                        sum += shade(d * t, normal, m, scene.ambient, &lights);
                        hits += 1;
                    }
                    let v = sum / n as f64;
                    [v.x as f32, v.y as f32, v.z as f32, hits as f32 / n as f32]
                })
                .collect();
            if let Some(b) = &bar {
                b.inc(1);
            }
            row
        })
        .collect();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(ReferenceImage {
        width: w,
        height: h,
        radiance: rows.into_iter().flatten().collect(),
        edge_distance_px: Vec::new(),
    })
}

/// FNV-1a, 64 bit: a stable hash for cache keys.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x0000_0100_0000_01B3);
        }
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
}

/// The cache key of a truth render: everything the image depends on.
pub fn cache_key(scene: &PreparedScene, o: &TruthOptions) -> String {
    let mut h = Fnv::new();
    h.bytes(b"anisophong-truth-v1");
    h.bytes(format!("{o:?}|{}x{}", scene.width, scene.height).as_bytes());
    let c = &scene.camera;
    h.f64s(&[c.fov_y_deg, c.near, c.far]);
    h.f64s(&scene.ambient.to_array());
    for l in scene.view_lights() {
        h.bytes(format!("{l:?}").as_bytes());
    }
    for ob in &scene.objects {
        let m = &ob.material;
        h.f64s(&[
            m.ka.x,
            m.ka.y,
            m.ka.z,
            m.kd.x,
            m.kd.y,
            m.kd.z,
            m.ks.x,
            m.ks.y,
            m.ks.z,
            m.shininess,
        ]);
        h.bytes(format!("{:?}", ob.mesh.surface).as_bytes());
    }
    for t in scene_triangles(scene) {
        for p in t.prepared.p.iter().chain(&t.normals) {
            h.f64s(&p.to_array());
        }
        if let Some(uv) = t.uv {
            for p in uv {
                h.f64s(&p.to_array());
            }
        }
        h.bytes(&t.object.to_le_bytes());
    }
    format!("{:016x}", h.0)
}

/// Render the truth, or read it from `dir` if a render with the same key is there (an EXR
/// whose alpha is coverage). Returns the image and whether it came from the cache.
pub fn cached(
    scene: &PreparedScene,
    o: &TruthOptions,
    dir: &Path,
    progress: bool,
) -> Result<(Frame, bool)> {
    let path: PathBuf = dir.join(format!("truth-{}.exr", cache_key(scene, o)));
    if let Ok(frame) = crate::output::read_exr(&path) {
        if frame.width == scene.width && frame.height == scene.height {
            return Ok((frame, true));
        }
    }
    let img = render(scene, o, progress)?;
    let frame = Frame {
        width: img.width,
        height: img.height,
        radiance: img.radiance,
    };
    std::fs::create_dir_all(dir).map_err(|e| EngineError::io(dir, e))?;
    crate::output::write_exr(&frame, &path)?;
    Ok((frame, false))
}
