//! Triangle meshes: OBJ loading (tobj), vertex normals the paper's way, and validation.
use std::path::Path;

use glam::{DVec2, DVec3};

use super::input::clip;
use super::obj_parts::{ObjFile, ObjMaterial, ObjPart};
use crate::error::{EngineError, Result};

/// An indexed triangle mesh. `position_ids` names the geometric position each vertex stands
/// on, so that vertices split only by their normals (seams) still count as one point for
/// watertightness and normal averaging.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertex positions (object space).
    pub positions: Vec<DVec3>,
    /// Unit vertex normals, one per vertex.
    pub normals: Vec<DVec3>,
    /// Each vertex's position index in the file (vertices that share a position share it).
    pub position_ids: Vec<u32>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub indices: Vec<[u32; 3]>,
    /// Per-vertex surface parameters (u, v) of a builtin's analytic surface; empty otherwise.
    pub params: Vec<DVec2>,
    /// Per-vertex texture coordinates (an OBJ file's `vt`, glTF's `TEXCOORD_0`), origin at the
    /// image's top left, v down (scene/texture.rs); empty where the file has none.
    pub texcoords: Vec<DVec2>,
    /// The analytic surface the mesh tessellates, if known.
    pub surface: Option<super::surface::Surface>,
}

/// How tobj reads an OBJ file: polygons triangulated (fans), each attribute indexed by itself
/// (positions shared between faces), points and lines dropped.
const OBJ_OPTIONS: tobj::LoadOptions = tobj::LoadOptions {
    triangulate: true,
    single_index: false,
    ignore_points: true,
    ignore_lines: true,
};

/// Upper bound on what a mesh may hold (vertices or triangles), checked before allocating.
pub const MAX_ELEMENTS: usize = 1 << 26;

impl Mesh {
    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Whether the exact surface normal can be evaluated (analytic truth).
    pub fn has_surface(&self) -> bool {
        self.surface.is_some() && self.params.len() == self.positions.len()
    }

    /// Area-weighted vertex normals: each vertex gets the sum of the (unnormalised, so
    /// area-weighted) face normals of the triangles around its position, normalised. This is
    /// the paper's "average of the normals of the adjacent faces", weighted by area so that a
    /// finely tessellated side does not outvote a large face.
    pub fn compute_normals(&mut self) {
        let ids = self
            .position_ids
            .iter()
            .map(|&i| i as usize)
            .max()
            .map_or(0, |m| m + 1);
        let mut sums = vec![DVec3::ZERO; ids];
        for t in &self.indices {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let n = (b - a).cross(c - a);
            for &v in t {
                sums[self.position_ids[v as usize] as usize] += n;
            }
        }
        self.normals = self
            .position_ids
            .iter()
            .map(|&id| sums[id as usize].try_normalize().unwrap_or(DVec3::Z))
            .collect();
    }

    /// Load an OBJ file. Quads and polygons are triangulated (fans); positions are shared
    /// between faces; `vn` normals are used (renormalised) where every face vertex has one,
    /// otherwise all normals are computed with [`Mesh::compute_normals`].
    pub fn load_obj(path: &Path) -> Result<Mesh> {
        Mesh::load_obj_with(path, super::input::DEFAULT_MESH_BYTES)
    }

    /// [`Mesh::load_obj`] of a regular file of at most `cap` bytes.
    pub fn load_obj_with(path: &Path, cap: u64) -> Result<Mesh> {
        let how = " (--max-mesh-mib raises it)";
        let text = super::input::read_text(path, "mesh", cap, how)?;
        Mesh::parse_obj(&text, path)
    }

    /// Parse OBJ text; `path` names it in messages.
    pub fn parse_obj(text: &str, path: &Path) -> Result<Mesh> {
        let text = with_sentinels(text, prescan_obj(path, text)?);
        let (models, _) = guard_tobj(path, || {
            tobj::load_obj_buf(&mut text.as_bytes(), &OBJ_OPTIONS, |_| {
                Err(tobj::LoadError::OpenFileFailed)
            })
        })?;
        Ok(Mesh::of_models(&models.iter().collect::<Vec<_>>(), path)?.0)
    }

    /// Parse OBJ text into its parts: each `o` / `g` group (split again where its `usemtl`
    /// changes, as tobj splits it) a mesh of its own, with the material the file's `mtllib`
    /// gives it (read by `read_mtl`, the path beside the OBJ), and its `map_Kd` texture
    /// (decoded by `read_texture`, the path beside the OBJ too). `path` names it in messages.
    /// A file without groups is one part, the mesh [`Mesh::parse_obj`] gives.
    pub(crate) fn parse_obj_parts(
        text: &str,
        path: &Path,
        read_mtl: &dyn Fn(&Path) -> Result<Option<String>>,
        read_texture: &dyn Fn(&Path) -> Result<std::sync::Arc<super::texture::Texture>>,
    ) -> Result<ObjFile> {
        let text = with_sentinels(text, prescan_obj(path, text)?);
        // tobj's loader can only answer with its own error: ours is kept here.
        let failed: std::cell::RefCell<Option<EngineError>> = Default::default();
        let missing: std::cell::RefCell<Vec<std::path::PathBuf>> = Default::default();
        let base = path.parent().unwrap_or(Path::new(""));
        let (models, materials) = guard_tobj(path, || {
            tobj::load_obj_buf(&mut text.as_bytes(), &OBJ_OPTIONS, |mtl| {
                let file = base.join(mtl);
                let text = match read_mtl(&file) {
                    Ok(Some(text)) => text,
                    // A material file that is not there (downloaded models often name one
                    // that did not come with them): noted, and the scene's material used.
                    Ok(None) => {
                        missing.borrow_mut().push(file);
                        return Err(tobj::LoadError::OpenFileFailed);
                    }
                    Err(e) => {
                        *failed.borrow_mut() = Some(e);
                        return Err(tobj::LoadError::OpenFileFailed);
                    }
                };
                tobj::load_mtl_buf(&mut text.as_bytes()).inspect_err(|e| {
                    *failed.borrow_mut() = Some(EngineError::Scene(format!(
                        "{}: not a valid MTL file: {e}",
                        file.display()
                    )));
                })
            })
        })
        .map_err(|e| failed.borrow_mut().take().unwrap_or(e))?;
        // tobj goes on past a material file it could not load (its result is then an error
        // beside the models): that is refused too, unless the file is missing.
        if let Some(e) = failed.borrow_mut().take() {
            return Err(e);
        }
        let missing = missing.into_inner();
        let materials = materials.unwrap_or_default();
        let mut notes: Vec<String> = missing
            .iter()
            .map(|m| {
                format!(
                    "{}: its material file '{}' is missing; the scene's material is used",
                    path.display(),
                    m.display()
                )
            })
            .collect();
        let texture = |file: &str| read_texture(&base.join(file));
        let converted: Vec<ObjMaterial> = materials
            .iter()
            .map(|m| ObjMaterial::of(m, path, &mut notes, &texture))
            .collect::<Result<_>>()?;
        let mut parts = Vec::new();
        for model in &models {
            if model.mesh.indices.is_empty() {
                continue;
            }
            let material = model
                .mesh
                .material_id
                .and_then(|i| converted.get(i).cloned());
            let name = match (
                &material,
                models.iter().filter(|m| m.name == model.name).count(),
            ) {
                (Some(m), n) if n > 1 => format!("{} ({})", clip(&model.name), m.name),
                _ => clip(&model.name).into_owned(),
            };
            let (mesh, without_uvs) = Mesh::of_models(&[model], path)?;
            if material.as_ref().is_some_and(|m| m.texture.is_some()) && without_uvs > 0 {
                let some = match without_uvs == mesh.triangle_count() {
                    true => "its faces have".to_string(),
                    false => format!(
                        "{without_uvs} of its {} triangles have",
                        mesh.triangle_count()
                    ),
                };
                return Err(EngineError::Scene(format!(
                    "{}: the group '{name}' has a texture (map_Kd) but {some} no texture \
                     coordinates (vt)",
                    path.display(),
                )));
            }
            parts.push(ObjPart {
                name,
                mesh,
                material,
            });
        }
        if parts.is_empty() {
            return Err(EngineError::Scene(format!(
                "{}: the mesh has no faces",
                path.display()
            )));
        }
        Ok(ObjFile {
            parts,
            notes,
            missing_materials: missing,
            lights: Vec::new(),
        })
    }

    /// One mesh of the faces of `models` (of the file `path`), and how many of its triangles
    /// have no texture coordinates: where some do and some do not, the mesh has none (a
    /// texture over a part of the faces would have no coordinates on the rest). A corner
    /// whose `vt` or `vn` the file leaves out reads the sentinel `with_sentinels` gave it.
    fn of_models(models: &[&tobj::Model], path: &Path) -> Result<(Mesh, usize)> {
        let mut mesh = Mesh::default();
        let mut all_have_normals = true;
        let mut all_have_uvs = true;
        let mut without_uvs = 0usize;
        let mut key_to_vertex = std::collections::HashMap::new();
        for &model in models {
            let m = &model.mesh;
            let base_pos = mesh_position_base(&mesh);
            let has_normals = !m.normals.is_empty() && m.normal_indices.len() == m.indices.len();
            all_have_normals &= has_normals;
            let has_uvs = !m.texcoords.is_empty() && m.texcoord_indices.len() == m.indices.len();
            all_have_uvs &= has_uvs;
            // A corner without its own vt or vn (the file's other faces have them): tobj
            // would have given it the previous corner's; it reads the NaN sentinel instead.
            let lacks = |values: &[f32], indices: &[u32], corner: usize, n: usize| {
                values[n * indices[corner] as usize].is_nan()
            };
            for tri in 0..m.indices.len() / 3 {
                let corners = tri * 3..tri * 3 + 3;
                if !has_uvs
                    || corners
                        .clone()
                        .any(|c| lacks(&m.texcoords, &m.texcoord_indices, c, 2))
                {
                    without_uvs += 1;
                    all_have_uvs = false;
                }
                if has_normals
                    && corners
                        .clone()
                        .any(|c| lacks(&m.normals, &m.normal_indices, c, 3))
                {
                    all_have_normals = false;
                }
                let mut out = [0u32; 3];
                for (k, slot) in out.iter_mut().enumerate() {
                    let corner = tri * 3 + k;
                    let p = m.indices[corner] as usize;
                    let n = if has_normals {
                        m.normal_indices[corner] as usize
                    } else {
                        usize::MAX
                    };
                    let uv = if has_uvs {
                        m.texcoord_indices[corner] as usize
                    } else {
                        usize::MAX
                    };
                    // A vertex is a (position, normal, UV) triple: a UV seam splits vertices
                    // (their position ids still name one point).
                    let key = (model as *const _ as usize, p, n, uv);
                    let v = *key_to_vertex.entry(key).or_insert_with(|| {
                        let pos = DVec3::new(
                            m.positions[3 * p] as f64,
                            m.positions[3 * p + 1] as f64,
                            m.positions[3 * p + 2] as f64,
                        );
                        let nrm = if has_normals {
                            DVec3::new(
                                m.normals[3 * n] as f64,
                                m.normals[3 * n + 1] as f64,
                                m.normals[3 * n + 2] as f64,
                            )
                        } else {
                            DVec3::ZERO
                        };
                        mesh.positions.push(pos);
                        mesh.normals.push(nrm);
                        if has_uvs {
                            // OBJ's v runs up the image; the engine's runs down.
                            mesh.texcoords.push(DVec2::new(
                                m.texcoords[2 * uv] as f64,
                                1.0 - m.texcoords[2 * uv + 1] as f64,
                            ));
                        }
                        mesh.position_ids.push((base_pos + p) as u32);
                        (mesh.positions.len() - 1) as u32
                    });
                    *slot = v;
                }
                mesh.indices.push(out);
            }
        }
        if mesh.indices.is_empty() {
            return Err(EngineError::Scene(format!(
                "{}: the mesh has no faces",
                path.display()
            )));
        }
        if !all_have_uvs {
            // Texture coordinates only where every face has them (a texture over a part of
            // the faces would have no coordinates on the rest).
            mesh.texcoords.clear();
        }
        compact_position_ids(&mut mesh);
        let mut zero_normals = 0;
        if all_have_normals {
            for n in &mut mesh.normals {
                match n.try_normalize() {
                    Some(u) => *n = u,
                    None => zero_normals += 1,
                }
            }
        }
        if !all_have_normals || zero_normals > 0 {
            if zero_normals > 0 {
                log::warn!(
                    "{}: {zero_normals} zero-length normal(s) in the file; all vertex normals \
                     recomputed from the faces",
                    path.display()
                );
            }
            mesh.compute_normals();
        }
        Ok((mesh, without_uvs))
    }

    /// Check that the mesh is usable: finite numbers, indices in range, at least one face.
    pub fn validate(&self, what: &str) -> Result<()> {
        if self.indices.is_empty() {
            return Err(EngineError::Scene(format!("{what}: the mesh has no faces")));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(EngineError::Scene(format!(
                "{what}: vertex {i} has a non-finite coordinate"
            )));
        }
        let n = self.positions.len() as u32;
        if self.indices.iter().flatten().any(|&i| i >= n) {
            return Err(EngineError::Scene(format!(
                "{what}: a face index is out of range"
            )));
        }
        if !self.texcoords.is_empty() && self.texcoords.len() != self.positions.len() {
            return Err(EngineError::Scene(format!(
                "{what}: {} texture coordinates for {} vertices",
                self.texcoords.len(),
                self.positions.len()
            )));
        }
        let limit = super::texture::MAX_TEXCOORD;
        if let Some(i) = self
            .texcoords
            .iter()
            .position(|t| !t.is_finite() || t.abs().max_element() > limit)
        {
            return Err(EngineError::Scene(format!(
                "{what}: vertex {i}'s texture coordinates {:?} are not finite or beyond \
                 +-{limit:e} (an f32 coordinate there cannot address a texel)",
                self.texcoords[i].to_array()
            )));
        }
        Ok(())
    }
}

fn mesh_position_base(mesh: &Mesh) -> usize {
    mesh.position_ids
        .iter()
        .map(|&i| i as usize + 1)
        .max()
        .unwrap_or(0)
}

/// Renumber position ids densely (0..n) in order of first use.
fn compact_position_ids(mesh: &mut Mesh) {
    let mut map = std::collections::HashMap::new();
    for id in &mut mesh.position_ids {
        let next = map.len() as u32;
        *id = *map.entry(*id).or_insert(next);
    }
}

/// Which corners of an OBJ file's faces leave out their `vt` or `vn` while the file has such
/// lines: tobj then gives such a corner the previous corner's (so a texture would be accepted
/// on faces without coordinates, issue 38), and [`with_sentinels`] gives it a NaN instead.
#[derive(Clone, Copy, Debug, Default)]
struct Sparse {
    /// Some corner has no `vt`, and the file has `vt` lines.
    texcoords: bool,
    /// Some corner has no `vn`, and the file has `vn` lines.
    normals: bool,
}

/// `text` with a NaN `vt` and `vn` first where `sparse` says corners leave them out, and every
/// face corner pointing at them where it has none (positive indices shifted by one; relative
/// ones count back from the corner and are unchanged). The prescan has refused every
/// non-finite number of the file, so a NaN can only be the sentinel.
fn with_sentinels(text: &str, sparse: Sparse) -> std::borrow::Cow<'_, str> {
    if !sparse.texcoords && !sparse.normals {
        return text.into();
    }
    let mut out = String::with_capacity(text.len() + text.len() / 8);
    if sparse.texcoords {
        out.push_str("vt nan nan\n");
    }
    if sparse.normals {
        out.push_str("vn nan nan nan\n");
    }
    let slot = |given: Option<&str>, shifted: bool| -> Option<String> {
        match given.filter(|g| !g.is_empty()) {
            None if shifted => Some("1".into()),
            None => None,
            Some(g) if shifted && !g.starts_with('-') => Some(
                g.parse::<u64>()
                    .map_or(g.to_string(), |i| (i + 1).to_string()),
            ),
            Some(g) => Some(g.to_string()),
        }
    };
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() != Some("f") {
            out.push_str(line);
            out.push('\n');
            continue;
        }
        out.push('f');
        for w in words {
            let mut parts = w.split('/');
            let v = parts.next().unwrap_or("");
            let vt = slot(parts.next(), sparse.texcoords);
            let vn = slot(parts.next(), sparse.normals);
            out.push(' ');
            out.push_str(v);
            match (vt, vn) {
                (Some(t), Some(n)) => out.push_str(&format!("/{t}/{n}")),
                (Some(t), None) => out.push_str(&format!("/{t}")),
                (None, Some(n)) => out.push_str(&format!("//{n}")),
                (None, None) => {}
            }
        }
        out.push('\n');
    }
    out.into()
}

/// What tobj's OBJ loader gives: the models, and the materials or why there are none.
type ObjModels = (
    Vec<tobj::Model>,
    std::result::Result<Vec<tobj::Material>, tobj::LoadError>,
);

/// Run tobj's OBJ loader under [`guard`](super::input::guard), its error as the file's
/// sentence.
fn guard_tobj(path: &Path, load: impl FnOnce() -> tobj::LoadResult) -> Result<ObjModels> {
    super::input::guard(&format!("{}: the OBJ reader", path.display()), || {
        load().map_err(|e| {
            EngineError::Scene(format!("{}: not a valid OBJ file: {e}", path.display()))
        })
    })
}

/// A line-by-line check of an OBJ file for what tobj reports without a line number:
/// non-finite numbers in `v`/`vn`, face indices out of range, and absurd sizes; and which
/// corners leave out their `vt` or `vn` while others have them.
fn prescan_obj(path: &Path, text: &str) -> Result<Sparse> {
    let err = |line: usize, msg: String| {
        EngineError::Scene(format!("{}:{}: {msg}", path.display(), line + 1))
    };
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    // Corners without a vt / vn, and whether any vt / vn line was seen.
    let (mut no_vt, mut no_vn) = (false, false);
    for (ln, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(tag) = words.next() else { continue };
        match tag {
            "v" | "vn" | "vt" => {
                // How many numbers each line may have: v x y z [w] or x y z r g b (vertex
                // colours, as tobj reads them), vn x y z, vt u [v [w]].
                let counts: &[usize] = match tag {
                    "v" => &[3, 4, 6, 7],
                    "vn" => &[3],
                    _ => &[1, 2, 3],
                };
                let n = words.clone().count();
                if !counts.contains(&n) {
                    let want: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
                    return Err(err(
                        ln,
                        format!("'{tag}' has {n} numbers; it takes {}", want.join(" or ")),
                    ));
                }
                for w in words.clone().take(if tag == "vt" { 2 } else { 3 }) {
                    match w.parse::<f64>() {
                        // tobj reads f32: a number finite in f64 but not in f32 is an inf.
                        Ok(x) if tag == "vt" && x.abs() > super::texture::MAX_TEXCOORD => {
                            return Err(err(
                                ln,
                                format!(
                                    "'{}' in 'vt' is beyond +-{:e}, where an f32 texture \
                                     coordinate cannot address a texel",
                                    clip(w),
                                    super::texture::MAX_TEXCOORD
                                ),
                            ))
                        }
                        Ok(x) if x.is_finite() && (x as f32).is_finite() => {}
                        Ok(x) if x.is_finite() => {
                            return Err(err(
                                ln,
                                format!("'{}' in '{tag}' is beyond f32's range (3.4e38)", clip(w)),
                            ))
                        }
                        Ok(_) => {
                            return Err(err(
                                ln,
                                format!("non-finite number '{}' in '{tag}'", clip(w)),
                            ))
                        }
                        Err(_) => return Err(err(ln, format!("'{}' is not a number", clip(w)))),
                    }
                }
                match tag {
                    "v" => nv += 1,
                    "vn" => nvn += 1,
                    _ => nvt += 1,
                }
            }
            "f" => {
                let mut corners = 0;
                for w in words {
                    corners += 1;
                    let mut given = [false; 3];
                    for (slot, part) in w.split('/').enumerate() {
                        if part.is_empty() {
                            continue;
                        }
                        if let Some(g) = given.get_mut(slot) {
                            *g = true;
                        }
                        let count = [nv, nvt, nvn].get(slot).copied().unwrap_or(0);
                        let idx: i64 = part.parse().map_err(|_| {
                            err(ln, format!("face index '{}' is not an integer", clip(part)))
                        })?;
                        let ok = (idx > 0 && idx as usize <= count)
                            || (idx < 0 && idx.unsigned_abs() as usize <= count);
                        if !ok {
                            let kind = ["vertex", "texture", "normal"][slot.min(2)];
                            return Err(err(
                                ln,
                                format!("face {kind} index {idx} is out of range (1..={count})"),
                            ));
                        }
                    }
                    no_vt |= !given[1];
                    no_vn |= !given[2];
                }
                if corners < 3 {
                    return Err(err(
                        ln,
                        format!("a face needs at least 3 vertices, got {corners}"),
                    ));
                }
            }
            _ => {}
        }
        if nv > MAX_ELEMENTS {
            return Err(err(ln, format!("more than {MAX_ELEMENTS} vertices")));
        }
    }
    Ok(Sparse {
        texcoords: no_vt && nvt > 0,
        normals: no_vn && nvn > 0,
    })
}
