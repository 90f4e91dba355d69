//! The renderer's side of the shader interface agrees with the GLSL: every specialization
//! constant struct's ids and names are the shader's `layout(constant_id = N) const` lines, the
//! codes of each option are those the declaration's comment spells (`// 0 = clip, 1 = ...`),
//! and the push-constant block has the size of the Rust struct. Reordering an enum's variants
//! or a struct's fields without the shader fails here.
use std::str::FromStr;

use anisophong::render::interface::{
    codes, FootprintConstants, GeometryConstants, InterpolatedConstants, InterpolatedMode,
    PushConstants, SpecConstants, VertexConstants,
};
use anisophong::render::shaders::LIBRARY;
use anisophong::{Bary, Edge, Footprint, Normals, Pattern, WalkFallback, WalkSilhouette};

fn source(name: &str) -> &'static str {
    LIBRARY
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .unwrap_or_else(|| panic!("no shader {name}"))
}

/// The text of `name` with its `#include "..."` lines replaced by the files they name (each
/// once, paths relative to the including file), as the shader compiler sees it.
fn expanded(name: &str, seen: &mut Vec<String>) -> String {
    if seen.iter().any(|n| n == name) {
        return String::new();
    }
    seen.push(name.to_string());
    let dir = name.rsplit_once('/').map_or("", |(d, _)| d);
    source(name)
        .lines()
        .map(|l| match l.trim().strip_prefix("#include \"") {
            Some(rest) => {
                let file = rest.trim_end_matches('"');
                let path = if dir.is_empty() {
                    file.to_string()
                } else {
                    format!("{dir}/{file}")
                };
                expanded(&path, seen)
            }
            None => format!("{l}\n"),
        })
        .collect()
}

/// (id, name, comment) of each `layout(constant_id = N) const TYPE NAME = V; // comment` of
/// the shader and the files it includes.
fn declarations(shader: &str) -> Vec<(u32, String, String)> {
    expanded(shader, &mut Vec::new())
        .lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("layout(constant_id = ")?;
            let (id, rest) = rest.split_once(')')?;
            let decl = rest.trim().strip_prefix("const")?.trim();
            let (_ty, decl) = decl.split_once(' ')?;
            let (name, after) = decl.split_once('=')?;
            let comment = after.split_once("//").map_or("", |(_, c)| c).trim();
            Some((
                id.trim().parse().ok()?,
                name.trim().to_string(),
                comment.to_string(),
            ))
        })
        .collect()
}

fn check<S: SpecConstants>() {
    let glsl: Vec<(u32, String)> = declarations(S::SHADER)
        .into_iter()
        .map(|(id, name, _)| (id, name))
        .collect();
    let rust: Vec<(u32, String)> = S::IDS.iter().map(|&(id, n)| (id, n.to_string())).collect();
    assert_eq!(
        rust,
        glsl,
        "{}: specialization constants disagree",
        S::SHADER
    );
    assert_eq!(std::mem::size_of::<S>(), 4 * S::IDS.len(), "{}", S::SHADER);
}

#[test]
fn specialization_constants_match_the_shaders() {
    check::<FootprintConstants>();
    check::<GeometryConstants>();
    check::<InterpolatedConstants>();
    check::<VertexConstants>();
}

/// The `N = word` pairs of a declaration's comment.
fn codes_in(shader: &str, constant: &str) -> Vec<(u32, String)> {
    let (_, _, comment) = declarations(shader)
        .into_iter()
        .find(|(_, n, _)| n == constant)
        .unwrap_or_else(|| panic!("{shader}: no constant {constant}"));
    comment
        .split(',')
        .filter_map(|part| {
            let (v, word) = part.split_once('=')?;
            let word = word.split_whitespace().next()?;
            Some((v.trim().parse().ok()?, word.to_string()))
        })
        .collect()
}

fn check_codes<T: FromStr>(constant: &str, code: impl Fn(T) -> u32, expect: usize)
where
    T::Err: std::fmt::Debug,
{
    let pairs = codes_in("anisotropic.frag", constant);
    assert_eq!(pairs.len(), expect, "{constant}: {pairs:?}");
    for (value, word) in pairs {
        let option: T = word.parse().unwrap();
        assert_eq!(
            code(option),
            value,
            "{constant}: '{word}' is {value} in the shader"
        );
    }
}

#[test]
fn option_codes_match_the_shader_comments() {
    check_codes::<Normals>("NORMALS", codes::normals, 2);
    check_codes::<Edge>("EDGE", codes::edge, 4);
    check_codes::<WalkFallback>("WALK_FALLBACK", codes::walk_fallback, 3);
    check_codes::<WalkSilhouette>("WALK_SILHOUETTE", codes::walk_silhouette, 2);
    check_codes::<Footprint>("FOOTPRINT", codes::footprint, 2);
    check_codes::<Pattern>("PATTERN", codes::pattern, 2);
    check_codes::<Bary>("BARY", codes::bary, 2);
    // `--samples auto`'s choice (0, a fixed K, has no option value) and the texture filter,
    // which interpolated.frag reads too.
    check_codes::<anisophong::Adaptive>("ADAPTIVE", codes::adaptive, 2);
    check_codes::<anisophong::TextureFilter>("TEXTURE_FILTER", codes::texture_filter, 3);
    assert_eq!(
        codes_in("interpolated.frag", "TEXTURE_FILTER"),
        codes_in("anisotropic.frag", "TEXTURE_FILTER")
    );
    let modes = codes_in("interpolated.frag", "MODE");
    let rust = [
        (InterpolatedMode::Gouraud, "gouraud"),
        (InterpolatedMode::Phong, "phong"),
        (InterpolatedMode::Specaa, "specaa"),
    ];
    assert_eq!(modes.len(), rust.len());
    for (mode, word) in rust {
        assert!(
            modes.contains(&(mode as u32, word.to_string())),
            "MODE {word} is not {} in interpolated.frag: {modes:?}",
            mode as u32
        );
    }
}

#[test]
fn the_push_constant_block_has_the_rust_size() {
    let text = source("include/frame.glsl");
    let start = text
        .find("layout(push_constant) uniform Push {")
        .expect("push block");
    let end = start + text[start..].find("} push;").expect("end of push block");
    let fields = text[start..end]
        .lines()
        .skip(1)
        .filter(|l| {
            let t = l.trim();
            t.starts_with("uint ") || t.starts_with("float ") || t.starts_with("int ")
        })
        .count();
    assert_eq!(4 * fields, std::mem::size_of::<PushConstants>());
}

/// (name, offset, size) of each member of the push-constant block of `shader` (std430 rules
/// for the types the engine's blocks use: mat4, vec4 and 4-byte scalars).
fn push_block(shader: &str) -> Vec<(String, usize, usize)> {
    let text = source(shader);
    let start = text
        .find("layout(push_constant) uniform Push {")
        .expect("push block");
    let end = start + text[start..].find("} push;").expect("end of push block");
    let mut offset = 0usize;
    text[start..end]
        .lines()
        .skip(1)
        .filter_map(|l| {
            let code = l.split("//").next()?.trim();
            let (ty, name) = code.strip_suffix(';')?.split_once(' ')?;
            let (size, align) = match ty {
                "mat4" => (64, 16),
                "vec4" => (16, 16),
                "float" | "uint" | "int" => (4, 4),
                other => panic!("{shader}: push member of type {other}"),
            };
            offset = offset.div_ceil(align) * align;
            let member = (name.trim().to_string(), offset, size);
            offset += size;
            Some(member)
        })
        .collect()
}

/// TAA's push constants: every member of taa.comp's block at the offset, and of the size, of
/// the Rust field of the same name (integers as integers, no values packed into vectors).
#[test]
fn the_taa_push_constants_match_the_glsl_block_field_by_field() {
    use anisophong::render::interface::TaaPush;
    use std::mem::{offset_of, size_of};
    let rust = [
        ("reproject", offset_of!(TaaPush, reproject), 64),
        ("alpha", offset_of!(TaaPush, alpha), 4),
        ("near", offset_of!(TaaPush, near), 4),
        ("far", offset_of!(TaaPush, far), 4),
        ("depth_agreement", offset_of!(TaaPush, depth_agreement), 4),
        ("gamma", offset_of!(TaaPush, gamma), 4),
        ("history_valid", offset_of!(TaaPush, history_valid), 4),
        ("depth_scale", offset_of!(TaaPush, depth_scale), 4),
        ("clip", offset_of!(TaaPush, clip), 4),
        ("motion", offset_of!(TaaPush, motion), 4),
        ("pad0", offset_of!(TaaPush, pad), 4),
        ("pad1", offset_of!(TaaPush, pad) + 4, 4),
        ("pad2", offset_of!(TaaPush, pad) + 8, 4),
    ]
    .map(|(n, o, s)| (n.to_string(), o, s));
    assert_eq!(push_block("taa.comp"), rust.to_vec());
    let last = rust.last().unwrap();
    assert_eq!(size_of::<TaaPush>(), last.1 + last.2);
}

/// The value of `const float NAME = V;` in a GLSL source.
fn float_constant(text: &str, name: &str) -> f64 {
    let decl = format!("const float {name} = ");
    let at = text.find(&decl).unwrap_or_else(|| panic!("no {decl}")) + decl.len();
    let rest = &text[at..];
    rest[..rest.find(';').expect("end")]
        .trim()
        .parse()
        .expect("a number")
}

/// The thresholds a shader and its CPU twin (or the renderer) share are one value each: the
/// GLSL constants equal the Rust ones (issue 39, item 4).
#[test]
fn named_thresholds_are_the_same_in_the_shaders_and_the_engine() {
    assert_eq!(
        float_constant(source("include/candidates.glsl"), "CONTOUR_DEPTH"),
        anisophong::render::interface::CONTOUR_DEPTH
    );
    assert_eq!(
        float_constant(source("include/candidates.glsl"), "FRONT_GAP"),
        anisophong::eval::deferred::FRONT_GAP
    );
    assert_eq!(
        float_constant(source("taa.comp"), "DILATE_DEPTH"),
        anisophong::render::taa::DILATE_DEPTH
    );
}

/// The `const int NAME = V, ...;` integers of a GLSL source (a declaration may span lines).
fn int_constants(text: &str) -> Vec<(String, usize)> {
    text.match_indices("const int ")
        .filter_map(|(i, m)| {
            let rest = &text[i + m.len()..];
            Some(&rest[..rest.find(';')?])
        })
        .flat_map(|decl| decl.split(','))
        .filter_map(|part| {
            let (name, value) = part.split_once('=')?;
            Some((name.trim().to_string(), value.trim().parse().ok()?))
        })
        .collect()
}

#[test]
fn the_triangle_records_texels_are_the_rust_layout() {
    use anisophong::render::interface::{GpuTriangle, TRIANGLE_TEXELS};
    use std::mem::offset_of;
    let glsl = int_constants(source("include/triangle_data.glsl"));
    let get = |name: &str| {
        glsl.iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
            .unwrap_or_else(|| panic!("triangle_data.glsl: no {name} in {glsl:?}"))
    };
    assert_eq!(get("TRIANGLE_TEXELS"), TRIANGLE_TEXELS);
    assert_eq!(std::mem::size_of::<GpuTriangle>(), 16 * TRIANGLE_TEXELS);
    let fields = [
        ("TEXEL_A", offset_of!(GpuTriangle, a)),
        ("TEXEL_G", offset_of!(GpuTriangle, g)),
        ("TEXEL_N", offset_of!(GpuTriangle, n)),
        ("TEXEL_M", offset_of!(GpuTriangle, m)),
        ("TEXEL_PE", offset_of!(GpuTriangle, pe)),
        ("TEXEL_NE", offset_of!(GpuTriangle, ne)),
        ("TEXEL_ME", offset_of!(GpuTriangle, me)),
        ("TEXEL_BC", offset_of!(GpuTriangle, bc)),
        ("TEXEL_ADJ", offset_of!(GpuTriangle, adjacency)),
    ];
    for (name, offset) in fields {
        assert_eq!(16 * get(name), offset, "{name}");
    }
}

/// Every name a shader tests with `#ifdef`, `#ifndef`, `#if` or `defined()` is one the typed
/// variant sets (`render::variant::DEFINES`), an include guard (`*_GLSL`) or a guard's
/// `NO_GUARD_<NAME>`: a define the Rust side cannot set is a dead variant.
#[test]
fn every_define_the_shaders_test_is_a_known_variant() {
    let mut unknown = Vec::new();
    let mut seen = 0;
    for (name, text) in LIBRARY {
        for line in text.lines().map(str::trim) {
            let rest = ["#ifdef ", "#ifndef ", "#if "]
                .iter()
                .find_map(|p| line.strip_prefix(p));
            let Some(rest) = rest else { continue };
            let rest = rest
                .replace("defined(", " ")
                .replace(['(', ')', '!', '&', '|'], " ");
            for word in rest.split_whitespace() {
                if !word.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
                    continue; // a number or an operator
                }
                seen += 1;
                let known = anisophong::render::variant::DEFINES.contains(&word)
                    || word.ends_with("_GLSL")
                    || word.starts_with("NO_GUARD_");
                if !known {
                    unknown.push(format!("{name}: {word}"));
                }
            }
        }
    }
    assert!(seen > 20, "only {seen} names found: is the scan right?");
    assert!(unknown.is_empty(), "defines no variant sets: {unknown:?}");
}
