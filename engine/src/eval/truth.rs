//! Ground truth: a supersampled f64 CPU renderer. Per pixel N samples over a pixel filter
//! (the box over the pixel square, in N equal-area strata, jittered; or the disk of the
//! footprint, on the antithetic spiral), each a ray that finds its own triangle and is shaded with formula
//! (1) using the chosen normal field: `linear`, `quadratic` (formula (2)) or `analytic` (the
//! exact normal of a builtin's surface at the sample's interpolated surface parameters).
//! Deterministic (seeded), threaded (rayon), cached on disk by a hash of everything it reads.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat3, DVec2, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{EngineError, Result};
use crate::eval::reference::{scene_triangles, Bvh, ReferenceImage};
use crate::method::footprint::Screen;
use crate::method::normal_field::unit_normal;
use crate::method::pattern::disk_sample;
use crate::method::shading::shade;
use crate::options::{Mode, ShadingOptions};
use crate::render::prepare::{prepare, PreparedScene};
use crate::render::Frame;
use crate::scene::Scene;

choice!(
    /// The pixel filter of the truth.
    Filter {
        /// The pixel square, stratified and jittered.
        Box = "box",
        /// A disk of the footprint's radius, on the antithetic spiral.
        Disk = "disk"
    }
);
choice!(
    /// The normal field of the truth.
    TruthNormals {
        /// Linear interpolation of the vertex normals.
        Linear = "linear",
        /// The quadratic field (2).
        Quadratic = "quadratic",
        /// The exact surface's normal (builtin meshes).
        Analytic = "analytic"
    }
);

/// Largest number of samples per pixel (256 x 256).
pub const MAX_SPP: u32 = 65536;

#[derive(Clone, Debug, Serialize)]
/// How the ground truth is rendered.
pub struct TruthOptions {
    /// N: samples per pixel, 1..=65536 (see `box_strata` for how the box filter places them).
    pub spp: u32,
    /// The pixel filter the samples are spread over.
    pub filter: Filter,
    /// The normals the truth shades with.
    pub normals: TruthNormals,
    /// Jitter inside each stratum (box) or rotate the spiral per pixel (disk).
    pub jitter: bool,
    /// Seed of the jitter (the same seed gives the same image).
    pub seed: u64,
    /// Disk filter radius, pixels.
    pub radius: f64,
}

impl Default for TruthOptions {
    fn default() -> Self {
        TruthOptions {
            spp: 256,
            filter: Filter::Box,
            normals: TruthNormals::Quadratic,
            jitter: true,
            seed: 1,
            radius: 1.0 / std::f64::consts::PI.sqrt(),
        }
    }
}

impl TruthOptions {
    /// Check the options against `scene` (sample count, radius, analytic normals available).
    pub fn validate(&self, scene: &PreparedScene) -> Result<()> {
        if !(1..=MAX_SPP).contains(&self.spp) {
            return Err(EngineError::options(format!(
                "--spp {} is out of range; the samples per pixel must be from 1 to {MAX_SPP}",
                self.spp
            )));
        }
        if !(self.radius.is_finite() && self.radius > 0.0 && self.radius <= 64.0) {
            return Err(EngineError::options(format!(
                "--radius {} must be in (0, 64]",
                self.radius
            )));
        }
        if self.normals == TruthNormals::Analytic {
            if let Some(o) = scene.objects.iter().find(|o| !o.mesh.has_surface()) {
                return Err(EngineError::options(format!(
                    "--truth analytic needs builtin meshes with a known surface; '{}' has none",
                    o.name
                )));
            }
        }
        Ok(())
    }

    /// Where in the pixel the samples of filter `self` lie, relative to the pixel centre.
    fn offsets(&self, pixel: u64) -> Vec<DVec2> {
        let n = self.spp;
        match self.filter {
            Filter::Box => (0..n)
                .map(|i| {
                    let (ja, jb) = if self.jitter {
                        (
                            unit_random(self.seed, pixel, 2 * i as u64),
                            unit_random(self.seed, pixel, 2 * i as u64 + 1),
                        )
                    } else {
                        (0.5, 0.5)
                    };
                    let cell = box_stratum(i, n);
                    cell.min + cell.size * DVec2::new(ja, jb) - DVec2::splat(0.5)
                })
                .collect(),
            Filter::Disk => {
                let rot = if self.jitter {
                    unit_random(self.seed, pixel, u64::MAX) * std::f64::consts::TAU
                } else {
                    0.0
                };
                (0..n)
                    .map(|i| disk_sample(i, n, rot) * self.radius)
                    .collect()
            }
        }
    }
}

/// One stratum of the unit pixel square: `min` is its corner, `size` its extent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Stratum {
    /// The stratum's corner.
    pub min: DVec2,
    /// Its extent.
    pub size: DVec2,
}

/// The stratum of sample `i` of `n` in the box filter: the square is cut into R = round(sqrt n)
/// rows, the first n mod R of them holding floor(n / R) + 1 samples and the rest floor(n / R);
/// each row is as tall as its share of the samples, so every stratum has area exactly 1 / n
/// and the samples keep equal weights. For n = S x S this is the S x S grid (row-major, x
/// fastest); for any other n the strata are as close to square as rows allow (n = 200: 14 rows
/// of 14 or 15, no stratum more than 1.3 times longer than wide; from n = 4 on, at most 2).
pub(crate) fn box_stratum(i: u32, n: u32) -> Stratum {
    // sqrt is exact for perfect squares in f64 (n <= 2^16 here), so S x S gives S rows.
    let rows = ((n as f64).sqrt().round() as u32).clamp(1, n.max(1));
    let (base, long_rows) = (n / rows, n % rows);
    // Samples before row r: r * base + min(r, long_rows).
    let before = |r: u32| r * base + r.min(long_rows);
    // The row holding sample i.
    let r = if i < long_rows * (base + 1) {
        i / (base + 1)
    } else {
        long_rows + (i - long_rows * (base + 1)) / base
    };
    let count = base + (r < long_rows) as u32;
    let column = i - before(r);
    let y0 = before(r) as f64 / n as f64;
    Stratum {
        min: DVec2::new(column as f64 / count as f64, y0),
        size: DVec2::new(1.0 / count as f64, count as f64 / n as f64),
    }
}

/// The scene prepared for a truth render at `size`: its triangles as loaded (`max_subdiv` 0),
/// or after the subdivision pre-pass of that depth, the mesh the footprint pipeline draws
/// with the same `--max-subdiv`. Comparing a method with the truth on its own mesh keeps a
/// change of surface by subdivision out of the method's error.
pub fn prepare_mesh(
    scene: &Scene,
    max_subdiv: u32,
    size: (u32, u32),
) -> Result<Arc<PreparedScene>> {
    // Phong's interpolated pipeline draws the mesh as loaded; the footprint pipeline's default
    // policy runs the pre-pass to `max_subdiv`.
    let mut o = ShadingOptions::new(if max_subdiv == 0 {
        Mode::Phong
    } else {
        Mode::Aniso
    });
    if max_subdiv > 0 {
        o.max_subdiv = max_subdiv;
    }
    prepare(scene, &o, Some(size))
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
    let n = o.spp;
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
                        let ob = &scene.objects[tri.object as usize];
                        // The albedo texture at the hit, bilinear on its full resolution
                        // (the supersampling filters).
                        let m = match (tri.texcoords, &ob.texture) {
                            (Some(tc), Some(tex)) => ob
                                .material
                                .with_albedo(tex.bilinear(tc[0] * c.x + tc[1] * c.y + tc[2] * c.z)),
                            _ => ob.material,
                        };
                        sum += shade(d * t, normal, &m, scene.ambient, &lights);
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
        walk: Default::default(),
        samples: Vec::new(),
        candidates: Default::default(),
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
        // A texture's texels (level 0, what the truth reads) where the object has one; an
        // untextured scene's key is as it was.
        if let Some(tex) = &ob.texture {
            h.bytes(b"texture");
            let l = &tex.levels[0];
            h.bytes(&[l.width.to_le_bytes(), l.height.to_le_bytes()].concat());
            h.bytes(&l.texels.concat());
        }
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
        if let Some(uv) = t.texcoords {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_strata_tile_the_pixel_in_equal_areas() {
        for n in (1u32..=300).chain([1000, 4095, 4096, 65535, 65536]) {
            let cells: Vec<Stratum> = (0..n).map(|i| box_stratum(i, n)).collect();
            let area: f64 = cells.iter().map(|c| c.size.x * c.size.y).sum();
            assert!((area - 1.0).abs() < 1e-9, "n {n}: area {area}");
            for c in &cells {
                assert!(
                    ((c.size.x * c.size.y) * n as f64 - 1.0).abs() < 1e-9,
                    "n {n}"
                );
                assert!(
                    c.min.min_element() >= 0.0 && (c.min + c.size).max_element() <= 1.0 + 1e-12
                );
            }
            // No two strata overlap: the rows are consecutive and each row's cells abut.
            for w in cells.windows(2) {
                let (a, b) = (w[0], w[1]);
                if a.min.y == b.min.y {
                    assert!((a.min.x + a.size.x - b.min.x).abs() < 1e-12, "n {n}");
                } else {
                    assert!((a.min.y + a.size.y - b.min.y).abs() < 1e-12, "n {n}");
                    assert!((a.min.x + a.size.x - 1.0).abs() < 1e-12 && b.min.x == 0.0);
                }
            }
            // As square as rows allow: n = 2 and 3 can do no better than 2 and 3.
            let aspect = cells
                .iter()
                .map(|c| (c.size.x / c.size.y).max(c.size.y / c.size.x))
                .fold(1.0, f64::max);
            let bound = if n >= 4 { 2.0 } else { n as f64 };
            assert!(aspect <= bound + 1e-9, "n {n}: aspect {aspect}");
        }
        // n = S x S is the S x S grid, row-major with x fastest.
        for (i, s) in [(0u32, 16u32), (17, 16), (255, 16), (5, 3)] {
            let c = box_stratum(i, s * s);
            let (a, b) = ((i % s) as f64, (i / s) as f64);
            assert!(
                (c.min - DVec2::new(a, b) / s as f64).length() < 1e-12,
                "{i} of {s}^2"
            );
            assert!((c.size - DVec2::splat(1.0 / s as f64)).length() < 1e-12);
        }
    }
}
