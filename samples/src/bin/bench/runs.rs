//! A bench run's files: its tradeoff.json read back (`--replot`, `--verdict`), the plots, and
//! the deferred verdict.
use super::{motion, pictures, verdict, Row, SceneSpec};

/// The two plots of a run: whole-image and interior RMSE against GPU time.
pub fn write_plots(
    out_dir: &std::path::Path,
    rows: &[Row],
    scenes: &[SceneSpec],
    device: &str,
) -> anyhow::Result<()> {
    let plots: [(&str, pictures::Metric); 2] = [
        ("tradeoff.png", ("RMSE", |r| r.metrics.rmse)),
        (
            "tradeoff-interior.png",
            ("interior RMSE", |r| r.metrics.interior_rmse),
        ),
    ];
    for (file, metric) in plots {
        pictures::plot(&out_dir.join(file), rows, scenes, device, metric)?;
    }
    Ok(())
}

/// A run's tradeoff.json, as `--replot` and `--verdict` read it.
#[derive(serde::Deserialize)]
pub struct Run {
    pub device: String,
    pub rows: Vec<Row>,
    #[serde(default)]
    pub motion: Vec<motion::MotionRow>,
}

pub fn read_run(out_dir: &std::path::Path) -> anyhow::Result<Run> {
    let path = out_dir.join("tradeoff.json");
    let text =
        std::fs::read_to_string(&path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a bench run's JSON: {e}", path.display()))
}

/// The deferred criteria of the out dir's run (`rows`, measured on `device`), or the reason
/// they cannot be read from it (a row or scene they need is missing).
pub fn verdict_of(out_dir: &std::path::Path, rows: &[Row], device: &str) -> anyhow::Result<String> {
    let source = out_dir.join("tradeoff.json");
    verdict::report(rows, device, &source.display().to_string())
        .map_err(|e| anyhow::anyhow!("{}: {e}", source.display()))
}

/// The verdict `text` written to the out dir's deferred-verdict.md and printed.
pub fn write_verdict(out_dir: &std::path::Path, text: &str) -> anyhow::Result<()> {
    let path = out_dir.join("deferred-verdict.md");
    std::fs::write(&path, text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    println!("{text}");
    eprintln!("bench: wrote {}", path.display());
    Ok(())
}

/// `--replot`: the plots again from a run's JSON.
pub fn replot(
    out_dir: &std::path::Path,
    scenes: &[SceneSpec],
    summary: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let run = read_run(out_dir)?;
    let scenes: Vec<SceneSpec> = scenes
        .iter()
        .filter(|s| run.rows.iter().any(|r| r.scene == s.name))
        .cloned()
        .collect();
    let plotted: Vec<Row> = run
        .rows
        .iter()
        .cloned()
        .chain(motion::plot_rows(&run.motion))
        .collect();
    write_plots(out_dir, &plotted, &scenes, &run.device)?;
    if let Some(page) = summary {
        let source = out_dir.join("tradeoff.json").display().to_string();
        let table = crate::tables::summary(&run.rows, &scenes, &run.device, &source);
        crate::tables::update_summary(page, &table)?;
        eprintln!("bench --replot: the trade table in {}", page.display());
    }
    eprintln!(
        "bench --replot: {} rows; wrote the plots in {}",
        run.rows.len(),
        out_dir.display()
    );
    Ok(())
}
