//! The cost of splitting the per-triangle records into chunks (docs/benchmarks/large-scenes.md, "Scenes past
//! one descriptor range"): one scene drawn by a renderer whose records are one chunk and by one
//! whose chunks hold at most CAP triangles, aniso hybrid and walk at K = 16, five interleaved
//! rounds of 10 timed frames, the median of the per-round medians.
//!
//!     cargo run --release -p anisophong-samples --example record_chunks -- SCENE CAP [W H]
use std::sync::Arc;

use anisophong::render::{FramePlan, RecordChunks, RendererDesc, Technique};
use anisophong::{prepare, Edge, Gpu, GpuDesc, Mode, Renderer, ShadingOptions};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, cap, rest @ ..] = args.as_slice() else {
        anyhow::bail!("usage: record_chunks SCENE CAP [WIDTH HEIGHT]");
    };
    let cap: u32 = cap.parse()?;
    let size = match rest {
        [w, h] => (w.parse()?, h.parse()?),
        _ => (160, 100),
    };
    let scene = anisophong_samples::load_scene(scene)?;
    let gpu = Gpu::new(&GpuDesc::default())?;
    let whole = Renderer::new(gpu.clone());
    let desc = RendererDesc {
        max_records_per_chunk: Some(cap),
        ..Default::default()
    };
    let split = Renderer::with_desc(gpu.clone(), desc);
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for edge in [Edge::Hybrid, Edge::Walk] {
        let mut o = ShadingOptions::new(Mode::Aniso);
        (o.edge, o.samples) = (edge, 16);
        let t = Technique::new(&o)?;
        let p = Arc::new(prepare(&scene, &o, Some(size))?);
        let chunks = RecordChunks::for_device(&gpu, p.triangle_count(), Some(cap))?;
        let (uw, us) = (whole.upload(&p)?, split.upload(&p)?);
        let (mut a, mut b) = (vec![], vec![]);
        let ms = |(_, s): (anisophong::Frame, anisophong::RenderStats)| {
            s.gpu_ms.map_or(f64::NAN, |t| t.median_ms)
        };
        for _ in 0..5 {
            a.push(ms(whole.render_frames(&uw, &t, &FramePlan::still(10))?));
            b.push(ms(split.render_frames(&us, &t, &FramePlan::still(10))?));
        }
        let (a, b) = (median(a), median(b));
        println!(
            "{edge} K = 16, {} triangles on '{}': one chunk {a:.2} ms, {} chunks of {} {b:.2} ms \
             ({:.2}x)",
            p.triangle_count(),
            gpu.name,
            chunks.count,
            chunks.per_chunk(),
            b / a
        );
    }
    Ok(())
}
