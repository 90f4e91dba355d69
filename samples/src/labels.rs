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
