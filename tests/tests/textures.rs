//! Albedo textures (issue 27): the checker plane as OBJ + MTL and as glTF (data-URI buffer and
//! image, a node scale) renders the same image; the truth agrees with an independent
//! box-filtered truth computed here from the plane's equation and the PNG's texels; the
//! footprint method is closer to that than Phong; BoxTextured renders with its texture in
//! every mode, forward and deferred. Validation on throughout (the harness fails on any
//! message).
use anisophong::eval::truth::{self, TruthOptions};
use anisophong::options::TextureFilter;
use anisophong::{prepare, Edge, Mode, RenderPath, Scene, ShadingOptions};
use anisophong_tests::{rmse, scenes_dir, Harness};
use glam::{DVec2, DVec3};

/// Test size: half the scenes' 320 x 240.
const SIZE: (u32, u32) = (160, 120);

fn load(name: &str) -> Scene {
    Scene::load(&scenes_dir().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn aniso_walk() -> ShadingOptions {
    let mut o = ShadingOptions::new(Mode::Aniso);
    o.samples = 16;
    o.edge = Edge::Walk;
    o
}

fn mean_abs_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs() as f64).sum::<f64>())
        .sum();
    sum / (3 * a.len()) as f64
}

#[test]
fn the_obj_and_gltf_planes_render_the_same_image() {
    let h = Harness::new();
    let obj = load("textured-plane.toml");
    let gltf = load("checker-plane-gltf.toml");
    // The same texture, UVs (OBJ's v flipped, glTF's as is) and material terms from two files
    // (ks and the shininess from the scenes, the same in both).
    for s in [&obj, &gltf] {
        assert_eq!(s.objects.len(), 1);
        let o = &s.objects[0];
        let t = o.texture.as_ref().expect("textured");
        assert_eq!((t.width(), t.height()), (64, 64));
        assert!((o.material.kd - DVec3::splat(0.9)).length() < 1e-6);
        assert!((o.material.ka - DVec3::splat(0.9)).length() < 1e-6);
        assert!((o.material.ks - DVec3::splat(0.5)).length() < 1e-6);
        assert!((o.material.shininess - 60.0).abs() < 1e-6);
    }
    let mut modes = vec![ShadingOptions::new(Mode::Phong), aniso_walk()];
    let mut deferred = aniso_walk();
    deferred.pipeline = RenderPath::Deferred;
    modes.push(deferred);
    for o in &modes {
        let (a, _, _) = h.render(&obj, o, SIZE);
        let (b, _, _) = h.render(&gltf, o, SIZE);
        let d = mean_abs_diff(&a.radiance, &b.radiance);
        assert!(d <= 1e-3, "{:?} {:?}: mean difference {d}", o.mode, o.edge);
        // And it is textured: both checks' colours are in the image.
        let blue = a.radiance.iter().filter(|p| p[2] > 1.5 * p[0]).count();
        let warm = a.radiance.iter().filter(|p| p[0] > 1.5 * p[2]).count();
        assert!(blue > 500 && warm > 500, "{blue} blue, {warm} warm pixels");
    }
}

/// The box-filtered image of the checker plane computed from its definition alone (y = 0,
/// |x|, |z| <= 2, uv = (x + 2, z + 2) repeating over the 64 x 64 PNG, normal +y), `n` x `n`
/// stratified samples per pixel, shaded with formula (1) under the scene's lights, the PNG
/// decoded and filtered bilinearly here: no engine code but the scene file's parsing.
fn independent_truth(scene: &Scene, (w, h): (u32, u32), n: u32) -> Vec<[f32; 4]> {
    let png = image::open(scenes_dir().join("../models/checker.png"))
        .unwrap()
        .to_rgb8();
    let decode = |c: u8| {
        let c = c as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let (tw, th) = (png.width() as i64, png.height() as i64);
    let texel = |i: i64, j: i64| {
        let p = png.get_pixel(i.rem_euclid(tw) as u32, j.rem_euclid(th) as u32);
        DVec3::new(decode(p[0]), decode(p[1]), decode(p[2]))
    };
    let bilinear = |uv: DVec2| {
        let (x, y) = (uv.x * tw as f64 - 0.5, uv.y * th as f64 - 0.5);
        let (i, j) = (x.floor(), y.floor());
        let (fx, fy) = (x - i, y - j);
        let (i, j) = (i as i64, j as i64);
        (texel(i, j) * (1.0 - fx) + texel(i + 1, j) * fx) * (1.0 - fy)
            + (texel(i, j + 1) * (1.0 - fx) + texel(i + 1, j + 1) * fx) * fy
    };
    let c = &scene.camera;
    let forward = (c.target - c.eye).normalize();
    let right = forward.cross(c.up).normalize();
    let up = right.cross(forward);
    let sy = (c.fov_y_deg.to_radians() * 0.5).tan();
    let sx = sy * w as f64 / h as f64;
    let m = &scene.objects[0].material;
    let lights: Vec<(DVec3, DVec3)> = scene
        .lights
        .iter()
        .map(|l| match l.kind {
            anisophong::scene::LightKind::Directional(d) => (d.normalize(), l.intensity),
            _ => panic!("the plane scene has directional lights only"),
        })
        .collect();
    let mut out = Vec::with_capacity((w * h) as usize);
    for py in 0..h {
        for px in 0..w {
            let mut sum = DVec3::ZERO;
            let mut hits = 0;
            for k in 0..n * n {
                let s = DVec2::new(
                    px as f64 + ((k % n) as f64 + 0.5) / n as f64,
                    py as f64 + ((k / n) as f64 + 0.5) / n as f64,
                );
                let ndc = DVec2::new(2.0 * s.x / w as f64 - 1.0, 1.0 - 2.0 * s.y / h as f64);
                let d = forward + right * (ndc.x * sx) + up * (ndc.y * sy);
                if d.y >= 0.0 {
                    continue;
                }
                let x = c.eye + d * (-c.eye.y / d.y);
                if x.x.abs() > 2.0 || x.z.abs() > 2.0 {
                    continue;
                }
                let a = bilinear(DVec2::new(x.x + 2.0, x.z + 2.0));
                let normal = DVec3::Y;
                let v = (c.eye - x).normalize();
                let mut col = scene.ambient * m.ka * a;
                for &(l, il) in &lights {
                    let ndl = normal.dot(l);
                    if ndl <= 0.0 {
                        continue;
                    }
                    let hv = (l + v).normalize();
                    let spec = normal.dot(hv).max(0.0).powf(m.shininess);
                    col += il * (m.kd * a * ndl + m.ks * spec);
                }
                sum += col;
                hits += 1;
            }
            let v = sum / (n * n) as f64;
            out.push([
                v.x as f32,
                v.y as f32,
                v.z as f32,
                hits as f32 / (n * n) as f32,
            ]);
        }
    }
    out
}

#[test]
fn the_truth_agrees_with_an_independent_one_and_the_method_is_closer_to_it_than_phong() {
    // The plane with its highlight (the scene's ks 0.5, n = 60).
    let scene = load("textured-plane.toml");
    let independent = independent_truth(&scene, SIZE, 16);
    let all = vec![true; independent.len()];
    let prepared = truth::prepare_mesh(&scene, 0, SIZE).unwrap_or_else(|e| panic!("{e}"));
    let t = truth::render(&prepared, &TruthOptions::default(), false).unwrap();
    let agreement = rmse(&t.radiance, &independent, &all);
    assert!(
        agreement <= 3e-3,
        "truth against the independent one: RMSE {agreement}"
    );
    let h = Harness::new();
    let mut errors = Vec::new();
    // The default (Phong's one fetch anisotropic, the footprint's samples trilinear), and
    // trilinear for both.
    for filter in [TextureFilter::Auto, TextureFilter::Trilinear] {
        let mut phong = ShadingOptions::new(Mode::Phong);
        phong.texture_filter = filter;
        let mut walk = aniso_walk();
        walk.texture_filter = filter;
        let (p, _, _) = h.render(&scene, &phong, SIZE);
        let (a, _, _) = h.render(&scene, &walk, SIZE);
        let (ep, ea) = (
            rmse(&p.radiance, &independent, &all),
            rmse(&a.radiance, &independent, &all),
        );
        errors.push((filter, ep, ea));
        assert!(
            ea < ep,
            "{filter:?}: aniso walk K = 16 {ea} against Phong {ep}"
        );
    }
    eprintln!("truth RMSE {agreement:.5}; (filter, Phong, aniso walk): {errors:?}");
}

#[test]
fn box_textured_renders_with_its_texture_in_every_mode_forward_and_deferred() {
    let h = Harness::new();
    let scene = load("box-textured.toml");
    let mut untextured = scene.clone();
    untextured.objects[0].texture = None;
    let phong = ShadingOptions::new(Mode::Phong);
    let (reference, stats, _) = h.render(&scene, &phong, SIZE);
    let (plain, plain_stats, _) = h.render(&untextured, &phong, SIZE);
    // The stats say what is on the GPU: one 211 x 211 layer and its 8 levels; nothing where
    // the scene has no texture.
    let t = stats.textures.expect("texture stats");
    assert_eq!((t.layers, t.width, t.height, t.levels), (1, 211, 211, 8));
    assert!(t.anisotropy >= 1.0);
    assert!(plain_stats.textures.is_none());
    // The texture changes the image (the logo's blue and green on white).
    let textured_diff = mean_abs_diff(&reference.radiance, &plain.radiance);
    assert!(textured_diff > 0.03, "texture's effect {textured_diff}");
    let mut cases: Vec<ShadingOptions> =
        Mode::ALL.iter().map(|&m| ShadingOptions::new(m)).collect();
    cases.push(aniso_walk());
    let mut msaa = ShadingOptions::new(Mode::Phong);
    msaa.msaa = 4;
    cases.push(msaa);
    for mode in [Mode::Phong, Mode::Aniso, Mode::Specaa] {
        let mut d = ShadingOptions::new(mode);
        d.pipeline = RenderPath::Deferred;
        cases.push(d);
    }
    let mut dw = aniso_walk();
    dw.pipeline = RenderPath::Deferred;
    cases.push(dw);
    for o in &cases {
        let (f, _, _) = h.render(&scene, o, SIZE);
        assert!(f.radiance.iter().all(|p| p.iter().all(|c| c.is_finite())));
        // Each mode's image is Phong's textured one up to its antialiasing, far nearer to it
        // than the untextured image is.
        let d = mean_abs_diff(&f.radiance, &reference.radiance);
        assert!(
            d < textured_diff / 3.0,
            "{:?} {:?} {:?}: {d} from textured Phong ({textured_diff} untextured)",
            o.mode,
            o.edge,
            o.pipeline
        );
    }
}

#[test]
fn a_scene_can_give_an_object_its_texture_and_the_truth_key_sees_it() {
    let dir = scenes_dir();
    let text = std::fs::read_to_string(dir.join("textured-plane.toml"))
        .unwrap()
        .replace(
            "shininess = 60.0",
            "shininess = 60.0\ntexture = \"../models/BoxTextured-logo.png\"",
        );
    // A missing texture file is one sentence naming it.
    let e = Scene::parse(&text, &dir.join("t.toml"), &dir)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("BoxTextured-logo.png") && e.contains("texture"),
        "{e}"
    );
    let text = text.replace("BoxTextured-logo.png", "checker.png");
    let s = Scene::parse(&text, &dir.join("t.toml"), &dir).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.objects[0].texture.is_some());
    // One texture file is decoded once for the whole scene: the scene's key and another
    // object's map_Kd naming the same file share it (one layer on the GPU).
    let both = format!("{text}\n[[objects]]\nmesh = \"../models/checker-plane.obj\"\n");
    let s2 = Scene::parse(&both, &dir.join("t.toml"), &dir).unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (&s2.objects[0].texture, &s2.objects[1].texture);
    assert!(std::sync::Arc::ptr_eq(
        a.as_ref().unwrap(),
        b.as_ref().unwrap()
    ));
    // The truth's cache key depends on the texture.
    let mut other = s.clone();
    other.objects[0].texture = None;
    let o = ShadingOptions::new(Mode::Phong);
    let (a, b) = (
        prepare(&s, &o, Some((8, 8))).unwrap(),
        prepare(&other, &o, Some((8, 8))).unwrap(),
    );
    let t = TruthOptions::default();
    assert_ne!(truth::cache_key(&a, &t), truth::cache_key(&b, &t));
}

#[test]
fn the_cpu_twin_samples_the_same_texture_as_the_gpu() {
    let h = Harness::new();
    let mut modes: Vec<ShadingOptions> = [Mode::Gouraud, Mode::Phong, Mode::Specaa, Mode::Aniso]
        .into_iter()
        .map(ShadingOptions::new)
        .collect();
    modes.push(aniso_walk());
    let mut d = aniso_walk();
    d.pipeline = RenderPath::Deferred;
    modes.push(d);
    let mut dp = ShadingOptions::new(Mode::Phong);
    dp.pipeline = RenderPath::Deferred;
    modes.push(dp);
    for name in ["textured-plane.toml", "box-textured.toml"] {
        let scene = load(name);
        let mut plain = scene.clone();
        plain.objects[0].texture = None;
        for mut o in modes.clone() {
            // The twin's filter is trilinear (an anisotropic one is the device's own): it
            // refuses the others in one sentence.
            let p = prepare(&scene, &o, Some(SIZE)).unwrap();
            let e = anisophong::eval::reference::render(&p, &o)
                .unwrap_err()
                .to_string();
            assert!(e.contains("texture_filter trilinear"), "{e}");
            o.texture_filter = TextureFilter::Trilinear;
            let (gpu, _, prepared) = h.render(&scene, &o, SIZE);
            let cpu = anisophong::eval::reference::render(&prepared, &o).unwrap();
            let covered: Vec<bool> = cpu.radiance.iter().map(|p| p[3] > 0.0).collect();
            let e = rmse(&gpu.radiance, &cpu.radiance, &covered);
            // Untextured, the twin is far off: the agreement is the texture's.
            let pp = prepare(&plain, &o, Some(SIZE)).unwrap();
            let untextured = anisophong::eval::reference::render(&pp, &o).unwrap();
            let far = rmse(&gpu.radiance, &untextured.radiance, &covered);
            // Not bit for bit: the GPU's interpolated pipeline takes the fetch's level of
            // detail from the quad's differences, the twin from the plane's Jacobian at the
            // pixel, and the device's filter weights are fixed point (`--nocapture` prints
            // each mode's figure; README.md, "Textures").
            eprintln!(
                "{name} {:?} {:?} {:?}: twin {e:.5}, untextured {far:.5}",
                o.mode, o.edge, o.pipeline
            );
            assert!(
                e < 3e-3 && e < far / 10.0,
                "{name} {:?} {:?} {:?}: twin {e}, untextured {far}",
                o.mode,
                o.edge,
                o.pipeline
            );
        }
    }
}

#[test]
fn a_texture_seen_edge_on_or_far_from_the_origin_stays_finite() {
    // The plane seen from 1e-3 and 1e-5 above it (the rays' gradients of uv grow without
    // bound towards the horizon: the level of detail clamps at the last level), and the whole
    // scene moved 1e5 away from the origin; every mode's image finite, validation on.
    let h = Harness::new();
    let base = load("textured-plane.toml");
    let mut cases = Vec::new();
    for height in [1e-3, 1e-5] {
        let mut s = base.clone();
        s.camera.eye.y = height;
        s.camera.target.y = height;
        cases.push(s);
    }
    let mut far = base.clone();
    let shift = DVec3::new(1e5, 0.0, -1e5);
    far.camera.eye += shift;
    far.camera.target += shift;
    far.objects[0].transform = glam::DMat4::from_translation(shift) * far.objects[0].transform;
    cases.push(far);
    let mut modes: Vec<ShadingOptions> =
        Mode::ALL.iter().map(|&m| ShadingOptions::new(m)).collect();
    modes.push(aniso_walk());
    let mut d = aniso_walk();
    d.pipeline = RenderPath::Deferred;
    modes.push(d);
    for s in &cases {
        for o in &modes {
            let (f, _, _) = h.render(s, o, (80, 60));
            let bad = f
                .radiance
                .iter()
                .filter(|p| !p.iter().all(|c| c.is_finite()))
                .count();
            assert_eq!(
                bad, 0,
                "{:?} {:?} {:?}: {bad} non-finite pixels",
                o.mode, o.edge, o.pipeline
            );
        }
    }
}

#[test]
fn a_texture_too_large_for_the_device_is_refused_before_any_gpu_work() {
    // A 16384 x 16384 texture (its texels never read: the check comes first) on lavapipe's
    // 2 GiB heap: the array, its mips and its staging copy are more than the heap.
    let h = Harness::new();
    let mut s = load("textured-plane.toml");
    s.objects[0].texture = Some(std::sync::Arc::new(anisophong::scene::texture::Texture {
        name: "huge".into(),
        levels: vec![anisophong::scene::texture::Level {
            width: 16384,
            height: 16384,
            texels: Vec::new(),
        }],
    }));
    let o = ShadingOptions::new(Mode::Phong);
    let p = prepare(&s, &o, Some((64, 48))).unwrap();
    let t = anisophong::render::Technique::new(&o).unwrap();
    let bytes = anisophong::render::texture_bytes(&p, 81, 128);
    assert!(bytes > 2 * 16384 * 16384 * 4, "{bytes}");
    match h.renderer().check(&p, &t) {
        Err(e) => assert!(e.to_string().contains("MiB"), "{e}"),
        // A device with a heap larger than that takes it.
        Ok(()) => assert!(bytes < 64 << 30),
    }
}

#[test]
fn textures_of_different_sizes_share_one_array_and_the_truth_reads_what_the_gpu_does() {
    // Two planes, one with the 64 x 64 checker, one with the 211 x 211 logo: prepared, both
    // are 211 x 211 (one array layer each), and the object's texture is the scaled one, so the
    // truth and the twin read the GPU's texels.
    let dir = scenes_dir();
    let text = std::fs::read_to_string(dir.join("textured-plane.toml")).unwrap();
    let second = "\n[[objects]]\nmesh = \"../models/BoxTextured.gltf\"\ntranslate = [0.0, 0.3, -1.0]\n\
                  [objects.material]\nka = [1.0, 1.0, 1.0]\nkd = [1.0, 1.0, 1.0]\nks = [0.0, 0.0, 0.0]\n\
                  shininess = 1.0\n";
    let s = Scene::parse(&(text + second), &dir.join("two.toml"), &dir)
        .unwrap_or_else(|e| panic!("{e}"));
    let o = ShadingOptions::new(Mode::Phong);
    let p = prepare(&s, &o, Some(SIZE)).unwrap();
    assert_eq!(p.textures.len(), 2);
    for (obj, t) in p.objects.iter().zip(&p.textures) {
        let own = obj.texture.as_ref().unwrap();
        assert!(std::sync::Arc::ptr_eq(own, t));
        assert_eq!((own.width(), own.height()), (211, 211));
    }
    let h = Harness::new();
    let (f, stats, _) = h.render(&s, &o, SIZE);
    assert_eq!(stats.textures.map(|t| (t.layers, t.width)), Some((2, 211)));
    assert!(f.radiance.iter().all(|p| p.iter().all(|c| c.is_finite())));
}
