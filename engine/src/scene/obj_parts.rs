//! An OBJ or glTF file read into its parts (one per `o` / `g` group or glTF primitive), each
//! with the material its file gives: what the scene file's checks turn into objects.
use std::path::Path;

use glam::DVec3;

use super::mesh::Mesh;
use super::input::clip;
use crate::error::Result;

/// A material an OBJ file's `mtllib` gives (the terms formula (1) reads; `None`: the file does
/// not say).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObjMaterial {
    /// Its `newmtl` name.
    pub name: String,
    /// `Ka`.
    pub ka: Option<DVec3>,
    /// `Kd`.
    pub kd: Option<DVec3>,
    /// `Ks`.
    pub ks: Option<DVec3>,
    /// `Ns`, the Phong exponent.
    pub shininess: Option<f64>,
    /// `map_Kd` (glTF: the base colour texture), the albedo texture, decoded.
    pub texture: Option<std::sync::Arc<super::texture::Texture>>,
}

impl ObjMaterial {
    /// The terms of `m` that the engine shades with; the others it has are named in `notes`
    /// (one line per material).
    pub(crate) fn of(
        m: &tobj::Material,
        path: &Path,
        notes: &mut Vec<String>,
        texture: &dyn Fn(&str) -> Result<std::sync::Arc<super::texture::Texture>>,
    ) -> Result<ObjMaterial> {
        let v = |c: Option<[f32; 3]>| c.map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64));
        let mut ignored: Vec<String> = Vec::new();
        for (key, given) in [
            ("Ke", m.emissive.is_some()),
            ("d", m.dissolve.is_some()),
            ("Ni", m.optical_density.is_some()),
            ("illum", m.illumination_model.is_some()),
            ("map_Ka", m.ambient_texture.is_some()),
            ("map_Ks", m.specular_texture.is_some()),
            ("map_Bump", m.normal_texture.is_some()),
            ("map_Ns", m.shininess_texture.is_some()),
            ("map_d", m.dissolve_texture.is_some()),
        ] {
            if given {
                ignored.push(key.into());
            }
        }
        let mut albedo = None;
        if let Some(t) = &m.diffuse_texture {
            // `map_Kd [-options] file`: the file is the last word; its options are not read.
            let words: Vec<&str> = t.split_whitespace().collect();
            if words.len() > 1 {
                ignored.push(format!(
                    "map_Kd's options '{}'",
                    clip(&words[..words.len() - 1].join(" "))
                ));
            }
            albedo = Some(texture(words.last().copied().unwrap_or(""))?);
        }
        // MTL, as OBJ, takes a line that begins with '#' for a comment (tobj knows only "# ",
        // and files "#like this" it reads as a term of that name).
        let mut unknown: Vec<&String> = m
            .unknown_param
            .keys()
            .filter(|k| !k.starts_with('#'))
            .collect();
        unknown.sort();
        // At most MAX_TERMS terms named, each cut to MAX_ECHO characters.
        const MAX_TERMS: usize = 12;
        let more = unknown.len().saturating_sub(MAX_TERMS);
        ignored.extend(
            unknown
                .into_iter()
                .take(MAX_TERMS)
                .map(|k| clip(k).into_owned()),
        );
        if more > 0 {
            ignored.push(format!("{more} more terms"));
        }
        if !ignored.is_empty() {
            notes.push(format!(
                "{}: material '{}': {} ignored",
                path.display(),
                clip(&m.name),
                ignored.join(", ")
            ));
        }
        Ok(ObjMaterial {
            name: clip(&m.name).into_owned(),
            ka: v(m.ambient),
            kd: v(m.diffuse),
            ks: v(m.specular),
            shininess: m.shininess.map(|s| s as f64),
            texture: albedo,
        })
    }
}

/// One part of an OBJ file: an `o` / `g` group with one material.
#[derive(Clone, Debug)]
pub struct ObjPart {
    /// The group's name (and the material's, where the group has several).
    pub name: String,
    /// Its faces.
    pub mesh: Mesh,
    /// The material its `usemtl` names in the file's `mtllib` (None: none).
    pub material: Option<ObjMaterial>,
}

/// An OBJ file read into its parts.
#[derive(Clone, Debug)]
pub struct ObjFile {
    /// Its parts, in the file's order (at least one).
    pub parts: Vec<ObjPart>,
    /// What of its materials the engine does not shade with, one line per material, and the
    /// material files it names that are missing.
    pub notes: Vec<String>,
    /// The material files (`mtllib`) it names that do not exist: its parts then have no
    /// material of their own, and the scene's is used (refused where the scene gives none).
    pub missing_materials: Vec<std::path::PathBuf>,
    /// The lights it places (a glTF file's KHR_lights_punctual lights, in the file's
    /// coordinates; an OBJ file has none).
    pub lights: Vec<super::Light>,
}