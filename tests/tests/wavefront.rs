//! The deferred candidate walk as wavefront passes (`--deferred-passes wavefront`,
//! engine/src/render/wavefront.rs): the fused pass's decisions, made by the same GLSL
//! functions, so the same image bit for bit, the same counts and the same map of K; an image
//! shaded in bands of rows is the image shaded at once. Validation on (the harness fails on
//! any message).
use anisophong::render::{Instrumentation, RendererDesc};
use anisophong::{DeferredPasses, Edge, Frame, Mode, RenderPath, ShadingOptions};
use anisophong_tests::{load_shipped, scene, Harness, SPHERE_AND_TEAPOT};

/// Deferred walking at K = `k` (`auto`: `--samples auto` up to K at the default tolerance)
/// with `passes`.
fn walk(k: u32, auto: bool, passes: DeferredPasses) -> ShadingOptions {
    let mut o = ShadingOptions::new(Mode::Aniso);
    (o.pipeline, o.edge, o.samples, o.adaptive) = (RenderPath::Deferred, Edge::Walk, k, auto);
    o.deferred_passes = passes;
    o
}

/// A harness whose renderer's shaders are instrumented so.
fn instrumented(instrumentation: Instrumentation) -> Harness {
    Harness::with_desc(RendererDesc {
        instrumentation,
        ..Default::default()
    })
}

fn covered(f: &Frame) -> usize {
    f.radiance.iter().filter(|p| p[3] > 0.0).count()
}

/// On two objects (occlusion contours, silhouettes, background) and on the shipped teapot
/// (separate meshes): K = 16, K = 4 with the rotated pattern, K = 64, `--samples auto` up to
/// 16 and to 64, and `--msaa 4`'s visibility samples: the wavefront image is the fused image,
/// every channel of every pixel.
#[test]
fn the_wavefront_passes_give_the_fused_image_bit_for_bit() {
    let h = Harness::new();
    let two = scene(SPHERE_AND_TEAPOT);
    let teapot = load_shipped("teapot");
    let mut rotated = walk(4, false, DeferredPasses::Fused);
    rotated.pattern = anisophong::Pattern::Rotated;
    let mut msaa = walk(16, false, DeferredPasses::Fused);
    msaa.msaa = 4;
    let cases = [
        (&two, walk(16, false, DeferredPasses::Fused)),
        (&two, rotated),
        (&two, walk(64, false, DeferredPasses::Fused)),
        (&two, walk(16, true, DeferredPasses::Fused)),
        (&two, walk(64, true, DeferredPasses::Fused)),
        (&teapot, msaa),
        (&teapot, walk(16, true, DeferredPasses::Fused)),
    ];
    for (s, fused) in cases {
        let mut wavefront = fused.clone();
        wavefront.deferred_passes = DeferredPasses::Wavefront;
        let (a, ..) = h.render(s, &fused, (96, 72));
        let (b, ..) = h.render(s, &wavefront, (96, 72));
        assert!(
            covered(&a) > 1000,
            "{}: {} pixels covered",
            fused.summary(),
            covered(&a)
        );
        let differing = (a.radiance.iter().zip(&b.radiance))
            .filter(|(x, y)| x != y)
            .count();
        assert_eq!(
            differing,
            0,
            "{}: {differing} pixels differ",
            fused.summary()
        );
    }
}

/// `--deferred-passes auto` shades `--samples auto` in the wavefront passes and a fixed K in
/// the fused pass (the image is the same either way: the counts tell which ran, as the
/// wavefront resolve counts background samples as K less the hits).
#[test]
fn auto_picks_the_wavefront_passes_for_samples_auto() {
    let o = walk(16, true, DeferredPasses::Auto);
    assert!(anisophong::render::Technique::new(&o)
        .unwrap()
        .shades_in_wavefront_passes());
    let o = walk(16, false, DeferredPasses::Auto);
    assert!(!anisophong::render::Technique::new(&o)
        .unwrap()
        .shades_in_wavefront_passes());
    let o = walk(16, false, DeferredPasses::Wavefront);
    assert!(anisophong::render::Technique::new(&o)
        .unwrap()
        .shades_in_wavefront_passes());
    // Not the candidate walk: refused where given, as its flag is.
    let mut phong = walk(1, false, DeferredPasses::Wavefront);
    phong.mode = Mode::Phong;
    let e = phong.validate().unwrap_err().to_string();
    assert!(e.contains("deferred_passes does not apply"), "{e}");
    let e = walk(1, false, DeferredPasses::Wavefront)
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("deferred_passes does not apply"), "{e}");
}

/// Bands of 8 rows (9 of them at 72 rows; 12 at 90, the last of 2), each through every pass
/// with the buffers reused: the image of one band, bit for bit.
#[test]
fn an_image_shaded_in_bands_is_the_image_shaded_at_once() {
    let h = Harness::new();
    let banded = Harness::with_desc(RendererDesc {
        max_wavefront_rows: Some(8),
        ..Default::default()
    });
    let s = scene(SPHERE_AND_TEAPOT);
    for (size, auto) in [((96, 72), false), ((64, 90), true)] {
        let o = walk(16, auto, DeferredPasses::Wavefront);
        let (a, ..) = h.render(&s, &o, size);
        let (b, ..) = banded.render(&s, &o, size);
        assert!(covered(&a) > 500);
        assert!(
            a.radiance == b.radiance,
            "{size:?}: the bands' image differs"
        );
    }
}

/// With the counters (`Instrumentation::count_fragments`): the wavefront passes count what
/// the fused pass counts, counter for counter (the twin's counts are checked against the
/// fused pass's in tests/tests/deferred.rs); and with the map of K
/// (`Instrumentation::sample_count_output`) they write the fused pass's map.
#[test]
fn the_wavefront_passes_count_and_map_k_as_the_fused_pass_does() {
    let counting = instrumented(Instrumentation {
        count_fragments: true,
        ..Default::default()
    });
    let s = scene(SPHERE_AND_TEAPOT);
    let size = (128, 96);
    let counts = |passes| {
        let (_, stats, _) = counting.render(&s, &walk(16, true, passes), size);
        stats.counted_candidates.expect("the counters")
    };
    let (fused, wavefront) = (
        counts(DeferredPasses::Fused),
        counts(DeferredPasses::Wavefront),
    );
    println!("fused     {fused:?}\nwavefront {wavefront:?}");
    assert!(fused.walks > 1000 && fused.samples > 10_000, "{fused:?}");
    assert_eq!(format!("{fused:?}"), format!("{wavefront:?}"));
    let mapping = instrumented(Instrumentation {
        sample_count_output: true,
        ..Default::default()
    });
    let map = |passes| mapping.render(&s, &walk(64, true, passes), size).0;
    let (a, b) = (map(DeferredPasses::Fused), map(DeferredPasses::Wavefront));
    let ks: std::collections::BTreeSet<u32> = a.radiance.iter().map(|p| p[0] as u32).collect();
    assert!(ks.len() >= 3, "the map has K in {ks:?}");
    assert!(a.radiance == b.radiance, "the maps of K differ");
}

/// A sample list longer than 32768 workgroups of 64 (more than 2,097,152 samples: the
/// indirect dispatch's second dimension, include/wavefront.glsl, wave_groups): the grazing
/// waves at 640 x 288, nearly every pixel at K = 16, counted, and the fused image.
#[test]
fn a_sample_list_past_one_row_of_workgroups_is_dispatched_whole() {
    let counting = instrumented(Instrumentation {
        count_fragments: true,
        ..Default::default()
    });
    let s = load_shipped("wavy-grazing");
    let size = (640, 288);
    let (a, stats, _) = counting.render(&s, &walk(16, false, DeferredPasses::Wavefront), size);
    let samples = stats.counted_candidates.expect("the counters").samples;
    assert!(samples > 32768 * 64, "{samples} samples");
    let (b, ..) = counting.render(&s, &walk(16, false, DeferredPasses::Fused), size);
    assert!(a.radiance == b.radiance, "the wavefront image differs");
}

/// The wavefront passes are timed pass by pass (`RenderStats::shading_passes_ms`: six passes,
/// the pixels', the samples' and the walks' taking time, within the frame's time after the
/// draw); the fused pass reports none.
#[test]
fn the_wavefront_passes_are_timed_one_by_one() {
    let h = Harness::new();
    let s = scene(SPHERE_AND_TEAPOT);
    let o = walk(16, false, DeferredPasses::Wavefront);
    let prepared = anisophong::prepare(&s, &o, Some((96, 72))).unwrap();
    let (_, stats) = h
        .renderer()
        .render(&prepared, &o, anisophong::FrameCount(3))
        .unwrap();
    let names: Vec<&str> = stats
        .shading_passes_ms
        .iter()
        .map(|p| p.pass.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "pixels",
            "sample groups",
            "samples",
            "walk groups",
            "walks",
            "resolve"
        ]
    );
    let ms = |name: &str| {
        let p = stats
            .shading_passes_ms
            .iter()
            .find(|p| p.pass == name)
            .unwrap();
        assert_eq!(p.timing.frames, 3, "{name}: the timed frames");
        p.timing.median_ms
    };
    assert!(ms("pixels") > 0.0 && ms("samples") > 0.0 && ms("walks") > 0.0);
    let after_draw = stats.gpu_passes_ms.as_ref().unwrap().1.max_ms;
    let sum: f64 = stats
        .shading_passes_ms
        .iter()
        .map(|p| p.timing.min_ms)
        .sum();
    assert!(
        sum <= after_draw * 1.01,
        "the passes {sum} ms, after the draw {after_draw} ms"
    );
    let fused = walk(16, false, DeferredPasses::Fused);
    let (_, stats, _) = h.render(&s, &fused, (96, 72));
    assert!(stats.shading_passes_ms.is_empty());
}

/// The sample list's guard (wavefront_pixels.comp: a pixel whose range would pass the list's
/// end is refused whole): with a list of a third of the entries the frame needs, the frame
/// renders validation-clean and finite, the pixels that fit are the full list's bit for bit,
/// the others are the background, and the samples taken (counted) fit in the list.
#[test]
fn a_sample_list_too_short_refuses_whole_pixels_and_nothing_else() {
    let h = Harness::new();
    let s = scene(SPHERE_AND_TEAPOT);
    let o = walk(16, false, DeferredPasses::Wavefront);
    let size = (96, 72);
    let (full, ..) = h.render(&s, &o, size);
    let needed = covered(&full) as u64 * 16;
    let short = Harness::with_desc(RendererDesc {
        max_wavefront_samples: Some(needed / 3),
        instrumentation: Instrumentation {
            count_fragments: true,
            ..Default::default()
        },
        ..Default::default()
    });
    let (cut, stats, _) = short.render(&s, &o, size);
    // The refused pixels take no samples: those counted fit in the list.
    let counted = stats.counted_candidates.expect("the counters").samples;
    assert!(
        counted <= needed / 3,
        "{counted} samples taken in a list of {}",
        needed / 3
    );
    let (mut same, mut refused) = (0, 0);
    for (a, b) in full.radiance.iter().zip(&cut.radiance) {
        assert!(b.iter().all(|c| c.is_finite()), "{b:?}");
        if a == b {
            same += 1;
        } else {
            assert_eq!(*b, [0.0; 4], "a pixel neither the full list's nor refused");
            refused += 1;
        }
    }
    let kept = covered(&cut);
    println!(
        "{needed} entries needed, {} given: {kept} pixels shaded, {refused} refused",
        needed / 3
    );
    assert!(refused > covered(&full) / 2, "{refused} refused");
    assert!(kept > 0 && kept <= covered(&full) / 3 + 64, "{kept} shaded");
    assert!(same + refused == full.radiance.len());
}
