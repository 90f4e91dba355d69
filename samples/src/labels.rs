//! Text on pictures: every panel of the samples' and the benchmark's sheets is labelled.
use image::RgbImage;
use plotters::prelude::*;

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Register the font every picture's text uses (call once, before drawing).
pub fn register_font() -> anyhow::Result<()> {
    let bytes = std::fs::read(FONT).map_err(|e| {
        anyhow::anyhow!(
            "{FONT}: cannot read the plot font ({e}); install fonts-dejavu-core (make deps)"
        )
    })?;
    plotters::style::register_font(
        "sans-serif",
        FontStyle::Normal,
        Box::leak(bytes.into_boxed_slice()),
    )
    .map_err(|_| anyhow::anyhow!("{FONT}: not a usable font"))
}

/// A line of text to draw: the string, its top-left corner, its size in pixels.
pub struct Label {
    pub text: String,
    pub at: (i32, i32),
    pub size: f64,
}

pub fn label(text: impl Into<String>, at: (u32, u32), size: f64) -> Label {
    Label {
        text: text.into(),
        at: (at.0 as i32, at.1 as i32),
        size,
    }
}

/// Draw black text onto `img`.
pub fn draw_labels(img: &mut RgbImage, labels: &[Label]) -> anyhow::Result<()> {
    let (w, h) = img.dimensions();
    let buffer: &mut [u8] = img;
    let root = BitMapBackend::with_buffer(buffer, (w, h)).into_drawing_area();
    for l in labels {
        root.draw(&Text::new(
            l.text.clone(),
            l.at,
            ("sans-serif", l.size).into_font().color(&BLACK),
        ))?;
    }
    root.present()?;
    Ok(())
}

/// A tick value as a plain number: 100, 20, 1.5, 0.002 (no exponent, no trailing zeros).
pub fn plain(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return format!("{v}");
    }
    let decimals = (-(v.log10().floor()) as i32 + 1).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Milliseconds for a label: three significant digits, plain.
pub fn plain_ms(ms: f64) -> String {
    if !ms.is_finite() {
        return "n/a".into();
    }
    let decimals = (2 - ms.abs().max(1e-9).log10().floor() as i32).max(0) as usize;
    format!("{ms:.decimals$}")
}

/// Ticks of a log axis over [lo, hi]: 1, 2, 5 times powers of ten; finer (1, 1.5, 2, 3, 4, 5,
/// 6, 8) where the range holds fewer than three of those, and powers of ten alone where it
/// holds more than twelve. Neighbours are at least 0.079 decades apart, so their labels never
/// overlap at the plots' size.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let within = |mantissas: &[f64]| -> Vec<f64> {
        let (e0, e1) = (lo.log10().floor() as i32 - 1, hi.log10().ceil() as i32 + 1);
        (e0..=e1)
            .flat_map(|e| mantissas.iter().map(move |m| m * 10f64.powi(e)))
            .filter(|v| *v >= lo && *v <= hi)
            .collect()
    };
    let ticks = within(&[1.0, 2.0, 5.0]);
    if ticks.len() < 3 {
        within(&[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0])
    } else if ticks.len() > 12 {
        within(&[1.0])
    } else {
        ticks
    }
}
