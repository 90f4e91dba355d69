//! How far `--pipeline deferred` is from the forward image, mode by mode, on every shipped
//! scene at its own size (issue 38, item 8: the README's claim measured): the largest channel
//! difference over the image, and how many pixels differ at all. Validation on.
//!
//! `cargo run --release -p anisophong-samples --example deferred_vs_forward`
use std::sync::Arc;

use anisophong::{prepare, Edge, Gpu, GpuDesc, Mode, Normals, RenderPath, Renderer};
use anisophong::{FrameCount, ShadingOptions, TextureFilter};
use anisophong_samples::EMBEDDED_SCENES;

fn main() -> anyhow::Result<()> {
    let gpu = Gpu::new(&GpuDesc {
        validation: true,
        device: None,
        display: None,
    })?;
    let counts = gpu.validation_counts();
    let renderer = Renderer::new(gpu);
    let modes = |textured: bool| {
        let mut v: Vec<(String, ShadingOptions)> = Vec::new();
        for mode in [Mode::Phong, Mode::Specaa] {
            v.push((mode.to_string(), ShadingOptions::new(mode)));
        }
        let mut q = ShadingOptions::new(Mode::Phong);
        q.normals = Normals::Quadratic;
        v.push(("phong quadratic".into(), q));
        for (edge, k) in [
            (Edge::Hybrid, 16),
            (Edge::Clip, 16),
            (Edge::Enlarged, 16),
            (Edge::Hybrid, 1),
        ] {
            let mut o = ShadingOptions::new(Mode::Aniso);
            (o.edge, o.samples) = (edge, k);
            v.push((format!("aniso {edge} K={k}"), o));
        }
        if textured {
            // The one-fetch modes with each filter the device has.
            let with: Vec<_> = v
                .iter()
                .filter(|(_, o)| o.effective_samples() == 1)
                .flat_map(|(l, o)| {
                    [TextureFilter::Trilinear, TextureFilter::Anisotropic].map(|f| {
                        let mut o = o.clone();
                        o.texture_filter = f;
                        (format!("{l} {f}"), o)
                    })
                })
                .collect();
            v.extend(with);
        }
        v
    };
    println!("| scene | mode | largest difference | pixels that differ | pixels |");
    println!("|---|---|---|---|---|");
    for (name, _) in EMBEDDED_SCENES {
        let scene = anisophong_samples::load_scene(name)?;
        let textured = scene.objects.iter().any(|o| o.texture.is_some());
        for (label, forward) in modes(textured) {
            let mut deferred = forward.clone();
            deferred.pipeline = RenderPath::Deferred;
            let render = |o: &ShadingOptions| -> anyhow::Result<Vec<[f32; 4]>> {
                let p = prepare(&scene, o, None)?;
                let up = renderer.upload(&Arc::new((*p).clone()))?;
                let t = anisophong::render::Technique::new(o)?;
                let plan = anisophong::render::FramePlan::still(FrameCount(1).0);
                Ok(renderer.render_frames(&up, &t, &plan)?.0.radiance)
            };
            let (f, d) = (render(&forward)?, render(&deferred)?);
            let diffs: Vec<f32> = f
                .iter()
                .zip(&d)
                .map(|(a, b)| (0..4).map(|c| (a[c] - b[c]).abs()).fold(0.0, f32::max))
                .collect();
            let largest = diffs.iter().copied().fold(0.0, f32::max);
            let differ = diffs.iter().filter(|&&x| x > 0.0).count();
            println!(
                "| {name} | {label} | {largest:.2e} | {differ} | {} |",
                f.len()
            );
        }
    }
    drop(renderer);
    anisophong_samples::fail_on_validation_messages(&counts)
}
