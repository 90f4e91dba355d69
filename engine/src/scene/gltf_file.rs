//! glTF 2.0 meshes (issue 27, item 3; `.gltf` with data-URI or external buffers, and `.glb`)
//! through the `gltf` crate: the default scene's node hierarchy, each triangle primitive a
//! part of its own with its node's world transform and its material mapped to the Blinn-Phong
//! terms of formula (1). Every accessor is checked against its buffer before it is read, so a
//! bad file is one sentence naming it, never a panic.
//!
//! The material mapping (metallic-roughness to Blinn-Phong): with base colour c, metallic m and
//! roughness r, kd = (1 - m) c, ka = kd (the scene's ambient light times the albedo),
//! ks = mix(0.04, c, m) (the specular colour at normal incidence: 4% for a dielectric, the base
//! colour for a metal) and the Phong exponent n = 2 / alpha^2 - 2 with alpha = r^2 (the
//! Beckmann-to-Blinn-Phong match of Walter et al. 2007), alpha kept at least 0.01 (n at most
//! 19,998). The base colour texture (on UV set 0) is the albedo texture, which multiplies kd and
//! ka (scene/texture.rs; its image a data URI, a file beside the glTF file or a buffer view,
//! PNG or JPEG, each image decoded once); a sampler other than repeating, bilinear-mipmapped
//! is named in the notes and sampled as that. What is not used (the other textures, skins,
//! morph targets, extensions, primitives other than triangles) is named in the notes.
use std::path::Path;

use glam::{DMat3, DMat4, DVec2, DVec3};

use std::collections::HashMap;
use std::sync::Arc;

use super::input::clip;
use super::mesh::Mesh;
use super::obj_parts::{ObjFile, ObjMaterial, ObjPart};
use super::texture::Texture;
use super::{Falloff, Light, Spot};
use crate::error::{EngineError, Result};

/// The smallest alpha (roughness^2) the material mapping takes: a mirror-smooth material
/// (roughness 0) would make the Phong exponent 2 / alpha^2 - 2 infinite.
const MIN_ALPHA: f64 = 0.01;

/// Parse a glTF file (`bytes`, JSON or binary); external buffers are read by `read_file` and
/// external images decoded by `read_texture`, from beside `path`, which names the file in
/// messages.
pub fn parse(
    bytes: &[u8],
    path: &Path,
    read_file: &dyn Fn(&Path) -> Result<Vec<u8>>,
    read_texture: &dyn Fn(&Path) -> Result<Arc<Texture>>,
) -> Result<ObjFile> {
    // The `gltf` crate's reader can panic on data its validation lets through: the net.
    super::input::guard(&format!("{}: the glTF reader", path.display()), || {
        parse_file(bytes, path, read_file, read_texture)
    })
}

fn parse_file(
    bytes: &[u8],
    path: &Path,
    read_file: &dyn Fn(&Path) -> Result<Vec<u8>>,
    read_texture: &dyn Fn(&Path) -> Result<Arc<Texture>>,
) -> Result<ObjFile> {
    let fail = |msg: String| EngineError::Scene(format!("{}: {msg}", path.display()));
    let gltf = validated(bytes, &fail)?;
    let buffers = load_buffers(&gltf, path, read_file, &fail)?;
    let mut notes = Vec::new();
    for e in gltf.extensions_used().filter(|&e| e != "KHR_lights_punctual") {
        notes.push(format!("{}: extension {} ignored", path.display(), clip(e)));
    }
    let mut lights = Vec::new();
    if gltf.skins().next().is_some() {
        notes.push(format!(
            "{}: skins ignored (the meshes in their bind pose)",
            path.display()
        ));
    }
    let scene = gltf
        .default_scene()
        .or_else(|| gltf.scenes().next())
        .ok_or_else(|| fail("has no scene".into()))?;
    let mut parts = Vec::new();
    let mut images: HashMap<usize, Arc<Texture>> = HashMap::new();
    // Depth first in the file's order (the stack pops the first pushed last).
    let mut stack: Vec<(gltf::Node, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    stack.reverse();
    let mut seen = 0usize;
    while let Some((node, parent)) = stack.pop() {
        // The nodes form a forest (`validated` refused a node with two parents and a root
        // with a parent, so no node is reached twice); this bounds the walk regardless.
        seen += 1;
        if seen > gltf.nodes().count() {
            return Err(fail(
                "its node hierarchy is not a tree (a node is its own ancestor)".into(),
            ));
        }
        let local = node.transform().matrix();
        let world = parent * DMat4::from_cols_array_2d(&local.map(|c| c.map(|x| x as f64)));
        let children: Vec<_> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world));
        }
        if let Some(l) = node.light() {
            lights.push(punctual_light(&l, world, &fail)?);
        }
        let Some(mesh) = node.mesh() else { continue };
        for (pi, prim) in mesh.primitives().enumerate() {
            let name = format!(
                "{}[{pi}]",
                mesh.name()
                    .map_or(format!("mesh {}", mesh.index()), |n| clip(n).into_owned())
            );
            if prim.mode() != gltf::mesh::Mode::Triangles {
                notes.push(format!(
                    "{}: {name}: a primitive of mode {:?} ignored (triangles only)",
                    path.display(),
                    prim.mode()
                ));
                continue;
            }
            if prim.morph_targets().next().is_some() {
                notes.push(format!("{}: {name}: morph targets ignored", path.display()));
            }
            let part = primitive(&prim, &buffers, &name, &fail)?;
            let mut material = material(&prim.material(), path, &name, &mut notes);
            material.texture = base_color_texture(
                &prim,
                (&part, &name),
                (&buffers, &mut images),
                (path, read_texture),
                &mut notes,
                &fail,
            )?;
            parts.push(ObjPart {
                name,
                mesh: bake(part, world),
                material: Some(material),
            });
        }
    }
    if parts.is_empty() {
        return Err(fail("its scene has no triangle primitive".into()));
    }
    Ok(ObjFile {
        parts,
        notes,
        missing_materials: Vec::new(),
        lights,
    })
}

/// Each KHR_lights_punctual spot light has its `spot` member (gltf's `Light::kind` unwraps
/// it).
fn check_punctual_lights(json: &gltf::json::Root, fail: &dyn Fn(String) -> EngineError) -> Result<()> {
    use gltf::json::extensions::scene::khr_lights_punctual::Type;
    use gltf::json::validation::Checked;
    let punctual = json.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref());
    for (i, l) in punctual.map_or(&[][..], |p| &p.lights[..]).iter().enumerate() {
        if matches!(l.type_, Checked::Valid(Type::Spot)) && l.spot.is_none() {
            return Err(fail(format!(
                "KHR_lights_punctual light {i} is a spot light without its 'spot' member"
            )));
        }
    }
    Ok(())
}

/// A KHR_lights_punctual light on a node whose transform (to the file's coordinates) is
/// `world`, as the extension defines it: it shines along the node's -z (a spot's cone, a
/// directional light's direction of travel), from the node's origin (a point or spot light);
/// its intensity is its colour times its `intensity` (taken as the engine's Il: candela or lux
/// are not converted); point and spot lights fall off inverse-square, with the `range` window
/// where one is given. Each value checked: one sentence naming the light.
fn punctual_light(
    l: &gltf::khr_lights_punctual::Light,
    world: DMat4,
    fail: &dyn Fn(String) -> EngineError,
) -> Result<Light> {
    use gltf::khr_lights_punctual::Kind;
    let what = format!(
        "KHR_lights_punctual light {}{}",
        l.index(),
        l.name().map_or(String::new(), |n| format!(" '{}'", clip(n)))
    );
    let bad = |why: String| fail(format!("{what}: {why}"));
    let color = DVec3::from_array(l.color().map(f64::from));
    let intensity = color * f64::from(l.intensity());
    if !(intensity.is_finite() && intensity.min_element() >= 0.0) {
        return Err(bad(format!(
            "its colour times its intensity must be finite and not negative, got {intensity:?}"
        )));
    }
    let range = match l.range().map(f64::from) {
        Some(r) if !(r > 0.0 && r.is_finite()) => {
            return Err(bad(format!("its range must be positive, got {r}")))
        }
        r => r,
    };
    // Where the node's -z points, in the file's coordinates (a scale does not turn it).
    let forward = world.transform_vector3(DVec3::NEG_Z).try_normalize().ok_or_else(|| {
        bad("its node's transform is singular (no direction)".into())
    })?;
    let position = world.transform_point3(DVec3::ZERO);
    let falloff = Falloff::InverseSquare { range };
    Ok(match l.kind() {
        Kind::Directional => Light::directional(-forward, intensity),
        Kind::Point => Light::point(position, intensity, falloff),
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let spot = Spot {
                position,
                direction: forward,
                inner_cone_deg: f64::from(inner_cone_angle).to_degrees(),
                outer_cone_deg: f64::from(outer_cone_angle).to_degrees(),
            };
            spot.check_cone()
                .map_err(|(key, why)| bad(format!("its cone, in degrees: {key} {why}")))?;
            Light::spot(spot, intensity, falloff)
        }
    })
}

/// The glTF document of `bytes` (JSON or binary), validated: first what the `gltf` crate's
/// validation would panic on or misreport (an attribute naming an accessor that does not exist
/// panics inside gltf-json's own check; a node with two parents is reported as its own
/// ancestor), then the crate's validation of every index and value.
fn validated(bytes: &[u8], fail: &dyn Fn(String) -> EngineError) -> Result<gltf::Gltf> {
    let invalid = |e: gltf::Error| fail(format!("not a valid glTF file: {}", clip(&e.to_string())));
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(invalid)?;
    let json = document.into_json();
    let accessors = json.accessors.len();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let named = prim.attributes.iter().map(|(k, v)| {
                let name = match k {
                    gltf::json::validation::Checked::Valid(s) => s.to_string(),
                    gltf::json::validation::Checked::Invalid => "attribute".into(),
                };
                (name, v.value())
            });
            let targets = prim
                .targets
                .iter()
                .flatten()
                .enumerate()
                .flat_map(|(t, target)| {
                    [
                        ("POSITION", target.positions),
                        ("NORMAL", target.normals),
                        ("TANGENT", target.tangents),
                    ]
                    .into_iter()
                    .filter_map(move |(n, i)| Some((format!("morph target {t}'s {n}"), i?.value())))
                });
            let indices = prim.indices.map(|i| ("indices".to_string(), i.value()));
            for (what, i) in named.chain(targets).chain(indices) {
                if i >= accessors {
                    return Err(fail(format!(
                        "mesh {m} primitive {p}: its {} names accessor {i}, but the file has \
                         {accessors} accessor(s)",
                        clip(&what)
                    )));
                }
            }
        }
    }
    check_punctual_lights(&json, fail)?;
    // An image's source (gltf's `Image::source` unwraps both): a URI or a buffer view, and
    // with a buffer view its MIME type (glTF 2.0, 5.18: "required if bufferView is defined").
    for (i, image) in json.images.iter().enumerate() {
        match (&image.uri, &image.buffer_view, &image.mime_type) {
            (None, None, _) => {
                return Err(fail(format!(
                    "image {i} has neither a uri nor a bufferView"
                )))
            }
            (_, Some(_), None) => {
                return Err(fail(format!(
                    "image {i} is in a bufferView but has no mimeType (glTF requires one there)"
                )))
            }
            _ => {}
        }
    }
    // The node hierarchy: each node the child of at most one node, a scene's roots of none
    // (glTF 2.0, 3.5.3: "the node hierarchy must be a set of disjoint strict trees").
    let nodes = json.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; nodes];
    for (n, node) in json.nodes.iter().enumerate() {
        for c in node.children.iter().flatten().map(|c| c.value()) {
            if c >= nodes {
                return Err(fail(format!(
                    "node {n} names child node {c}, but the file has {nodes} node(s)"
                )));
            }
            match parent[c] {
                Some(p) if p == n => {
                    return Err(fail(format!(
                        "node {c} is listed twice among node {n}'s children (a glTF node has \
                         one parent)"
                    )))
                }
                Some(p) => {
                    return Err(fail(format!(
                        "node {c} is a child of both node {p} and node {n} (a glTF node has one \
                         parent: the hierarchy must be a set of trees)"
                    )))
                }
                None => parent[c] = Some(n),
            }
        }
    }
    // With one parent each, a node is its own ancestor only on a cycle of parents: each
    // chain of parents is followed once (0 unseen, 1 on the chain being followed, 2 done).
    let mut state = vec![0u8; nodes];
    for start in 0..nodes {
        let mut chain = Vec::new();
        let mut at = Some(start);
        while let Some(n) = at {
            match state[n] {
                1 => {
                    return Err(fail(format!(
                        "node {n} is its own ancestor: the node hierarchy is not a tree"
                    )))
                }
                2 => break,
                _ => {
                    state[n] = 1;
                    chain.push(n);
                    at = parent[n];
                }
            }
        }
        for n in chain {
            state[n] = 2;
        }
    }
    for (s, scene) in json.scenes.iter().enumerate() {
        for r in scene.nodes.iter().map(|r| r.value()) {
            if let Some(Some(p)) = parent.get(r) {
                return Err(fail(format!(
                    "node {r} is a root of scene {s} and a child of node {p} (a scene's nodes \
                     must be roots)"
                )));
            }
        }
    }
    let document = gltf::Document::from_json(json).map_err(invalid)?;
    Ok(gltf::Gltf { document, blob })
}

/// How a texture file beside the glTF file is read and decoded.
type ReadTexture<'a> = &'a dyn Fn(&Path) -> Result<Arc<Texture>>;

/// The buffers of `gltf` (its GLB chunk, data URIs, files beside `path` through `read_file`),
/// each at least as long as its byteLength says.
fn load_buffers(
    gltf: &gltf::Gltf,
    path: &Path,
    read_file: &dyn Fn(&Path) -> Result<Vec<u8>>,
    fail: &dyn Fn(String) -> EngineError,
) -> Result<Vec<Vec<u8>>> {
    let base = path.parent().unwrap_or(Path::new(""));
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for b in gltf.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                fail(format!(
                    "buffer {} is the GLB's binary chunk, which it lacks",
                    b.index()
                ))
            })?,
            gltf::buffer::Source::Uri(uri) => match uri.strip_prefix("data:") {
                Some(rest) => {
                    let (_, payload) = rest.split_once(";base64,").ok_or_else(|| {
                        fail(format!("buffer {}'s data URI is not base64", b.index()))
                    })?;
                    base64(payload).ok_or_else(|| {
                        fail(format!(
                            "buffer {}'s data URI is not valid base64",
                            b.index()
                        ))
                    })?
                }
                None => read_file(&base.join(uri))?,
            },
        };
        if data.len() < b.length() {
            return Err(fail(format!(
                "buffer {} has {} bytes; its byteLength says {}",
                b.index(),
                data.len(),
                b.length()
            )));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// The base colour texture of `prim` (named `name`, its mesh `part`): None where it has none
/// (or one on another UV set, noted); refused where the primitive has no TEXCOORD_0. Each
/// image is decoded once (`images`, by index).
fn base_color_texture(
    prim: &gltf::Primitive,
    (part, name): (&Mesh, &str),
    (buffers, images): (&[Vec<u8>], &mut HashMap<usize, Arc<Texture>>),
    (path, read_texture): (&Path, ReadTexture),
    notes: &mut Vec<String>,
    fail: &dyn Fn(String) -> EngineError,
) -> Result<Option<Arc<Texture>>> {
    let Some(info) = prim
        .material()
        .pbr_metallic_roughness()
        .base_color_texture()
    else {
        return Ok(None);
    };
    if info.tex_coord() != 0 {
        notes.push(format!(
            "{}: {name}: baseColorTexture on UV set {} ignored (set 0 only)",
            path.display(),
            info.tex_coord()
        ));
        return Ok(None);
    }
    if part.texcoords.is_empty() {
        return Err(fail(format!(
            "{name} has a baseColorTexture but no TEXCOORD_0"
        )));
    }
    let tex = info.texture();
    let sampler = tex.sampler();
    use gltf::texture::WrappingMode::Repeat;
    if sampler.wrap_s() != Repeat || sampler.wrap_t() != Repeat {
        notes.push(format!(
            "{}: {name}: the texture's wrapping is not repeat (sampled as repeat)",
            path.display()
        ));
    }
    let image = tex.source();
    if let Some(t) = images.get(&image.index()) {
        return Ok(Some(t.clone()));
    }
    let t = decode_image(&image, buffers, path, read_texture)?;
    images.insert(image.index(), t.clone());
    Ok(Some(t))
}

/// `mesh` with `transform` applied (positions, and normals by its inverse transpose): the
/// node's world transform, which the scene's object transform then follows.
fn bake(mut mesh: Mesh, transform: DMat4) -> Mesh {
    if transform == DMat4::IDENTITY {
        return mesh;
    }
    let normal = DMat3::from_mat4(transform).inverse().transpose();
    for p in &mut mesh.positions {
        *p = transform.transform_point3(*p);
    }
    for n in &mut mesh.normals {
        *n = (normal * *n).try_normalize().unwrap_or(DVec3::Z);
    }
    // A mirroring transform turns the winding: keep the faces counter-clockwise from outside.
    if transform.determinant() < 0.0 {
        for t in &mut mesh.indices {
            t.swap(1, 2);
        }
    }
    mesh
}

/// Check that `accessor` (of `what`) lies within its view and buffer, with `components`
/// components of one of `types`; returns nothing, so that reading it cannot go out of range.
fn check_accessor(
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
    (what, types, dims): (
        &str,
        &[gltf::accessor::DataType],
        gltf::accessor::Dimensions,
    ),
    fail: &dyn Fn(String) -> EngineError,
) -> Result<()> {
    let i = accessor.index();
    if accessor.sparse().is_some() {
        return Err(fail(format!(
            "accessor {i} ({what}) is sparse, which is not supported"
        )));
    }
    if !types.contains(&accessor.data_type()) || accessor.dimensions() != dims {
        return Err(fail(format!(
            "accessor {i} ({what}) is {:?} {:?}; it must be {dims:?} of {types:?}",
            accessor.dimensions(),
            accessor.data_type()
        )));
    }
    let view = accessor
        .view()
        .ok_or_else(|| fail(format!("accessor {i} ({what}) has no buffer view")))?;
    let size = accessor.size();
    let stride = view.stride().unwrap_or(size);
    if accessor.count() == 0 || stride < size {
        return Err(fail(format!(
            "accessor {i} ({what}) has no elements or a stride below its element's size"
        )));
    }
    // Checked sums and products: a count or offset near usize's top would wrap past the
    // comparison (the file's numbers are u64s of its choosing).
    let end = stride
        .checked_mul(accessor.count() - 1)
        .and_then(|x| x.checked_add(accessor.offset()))
        .and_then(|x| x.checked_add(size))
        .unwrap_or(usize::MAX);
    let view_end = view.offset().saturating_add(view.length());
    let buffer = buffers.get(view.buffer().index()).map_or(0, Vec::len);
    if end > view.length() || view_end > buffer {
        return Err(fail(format!(
            "accessor {i} ({what}) reaches past its buffer view or buffer (byte {} of a view of {} at {} in a buffer of {buffer})",
            end,
            view.length(),
            view.offset()
        )));
    }
    Ok(())
}

/// One triangle primitive as a mesh (its own node's space).
fn primitive(
    prim: &gltf::Primitive,
    buffers: &[Vec<u8>],
    name: &str,
    fail: &dyn Fn(String) -> EngineError,
) -> Result<Mesh> {
    use gltf::accessor::{DataType, Dimensions};
    let f32s = &[DataType::F32][..];
    let position = prim
        .get(&gltf::Semantic::Positions)
        .ok_or_else(|| fail(format!("{name} has no POSITION")))?;
    check_accessor(
        &position,
        buffers,
        ("POSITION", f32s, Dimensions::Vec3),
        fail,
    )?;
    let normal = prim.get(&gltf::Semantic::Normals);
    if let Some(n) = &normal {
        check_accessor(n, buffers, ("NORMAL", f32s, Dimensions::Vec3), fail)?;
    }
    let texcoord = prim.get(&gltf::Semantic::TexCoords(0));
    if let Some(t) = &texcoord {
        // Floats, or normalised unsigned bytes or shorts (the spec's three).
        let uv_types = &[DataType::F32, DataType::U8, DataType::U16][..];
        check_accessor(t, buffers, ("TEXCOORD_0", uv_types, Dimensions::Vec2), fail)?;
    }
    if let Some(ix) = prim.indices() {
        let ints = &[DataType::U8, DataType::U16, DataType::U32][..];
        check_accessor(&ix, buffers, ("indices", ints, Dimensions::Scalar), fail)?;
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<DVec3> = reader
        .read_positions()
        .ok_or_else(|| fail(format!("{name}: its positions cannot be read")))?
        .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
        .collect();
    if let Some(i) = positions
        .iter()
        .position(|p| !p.is_finite() || !p.to_array().iter().all(|&x| (x as f32).is_finite()))
    {
        return Err(fail(format!(
            "{name}: vertex {i} has a non-finite coordinate"
        )));
    }
    let indices: Vec<u32> = match reader.read_indices() {
        Some(ix) => ix.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    if indices.len() % 3 != 0 || indices.is_empty() {
        return Err(fail(format!(
            "{name}: {} indices are not whole triangles",
            indices.len()
        )));
    }
    if let Some(&i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(fail(format!(
            "{name}: index {i} is out of range (0..{})",
            positions.len()
        )));
    }
    // Vertices on one point share a position id (a seam split by normals or UVs is one point
    // for the walk's adjacency and for normal averaging).
    let mut ids = std::collections::HashMap::new();
    let position_ids = positions
        .iter()
        .map(|p| {
            let next = ids.len() as u32;
            *ids.entry(p.to_array().map(f64::to_bits)).or_insert(next)
        })
        .collect();
    let mut mesh = Mesh {
        positions,
        position_ids,
        indices: indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect(),
        ..Default::default()
    };
    let normals: Option<Vec<DVec3>> = normal.and(reader.read_normals()).map(|ns| {
        ns.map(|n| DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64))
            .collect()
    });
    match normals {
        Some(ns)
            if ns.len() == mesh.positions.len()
                && ns.iter().all(|n| n.is_finite() && n.length() > 0.0) =>
        {
            mesh.normals = ns.into_iter().map(DVec3::normalize).collect();
        }
        _ => mesh.compute_normals(),
    }
    if texcoord.is_some() {
        // glTF's UV origin is the image's top left, v down: the engine's.
        let uvs: Vec<DVec2> = reader
            .read_tex_coords(0)
            .ok_or_else(|| fail(format!("{name}: its TEXCOORD_0 cannot be read")))?
            .into_f32()
            .map(|t| DVec2::new(t[0] as f64, t[1] as f64))
            .collect();
        if uvs.len() != mesh.positions.len() {
            return Err(fail(format!(
                "{name}: {} TEXCOORD_0 values for {} positions",
                uvs.len(),
                mesh.positions.len()
            )));
        }
        mesh.texcoords = uvs;
    }
    Ok(mesh)
}

/// The Blinn-Phong terms of a glTF material (the module's mapping); its textures named in
/// `notes`.
fn material(m: &gltf::Material, path: &Path, part: &str, notes: &mut Vec<String>) -> ObjMaterial {
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, _] = pbr.base_color_factor();
    let c = DVec3::new(r as f64, g as f64, b as f64);
    let metallic = (pbr.metallic_factor() as f64).clamp(0.0, 1.0);
    let roughness = (pbr.roughness_factor() as f64).clamp(0.0, 1.0);
    let kd = c * (1.0 - metallic);
    let ks = DVec3::splat(0.04).lerp(c, metallic);
    let alpha = (roughness * roughness).max(MIN_ALPHA);
    let mut ignored = Vec::new();
    if pbr.metallic_roughness_texture().is_some() {
        ignored.push("metallicRoughnessTexture");
    }
    if m.normal_texture().is_some() {
        ignored.push("normalTexture");
    }
    if m.occlusion_texture().is_some() {
        ignored.push("occlusionTexture");
    }
    if m.emissive_texture().is_some() || m.emissive_factor() != [0.0; 3] {
        ignored.push("emission");
    }
    let name = m.name().map_or_else(
        || match m.index() {
            Some(i) => format!("material {i}"),
            None => "the default material".into(),
        },
        |n| clip(n).into_owned(),
    );
    if !ignored.is_empty() {
        notes.push(format!(
            "{}: {part}: {name}: {} ignored",
            path.display(),
            ignored.join(", ")
        ));
    }
    ObjMaterial {
        name,
        ka: Some(kd),
        kd: Some(kd),
        ks: Some(ks),
        shininess: Some(2.0 / (alpha * alpha) - 2.0),
        texture: None,
    }
}

/// Decode glTF image `image` (a data URI, a file beside `path` through `read_texture`, or a
/// buffer view).
fn decode_image(
    image: &gltf::Image,
    buffers: &[Vec<u8>],
    path: &Path,
    read_texture: &dyn Fn(&Path) -> Result<Arc<Texture>>,
) -> Result<Arc<Texture>> {
    let fail = |msg: String| EngineError::Scene(format!("{}: {msg}", path.display()));
    let i = image.index();
    match image.source() {
        gltf::image::Source::Uri { uri, .. } => match uri.strip_prefix("data:") {
            Some(rest) => {
                let (_, payload) = rest
                    .split_once(";base64,")
                    .ok_or_else(|| fail(format!("image {i}'s data URI is not base64")))?;
                let bytes = base64(payload)
                    .ok_or_else(|| fail(format!("image {i}'s data URI is not valid base64")))?;
                Texture::decode(&bytes, &format!("{}: image {i}", path.display())).map(Arc::new)
            }
            None => read_texture(&path.parent().unwrap_or(Path::new("")).join(uri)),
        },
        gltf::image::Source::View { view, .. } => {
            let data = buffers
                .get(view.buffer().index())
                .and_then(|b| b.get(view.offset()..view.offset().checked_add(view.length())?))
                .ok_or_else(|| {
                    fail(format!(
                        "image {i}'s buffer view {} lies outside its buffer",
                        view.index()
                    ))
                })?;
            Texture::decode(data, &format!("{}: image {i}", path.display())).map(Arc::new)
        }
    }
}

/// Standard base64 (RFC 4648, padding optional, whitespace refused): a data URI's payload.
fn base64(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let body = text.trim_end_matches('=');
    let mut out = Vec::with_capacity(body.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    for &c in body.as_bytes() {
        acc = (acc << 6) | value(c)? as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes_rfc_4648s_examples() {
        for (text, plain) in [
            ("", ""),
            ("Zg==", "f"),
            ("Zm8=", "fo"),
            ("Zm9v", "foo"),
            ("Zm9vYmFy", "foobar"),
        ] {
            assert_eq!(base64(text).unwrap(), plain.as_bytes());
        }
        assert!(base64("Zm9v!").is_none());
    }
}
