//! The difference of two EXR renders of one size: RMSE, the largest difference and where.
//!
//! `cargo run --release -p anisophong-samples --example exr_diff -- A.exr B.exr`
use std::path::Path;

use anyhow::bail;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [a, b] = args.as_slice() else {
        bail!("usage: exr_diff A.exr B.exr");
    };
    let a = anisophong::output::read_exr(Path::new(a))?;
    let b = anisophong::output::read_exr(Path::new(b))?;
    if (a.width, a.height) != (b.width, b.height) {
        bail!(
            "sizes differ: {}x{} and {}x{}",
            a.width,
            a.height,
            b.width,
            b.height
        );
    }
    let (mut sum, mut worst, mut at, mut differ) = (0.0f64, 0.0f64, 0usize, 0usize);
    for (i, (p, q)) in a.radiance.iter().zip(&b.radiance).enumerate() {
        let d = (0..4)
            .map(|c| (p[c] - q[c]).abs() as f64)
            .fold(0.0, f64::max);
        sum += (0..3).map(|c| ((p[c] - q[c]) as f64).powi(2)).sum::<f64>() / 3.0;
        differ += (d > 0.0) as usize;
        if d > worst {
            (worst, at) = (d, i);
        }
    }
    let w = a.width as usize;
    println!(
        "RMSE {:.6}, {differ} pixels differ, largest {worst:.6} at ({}, {}): {:?} against {:?}",
        (sum / a.radiance.len() as f64).sqrt(),
        at % w,
        at / w,
        a.radiance[at],
        b.radiance[at]
    );
    Ok(())
}
