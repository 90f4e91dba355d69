//! Scenes past one descriptor range: the per-triangle records split into chunks (each a
//! binding of its own, written by the set-up pass in dispatches whose storage ranges fit the
//! device's), validation on.
use anisophong::render::RendererDesc;
use anisophong::{Edge, Mode, ShadingOptions, Stage};
use anisophong_tests::{scene, scenes_dir, Harness};

fn teapot() -> anisophong::Scene {
    anisophong::Scene::load(&scenes_dir().join("teapot.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn options(edge: Edge, stage: Stage, samples: u32) -> ShadingOptions {
    let mut o = ShadingOptions::new(Mode::Aniso);
    (o.edge, o.stage, o.samples) = (edge, stage, samples);
    o
}

/// The teapot's 8,196 triangles (after subdivision) in chunks of 1,024 (nine bindings, each
/// written in four dispatches): every footprint mode renders exactly the image of one chunk.
/// Walks cross from chunk to chunk, so a wrong chunk or offset shows.
#[test]
fn a_scene_split_into_chunks_renders_exactly_as_one_that_is_not() {
    let whole = Harness::new();
    let split = Harness::with_desc(RendererDesc {
        max_records_per_chunk: Some(1024),
        ..Default::default()
    });
    let s = teapot();
    for o in [
        options(Edge::Hybrid, Stage::Geometry, 4),
        options(Edge::Walk, Stage::Geometry, 4),
        options(Edge::Walk, Stage::Storage, 4),
        options(Edge::Enlarged, Stage::Storage, 1),
    ] {
        let (a, _, prepared) = whole.render(&s, &o, (96, 72));
        let (b, _, _) = split.render(&s, &o, (96, 72));
        let chunks = anisophong::render::RecordChunks::for_device(
            split.renderer().gpu(),
            prepared.triangle_count(),
            Some(1024),
        )
        .unwrap();
        assert_eq!(
            (chunks.count, chunks.shift),
            (9, 10),
            "{}",
            prepared.triangle_count()
        );
        let covered = a.radiance.iter().filter(|p| p[3] > 0.0).count();
        assert!(covered > 1000, "{covered} covered pixels");
        let differing = a
            .radiance
            .iter()
            .zip(&b.radiance)
            .filter(|(p, q)| p != q)
            .count();
        assert_eq!(
            differing, 0,
            "{:?} {:?}: {differing} pixels differ",
            o.edge, o.stage
        );
    }
}

/// More chunks than the engine binds: one sentence before any GPU work.
#[test]
fn a_scene_needing_more_chunks_than_bindings_is_refused_in_one_sentence() {
    let h = Harness::with_desc(RendererDesc {
        max_records_per_chunk: Some(256),
        ..Default::default()
    });
    let s = teapot();
    let o = options(Edge::Hybrid, Stage::Geometry, 4);
    let prepared = anisophong::prepare(&s, &o, Some((32, 24))).unwrap();
    let e = h
        .renderer()
        .render(&prepared, &o, anisophong::FrameCount(1))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("33 chunks") && e.contains("more than the 16") && !e.contains('\n'),
        "{e}"
    );
}

/// A rippled plane of 627,200 triangles: its 211 MB of records are over llvmpipe's 128 MiB
/// storage range (the scene that broke the set-up pass), in phong and in aniso on both stages
/// and walking, validation clean, the same pixels covered, every value finite.
#[test]
fn a_600k_triangle_scene_renders_in_every_stage_and_walking() {
    let h = Harness::new();
    let grid = scene(include_str!("../scenes/grid-600k.toml"));
    let mut phong = ShadingOptions::new(Mode::Phong);
    phong.samples = 1;
    let mut first_covered = None;
    for o in [
        phong,
        options(Edge::Hybrid, Stage::Geometry, 4),
        options(Edge::Hybrid, Stage::Storage, 4),
        options(Edge::Walk, Stage::Geometry, 4),
    ] {
        let (f, stats, _) = h.render(&grid, &o, (80, 50));
        assert_eq!(stats.triangles, 627_200);
        // Every mode covers the pixels Phong covers (the same triangles are rasterised).
        let covered = f.radiance.iter().filter(|p| p[3] > 0.0).count();
        assert!(covered > 2000, "{:?}: {covered} covered", o.mode);
        assert_eq!(
            covered,
            *first_covered.get_or_insert(covered),
            "{:?}",
            o.mode
        );
        assert!(
            f.radiance.iter().flatten().all(|c| c.is_finite()),
            "{:?} {:?}",
            o.mode,
            o.edge
        );
        let mean: f32 = f.radiance.iter().map(|p| p[0]).sum::<f32>() / covered as f32;
        assert!(mean > 0.02, "{:?} {:?}: mean red {mean}", o.mode, o.edge);
    }
}
