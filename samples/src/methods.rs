//! The methods the benchmark measures, as typed values: a family (one colour in the plots), an
//! option within it (one marker), the parameter along its curve, and what else is drawn of it.
use anisophong::{Edge, Mode, Normals, ShadingOptions, Stage, WalkFallback};

/// A method family: one colour in every plot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    Gouraud,
    Phong,
    Ssaa,
    SampleShading,
    Specaa,
    Aniso,
    /// `--msaa 4`: coverage antialiasing, one shading per pixel per triangle.
    Msaa,
    /// `--pipeline deferred`: a visibility pass, then every pixel shaded once.
    Deferred,
    /// `--taa`: jittered frames accumulated in a history (measured in the bench's motion
    /// sequences, still and turning; their points in the plots).
    Taa,
}

impl Family {
    pub const ALL: [Family; 9] = [
        Family::Gouraud,
        Family::Phong,
        Family::Ssaa,
        Family::SampleShading,
        Family::Specaa,
        Family::Aniso,
        Family::Msaa,
        Family::Deferred,
        Family::Taa,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Family::Gouraud => "gouraud",
            Family::Phong => "phong",
            Family::Ssaa => "ssaa",
            Family::SampleShading => "sample shading 4x",
            Family::Specaa => "specaa",
            Family::Aniso => "aniso",
            Family::Msaa => "msaa4",
            Family::Deferred => "deferred",
            Family::Taa => "taa",
        }
    }

    /// Colours chosen far apart (Okabe-Ito, colour-blind safe), one per family.
    pub fn rgb(self) -> (u8, u8, u8) {
        match self {
            Family::Gouraud => (120, 120, 120),
            Family::Phong => (0, 114, 178),
            Family::Ssaa => (0, 158, 115),
            Family::SampleShading => (204, 121, 167),
            Family::Specaa => (230, 159, 0),
            Family::Aniso => (213, 94, 0),
            Family::Msaa => (86, 180, 233),
            Family::Deferred => (0, 0, 0),
            Family::Taa => (240, 228, 66),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Method {
    pub family: Family,
    /// The option within the family ("linear", "hybrid", "tk21 quadratic"): one marker each.
    pub option: String,
    /// Unique row label: the family, option and parameter.
    pub label: String,
    /// Samples (aniso K, ssaa s x s) along the family's curve.
    pub param: u32,
    pub opts: ShadingOptions,
    /// Its temporal stability is measured (a 32-frame camera slide).
    pub temporal: bool,
    /// It gets a row in the flicker strips.
    pub strip: bool,
}

fn method(family: Family, option: &str, label: String, param: u32, opts: ShadingOptions) -> Method {
    Method {
        family,
        option: option.into(),
        label,
        param,
        opts,
        temporal: false,
        strip: false,
    }
}

impl Method {
    fn temporal(mut self, strip: bool) -> Method {
        self.temporal = true;
        self.strip = strip;
        self
    }
}

/// Every method of the benchmark, in table order.
/// Methods measured only when `bench --only` names them (outside the full run and its
/// tables): `--samples auto --adaptive two-stage` at the full run's three tolerances,
/// hybrid without the subdivision pre-pass (`--max-subdiv 0`; its truth is the loaded mesh's,
/// as the other rows' `loaded_rmse`), `--msaa 4` hybrid and walking at K = 2 and 4, and
/// walking with `--walk-silhouette fallback` at K = 2, 4 and 16, and deferred walking with
/// the passes `--deferred-passes auto` does not pick.
pub fn extras() -> Vec<Method> {
    let mut v: Vec<Method> = [0.01, 0.04, 0.1]
        .into_iter()
        .map(|tolerance| {
            let mut o = ShadingOptions::new(Mode::Aniso);
            (o.adaptive, o.samples, o.tolerance) = (true, 64, tolerance);
            o.adaptive_mode = anisophong::Adaptive::TwoStage;
            method(
                Family::Aniso,
                "hybrid auto two-stage",
                format!("aniso hybrid auto two-stage T={tolerance}"),
                64,
                o,
            )
        })
        .collect();
    for k in [4, 16, 64] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.samples, o.max_subdiv) = (k, 0);
        v.push(method(
            Family::Aniso,
            "hybrid unsubdivided",
            format!("aniso hybrid K={k} unsubdivided"),
            k,
            o,
        ));
    }
    // Walking against hybrid with coverage antialiasing at the small K the full run leaves
    // out (its msaa4 rows: hybrid at K = 16, walking at 1, 4, 16 and 64).
    for (edge, ks) in [(Edge::Hybrid, &[2u32, 4][..]), (Edge::Walk, &[2][..])] {
        for &k in ks {
            let mut o = ShadingOptions::new(Mode::Aniso);
            (o.samples, o.edge, o.msaa) = (k, edge, 4);
            v.push(method(
                Family::Msaa,
                &format!("aniso {edge}"),
                format!("msaa4 aniso {edge} K={k}"),
                k,
                o,
            ));
        }
    }
    // Deferred walking at K = 64 (the full run stops at 16).
    let mut o = ShadingOptions::new(Mode::Aniso);
    o.pipeline = anisophong::RenderPath::Deferred;
    (o.samples, o.edge) = (64, Edge::Walk);
    v.push(method(
        Family::Deferred,
        "walk",
        "deferred walk K=64".into(),
        64,
        o,
    ));
    // Deferred walking with 4 visibility samples per pixel (`--msaa 4`: their triangles join
    // the candidates), at K = 16 and with `--samples auto` up to 16.
    for adaptive in [false, true] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        o.pipeline = anisophong::RenderPath::Deferred;
        (o.samples, o.edge, o.msaa) = (16, Edge::Walk, 4);
        let label = if adaptive {
            (o.adaptive, o.tolerance) = (true, 0.04);
            "deferred walk auto T=0.04 max 16 msaa4"
        } else {
            "deferred walk K=16 msaa4"
        };
        let option = if adaptive {
            "walk auto msaa4"
        } else {
            "walk msaa4"
        };
        v.push(method(Family::Deferred, option, label.into(), 16, o));
    }
    // Deferred walking with the passes its `--deferred-passes auto` does not pick: K = 16 and
    // 64 as wavefront passes, `--samples auto` up to 16 and 64 fused (the same images as the
    // full run's rows; the time of the other structure).
    for (adaptive, most) in [(false, 16), (false, 64), (true, 16), (true, 64)] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        o.pipeline = anisophong::RenderPath::Deferred;
        (o.samples, o.edge, o.adaptive, o.tolerance) = (most, Edge::Walk, adaptive, 0.04);
        let (passes, label) = match (adaptive, most) {
            (false, k) => (
                anisophong::DeferredPasses::Wavefront,
                format!("deferred walk K={k} wavefront"),
            ),
            (true, 16) => (
                anisophong::DeferredPasses::Fused,
                "deferred walk auto T=0.04 max 16 fused".into(),
            ),
            (true, _) => (
                anisophong::DeferredPasses::Fused,
                "deferred walk auto T=0.04 fused".into(),
            ),
        };
        o.deferred_passes = passes;
        let option = if adaptive { "walk auto" } else { "walk" };
        v.push(method(Family::Deferred, option, label, most, o));
    }
    // Walking with the rays that pass over a silhouette given to the fallback (as before the
    // crest), at the K where the crest decided against hybrid (2) and beyond.
    for k in [2, 4, 16] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.samples, o.edge) = (k, Edge::Walk);
        o.walk_silhouette = anisophong::WalkSilhouette::Fallback;
        v.push(method(
            Family::Aniso,
            "walk silhouette-fallback",
            format!("aniso walk K={k} {} silhouette-fallback", o.walk_fallback),
            k,
            o,
        ));
    }
    v
}

/// Every method of the benchmark's full run, in its order: the peers, the footprint method,
/// and the methods with `--msaa 4`.
pub fn all() -> Vec<Method> {
    let mut v = peers();
    v.extend(footprint_methods());
    v.extend(msaa_methods());
    v.extend(deferred_methods());
    v
}

/// The methods of the bench's motion sequences (a camera orbit, still and turning; the
/// peer a game would pick against the method): Phong, specaa, SSAA 2 x 2, the method's best
/// configuration (deferred walking at K = 16, the lowest error of the trade table), and
/// `--taa` over Phong and over that configuration. Labels as the trade table's, TAA's with
/// "taa " before them.
pub fn motion_methods() -> Vec<Method> {
    let phong = ShadingOptions::new(Mode::Phong);
    let specaa = ShadingOptions::new(Mode::Specaa);
    let mut ssaa = ShadingOptions::new(Mode::Ssaa);
    (ssaa.samples, ssaa.normals) = (2, Normals::Quadratic);
    let mut walk = ShadingOptions::new(Mode::Aniso);
    walk.pipeline = anisophong::RenderPath::Deferred;
    (walk.samples, walk.edge) = (16, Edge::Walk);
    let taa = |mut o: ShadingOptions| {
        o.taa = Some(anisophong::options::Taa::default());
        o
    };
    vec![
        method(
            Family::Phong,
            "linear",
            "phong linear".into(),
            1,
            phong.clone(),
        ),
        method(
            Family::Specaa,
            "tk21 linear",
            "specaa tk21".into(),
            1,
            specaa,
        ),
        method(
            Family::Ssaa,
            "quadratic",
            "ssaa 2x2 (quadratic)".into(),
            4,
            ssaa,
        ),
        method(
            Family::Taa,
            "phong",
            "taa phong linear".into(),
            1,
            taa(phong),
        ),
        method(
            Family::Deferred,
            "walk",
            "deferred walk K=16".into(),
            16,
            walk.clone(),
        ),
        method(
            Family::Taa,
            "deferred walk K=16",
            "taa deferred walk K=16".into(),
            16,
            taa(walk),
        ),
    ]
}

/// The methods of the bench's textured scenes (issue 27): Phong with its one fetch trilinear
/// and anisotropic, specaa, SSAA 2 x 2 and 3 x 3 (their fetches anisotropic, the default),
/// the footprint method at K = 16 (hybrid and walking, forward; walking deferred) with the
/// default filter (each sample trilinear over its share of the footprint), and forward walking
/// with every sample's fetch anisotropic instead.
pub fn texture_methods() -> Vec<Method> {
    use anisophong::TextureFilter;
    let mut v = Vec::new();
    for (filter, name) in [
        (TextureFilter::Trilinear, "trilinear"),
        (TextureFilter::Anisotropic, "anisotropic"),
    ] {
        let mut o = ShadingOptions::new(Mode::Phong);
        o.texture_filter = filter;
        v.push(method(Family::Phong, name, format!("phong {name}"), 1, o));
    }
    v.push(method(
        Family::Specaa,
        "tk21 linear",
        "specaa tk21".into(),
        1,
        ShadingOptions::new(Mode::Specaa),
    ));
    for s in [2, 3] {
        let mut o = ShadingOptions::new(Mode::Ssaa);
        (o.samples, o.normals) = (s, Normals::Quadratic);
        v.push(method(
            Family::Ssaa,
            "quadratic",
            format!("ssaa {s}x{s} (quadratic)"),
            s * s,
            o,
        ));
    }
    for edge in [Edge::Hybrid, Edge::Walk] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.samples, o.edge) = (16, edge);
        v.push(method(
            Family::Aniso,
            &edge.to_string(),
            format!("aniso {edge} K=16"),
            16,
            o,
        ));
    }
    let mut o = ShadingOptions::new(Mode::Aniso);
    (o.samples, o.edge, o.texture_filter) = (16, Edge::Walk, TextureFilter::Anisotropic);
    v.push(method(
        Family::Aniso,
        "walk anisotropic fetches",
        "aniso walk K=16 anisotropic fetches".into(),
        16,
        o,
    ));
    for (option, mode, k) in [("phong", Mode::Phong, 1), ("walk", Mode::Aniso, 16)] {
        let mut o = ShadingOptions::new(mode);
        o.pipeline = anisophong::RenderPath::Deferred;
        if mode == Mode::Aniso {
            (o.samples, o.edge) = (k, Edge::Walk);
        }
        let label = if k > 1 {
            format!("deferred {option} K={k}")
        } else {
            format!("deferred {option}")
        };
        v.push(method(Family::Deferred, option, label, k, o));
    }
    v
}

/// The deferred pipeline: Phong, hybrid, and walking with each footprint sample on the
/// surface its ray sees among the 3 x 3 pixels' candidates, at fixed K and with `--samples
/// auto` (the most samples where the 3 x 3 centres saw the background, two objects or an
/// occlusion contour; up to 64, and up to 16).
fn deferred_methods() -> Vec<Method> {
    let mut v = Vec::new();
    for (option, mode, edge, ks) in [
        ("phong", Mode::Phong, Edge::Hybrid, &[1u32][..]),
        ("hybrid", Mode::Aniso, Edge::Hybrid, &[16][..]),
        ("walk", Mode::Aniso, Edge::Walk, &[4, 16][..]),
    ] {
        for &k in ks {
            let mut o = ShadingOptions::new(mode);
            o.pipeline = anisophong::RenderPath::Deferred;
            if mode == Mode::Aniso {
                (o.samples, o.edge) = (k, edge);
            }
            let label = match mode {
                Mode::Phong => "deferred phong".to_string(),
                _ => format!("deferred {option} K={k}"),
            };
            v.push(method(Family::Deferred, option, label, k, o));
        }
    }
    for (tolerance, most) in [(0.01, 64), (0.04, 64), (0.01, 16), (0.04, 16)] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        o.pipeline = anisophong::RenderPath::Deferred;
        (o.adaptive, o.samples, o.tolerance, o.edge) = (true, most, tolerance, Edge::Walk);
        let label = if most == 64 {
            format!("deferred walk auto T={tolerance}")
        } else {
            format!("deferred walk auto T={tolerance} max {most}")
        };
        v.push(method(Family::Deferred, "walk auto", label, most, o));
    }
    v
}

/// Gouraud, Phong (both fields), SSAA, sample shading and specaa.
fn peers() -> Vec<Method> {
    let mut v = vec![method(
        Family::Gouraud,
        "",
        "gouraud".into(),
        1,
        ShadingOptions::new(Mode::Gouraud),
    )
    .temporal(false)];
    for normals in [Normals::Linear, Normals::Quadratic] {
        let mut o = ShadingOptions::new(Mode::Phong);
        o.normals = normals;
        let m = method(
            Family::Phong,
            &normals.to_string(),
            format!("phong {normals}"),
            1,
            o,
        );
        v.push(m.temporal(normals == Normals::Quadratic));
    }
    for s in [2, 3, 4, 6, 8] {
        let mut o = ShadingOptions::new(Mode::Ssaa);
        o.samples = s;
        o.normals = Normals::Quadratic;
        let m = method(
            Family::Ssaa,
            "quadratic",
            format!("ssaa {s}x{s} (quadratic)"),
            s * s,
            o,
        );
        v.push(match s {
            2 => m.temporal(false),
            4 => m.temporal(true),
            _ => m,
        });
    }
    v.push(
        method(
            Family::SampleShading,
            "",
            "sample shading 4x".into(),
            4,
            ShadingOptions::new(Mode::SampleShading),
        )
        .temporal(false),
    );
    for (preset, normals) in [
        ("tk21", Normals::Linear),
        ("tk21", Normals::Quadratic),
        ("filament", Normals::Linear),
    ] {
        let mut o = ShadingOptions::new(Mode::Specaa);
        (o.specaa_sigma2, o.specaa_kappa) =
            anisophong::options::specaa_preset(preset).unwrap_or((0.0, 0.0));
        o.normals = normals;
        let label = if normals == Normals::Linear {
            format!("specaa {preset}")
        } else {
            format!("specaa {preset} {normals}")
        };
        let m = method(Family::Specaa, &format!("{preset} {normals}"), label, 1, o);
        v.push(if preset == "tk21" {
            m.temporal(normals == Normals::Linear)
        } else {
            m
        });
    }
    v
}

/// aniso: each edge policy and K, walking with each fallback, the storage stage, and
/// `--samples auto` at three tolerances.
fn footprint_methods() -> Vec<Method> {
    let mut v = Vec::new();
    for edge in [Edge::Hybrid, Edge::Clip, Edge::Enlarged] {
        for k in [1, 2, 4, 8, 16, 32, 64] {
            let mut o = ShadingOptions::new(Mode::Aniso);
            o.samples = k;
            o.edge = edge;
            let m = method(
                Family::Aniso,
                &edge.to_string(),
                format!("aniso {edge} K={k}"),
                k,
                o,
            );
            v.push(match (edge, k) {
                (Edge::Hybrid, 4) | (Edge::Clip, 16) => m.temporal(false),
                (Edge::Hybrid, 16 | 64) => m.temporal(true),
                _ => m,
            });
        }
    }
    let default = ShadingOptions::new(Mode::Aniso).walk_fallback;
    for fallback in WalkFallback::ALL {
        // (K = 1 is the pixel centre, inside its triangle: hybrid K = 1.)
        let ks: &[u32] = if *fallback == default {
            &[2, 4, 8, 16, 32, 64]
        } else {
            &[4, 16, 64]
        };
        for &k in ks {
            let mut o = ShadingOptions::new(Mode::Aniso);
            o.samples = k;
            o.edge = Edge::Walk;
            o.walk_fallback = *fallback;
            let option = format!("walk {fallback}");
            let m = method(
                Family::Aniso,
                &option,
                format!("aniso walk K={k} {fallback}"),
                k,
                o,
            );
            v.push(if *fallback == default && matches!(k, 16 | 64) {
                m.temporal(true)
            } else {
                m
            });
        }
    }
    for k in [1, 4, 16, 64] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        o.samples = k;
        o.stage = Stage::Storage;
        v.push(method(
            Family::Aniso,
            "hybrid storage",
            format!("aniso hybrid K={k} storage"),
            k,
            o,
        ));
    }
    // --samples auto at three tolerances (each pixel takes the K it needs, up to 64).
    for tolerance in [0.01, 0.04, 0.1] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.adaptive, o.samples, o.tolerance) = (true, 64, tolerance);
        v.push(method(
            Family::Aniso,
            "hybrid auto",
            format!("aniso hybrid auto T={tolerance}"),
            64,
            o,
        ));
    }
    v
}

/// `--msaa 4`: coverage at 4 samples, shading once per pixel per triangle.
fn msaa_methods() -> Vec<Method> {
    let mut v = Vec::new();
    let msaa = |o: &mut ShadingOptions| o.msaa = 4;
    let mut phong = ShadingOptions::new(Mode::Phong);
    msaa(&mut phong);
    v.push(method(
        Family::Msaa,
        "phong",
        "msaa4 phong".into(),
        1,
        phong,
    ));
    let mut specaa = ShadingOptions::new(Mode::Specaa);
    msaa(&mut specaa);
    v.push(method(
        Family::Msaa,
        "specaa tk21",
        "msaa4 specaa tk21".into(),
        1,
        specaa,
    ));
    let mut hybrid = ShadingOptions::new(Mode::Aniso);
    msaa(&mut hybrid);
    v.push(method(
        Family::Msaa,
        "aniso hybrid",
        "msaa4 aniso hybrid K=16".into(),
        16,
        hybrid,
    ));
    for k in [1, 4, 16, 64] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.samples, o.edge) = (k, Edge::Walk);
        msaa(&mut o);
        v.push(method(
            Family::Msaa,
            "aniso walk",
            format!("msaa4 aniso walk K={k}"),
            k,
            o,
        ));
    }
    let mut whole = ShadingOptions::new(Mode::Aniso);
    (whole.samples, whole.edge, whole.footprint_coverage) = (16, Edge::Walk, false);
    msaa(&mut whole);
    v.push(method(
        Family::Msaa,
        "walk whole footprint",
        "msaa4 aniso walk K=16 whole footprint".into(),
        16,
        whole,
    ));
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every method the bench and the profile run is one the engine takes: valid options,
    /// no field set that does not apply to its mode (`ShadingOptions::applies`).
    #[test]
    fn every_methods_options_are_valid() {
        for m in all()
            .into_iter()
            .chain(extras())
            .chain(motion_methods())
            .chain(texture_methods())
        {
            m.opts
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", m.label));
        }
    }
}
