//! What the deferred candidate walk gets wrong, sample by sample: the f64 twin of
//! `--pipeline deferred --edge walk` (engine/src/eval/deferred.rs) against exact ray casting
//! (each footprint sample's ray, the nearest triangle it really hits). Counts the samples the
//! candidate rules give the right surface, the background wrongly, a surface behind the true
//! one (an occluder missed), one in front, or the wrong one nearby; and whether the true
//! triangle was among the pixel's candidates. Prints the counts and the whole-image RMSE of
//! the twin against the same samples shaded on their true surfaces, over all pixels.
//!
//! `cargo run --release -p anisophong-samples --example candidate_rules -- SCENE WIDTH HEIGHT K`
use anisophong::eval::deferred::{CandidateStats, DeferredInputs, SampleHit};
use anisophong::glam::DVec3;
use anisophong::scene::Material;
use anisophong::{prepare, Edge, Mode, RenderPath, ShadingOptions};

fn main() -> anyhow::Result<()> {
    let (name, size, k) =
        anisophong_samples::scene_size_k_args("candidate_rules SCENE WIDTH HEIGHT K")?;
    let scene = anisophong_samples::load_scene(&name)?;
    let mut o = ShadingOptions::new(Mode::Aniso);
    o.samples = k;
    o.edge = Edge::Walk;
    o.pipeline = RenderPath::Deferred;
    let prepared = prepare(&scene, &o, Some(size))?;
    let inputs = DeferredInputs::new(&prepared, 1);
    let (tris, bvh, lights) = (&inputs.tris, &inputs.bvh, &inputs.lights);
    let visibility = &inputs.visibility;
    let (near, far) = (prepared.camera.near, prepared.camera.far);
    let materials: Vec<&Material> = prepared.objects.iter().map(|o| &o.material).collect();
    const CLASSES: [&str; 6] = [
        "right surface",
        "background, a surface hit",
        "a surface behind the hit one",
        "a surface in front of the hit one",
        "a surface, the background hit",
        "another triangle, same depth (2%)",
    ];
    let mut count = [0u64; 6];
    let mut in_candidates = [0u64; 6];
    let mut stats = CandidateStats::default();
    let shade_hit = |h: &SampleHit| {
        let t = &tris[h.triangle as usize];
        let n = anisophong::method::normal_field::unit_normal(
            t.prepared.field.quadratic(h.c),
            t.prepared.face,
        );
        anisophong::method::shading::shade(
            h.p,
            n,
            materials[t.object as usize],
            prepared.ambient,
            lights,
        )
    };
    let (mut sq, mut n_px) = (0f64, 0u64);
    for y in 0..size.1 {
        for x in 0..size.0 {
            let mut cands = Vec::new();
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                    if xx >= 0 && yy >= 0 && xx < size.0 as i64 && yy < size.1 as i64 {
                        if let Some(s) = visibility.seen[(yy * size.0 as i64 + xx) as usize] {
                            cands.push(s.triangle);
                        }
                    }
                }
            }
            let mut true_sum = DVec3::ZERO;
            let mut samples = 0u32;
            let got = inputs.with(|ds| {
                ds.pixel(x, y, &o, &mut stats, |d, hit| {
                    samples += 1;
                    let truth = bvh.intersect(tris, DVec3::ZERO, d, near, far);
                    if let Some((t, _, c)) = truth {
                        let p = tris[t as usize].prepared.p;
                        true_sum += shade_hit(&SampleHit {
                            triangle: t,
                            c,
                            p: p[0] * c.x + p[1] * c.y + p[2] * c.z,
                        });
                    }
                    let class = match (hit, truth) {
                        (None, None) => 0,
                        (Some(a), Some((b, _, _))) if a.triangle == b => 0,
                        (None, Some(_)) => 1,
                        (Some(_), None) => 4,
                        (Some(a), Some((_, tb, _))) => {
                            let ta = -a.p.z / -d.z;
                            if ta > tb * 1.02 {
                                2
                            } else if ta < tb / 1.02 {
                                3
                            } else {
                                5
                            }
                        }
                    };
                    count[class] += 1;
                    if let Some((b, _, _)) = truth {
                        in_candidates[class] += cands.contains(&b) as u64;
                    }
                })
            });
            if let Some((c, _)) = got {
                let t = true_sum / samples as f64;
                sq += (c[0] - t.x).powi(2) + (c[1] - t.y).powi(2) + (c[2] - t.z).powi(2);
                n_px += 1;
            }
        }
    }
    let total: u64 = count.iter().sum();
    println!("{name} {}x{} K = {k}: {total} samples", size.0, size.1);
    for (i, c) in CLASSES.iter().enumerate() {
        println!(
            "  {c:<36} {:>8} ({:.3}%), true triangle a candidate in {}",
            count[i],
            100.0 * count[i] as f64 / total as f64,
            in_candidates[i]
        );
    }
    println!(
        "  RMSE against the same samples on their true surfaces: {:.5} over {n_px} pixels",
        (sq / (3 * n_px.max(1)) as f64).sqrt()
    );
    println!("  {}", serde_json::to_string(&stats)?);
    Ok(())
}
