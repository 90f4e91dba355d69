//! The benchmark's pictures: contact sheets and flicker strips whose every panel is labelled,
//! heat maps with a colour bar and its scale, and the error-against-time plots with plain tick
//! numbers, one colour per method family and one marker per option.
use std::path::Path;

use anisophong::eval::metrics::{compare, error_map, heat_colour};
use anisophong::output::{to_rgb8, write_rgb_png};
use anisophong::Frame;
use image::RgbImage;
use plotters::coord::combinators::BindKeyPoints;
use plotters::prelude::*;

use anisophong_samples::labels::{draw_labels, label, log_ticks, plain, Label};

use crate::{Row, SceneSpec};
use anisophong_samples::methods::Family;

/// `img` scaled up by the integer factor `z` (nearest neighbour: pixels stay pixels).
fn zoom(img: &RgbImage, z: u32) -> RgbImage {
    if z <= 1 {
        return img.clone();
    }
    image::imageops::resize(
        img,
        img.width() * z,
        img.height() * z,
        image::imageops::FilterType::Nearest,
    )
}

/// The smallest integer zoom that makes an image of width `w` at least `min` pixels wide.
fn zoom_for(w: u32, min: u32) -> u32 {
    min.div_ceil(w.max(1)).max(1)
}

/// A horizontal colour bar of the heat map from 0 to `scale`, with its ticks, at (x, y).
fn colour_bar(
    sheet: &mut RgbImage,
    labels: &mut Vec<Label>,
    (x, y, w): (u32, u32, u32),
    scale: f64,
) {
    let bar_h = 16;
    for dx in 0..w {
        let colour = heat_colour((dx as f64 + 0.5) / w as f64);
        for dy in 0..bar_h {
            sheet.put_pixel(x + dx, y + dy, image::Rgb(colour));
        }
    }
    labels.push(label(
        "per-pixel error (RMS of R, G, B)",
        (x, y.saturating_sub(16)),
        12.0,
    ));
    for (f, text) in [
        (0.0, "0".to_string()),
        (0.5, plain(scale * 0.5)),
        (1.0, format!("{} and above", plain(scale))),
    ] {
        let tx = x + (f * (w - 1) as f64) as u32;
        for dy in 0..4 {
            sheet.put_pixel(tx, y + bar_h + dy, image::Rgb([0, 0, 0]));
        }
        let shift = match f {
            0.0 => 0,
            0.5 => 12,
            _ => (text.len() as u32 * 7).min(tx),
        };
        labels.push(label(text, (tx - shift.min(tx), y + bar_h + 5), 12.0));
    }
}

/// One panel of a contact sheet: the name, GPU ms and RMSE above the image and its error map.
pub struct Panel<'a> {
    pub title: String,
    pub detail: String,
    pub frame: &'a Frame,
}

/// The truth, then per method its image above its error map against `truths[i]` (the truth on
/// the mesh that method draws), in a grid; every panel labelled, the heat maps' scale on a
/// colour bar under the truth.
pub fn contact_sheet(
    path: &Path,
    truth_title: &str,
    truth: &Frame,
    panels: &[(Panel<'_>, &Frame)],
) -> anyhow::Result<()> {
    let (w, h) = (truth.width, truth.height);
    let z = zoom_for(w, 220);
    let (pw, ph) = (w * z, h * z);
    let (head, gap) = (36u32, 6u32);
    let cols = 8u32;
    let n = panels.len() as u32 + 1;
    let rows = n.div_ceil(cols);
    let (cell_w, cell_h) = (pw + gap, head + 2 * ph + gap);
    let mut sheet = RgbImage::from_pixel(cols * cell_w, rows * cell_h, image::Rgb([255, 255, 255]));
    // The heat maps' scale: the median over the methods of their 99.9th-percentile error, so
    // that the better half of the methods show their error and the worse half saturate.
    let mut p999: Vec<f64> = panels
        .iter()
        .map(|(p, t)| compare(p.frame, t).p999)
        .collect();
    p999.sort_by(f64::total_cmp);
    let scale = p999.get(p999.len() / 2).copied().unwrap_or(0.0).max(1e-4);
    let mut labels = Vec::new();
    image::imageops::replace(&mut sheet, &zoom(&to_rgb8(truth), z), 0, head as i64);
    labels.push(label(truth_title, (2, 2), 13.0));
    labels.push(label("(error maps below each image)", (2, 19), 11.0));
    colour_bar(&mut sheet, &mut labels, (4, head + ph + 40, pw - 8), scale);
    for (i, (p, t)) in panels.iter().enumerate() {
        let k = i as u32 + 1;
        let (x, y) = ((k % cols) * cell_w, (k / cols) * cell_h);
        image::imageops::replace(
            &mut sheet,
            &zoom(&to_rgb8(p.frame), z),
            x as i64,
            (y + head) as i64,
        );
        image::imageops::replace(
            &mut sheet,
            &zoom(&error_map(p.frame, t, scale), z),
            x as i64,
            (y + head + ph) as i64,
        );
        labels.push(label(p.title.clone(), (x + 2, y + 2), 13.0));
        labels.push(label(p.detail.clone(), (x + 2, y + 19), 11.0));
    }
    draw_labels(&mut sheet, &labels)?;
    write_rgb_png(&sheet, path)?;
    Ok(())
}

/// One row per method (its label on the left), up to eight consecutive frames of a sequence
/// (the camera slide, the motion orbit), cropped to the middle and zoomed so that a pixel
/// stays visible; `caption` heads it, its `{zoom}` and `{n}` replaced by the zoom and the
/// frames shown.
pub fn frame_strip(
    path: &Path,
    caption: &str,
    rows: &[(String, Vec<Frame>)],
) -> anyhow::Result<()> {
    let Some((_, first)) = rows.first() else {
        return Ok(());
    };
    let (w, h) = (first[0].width, first[0].height);
    let (cw, ch) = ((w / 2).max(1), (h / 2).max(1));
    let (cx, cy) = ((w - cw) / 2, (h - ch) / 2);
    let z = zoom_for(cw, 160);
    let (zw, zh) = (cw * z, ch * z);
    let (left, head, gap) = (230u32, 20u32, 2u32);
    let n = first.len().min(8) as u32;
    let mut sheet = RgbImage::from_pixel(
        left + n * (zw + gap),
        head + rows.len() as u32 * (zh + gap),
        image::Rgb([255, 255, 255]),
    );
    let mut labels = vec![label(
        caption
            .replace("{zoom}", &z.to_string())
            .replace("{n}", &n.to_string()),
        (left, 3),
        12.0,
    )];
    for (r, (name, frames)) in rows.iter().enumerate() {
        let y = head + r as u32 * (zh + gap);
        for (line, text) in name.lines().enumerate() {
            labels.push(label(text, (4, y + zh / 2 - 14 + 15 * line as u32), 12.0));
        }
        for (t, f) in frames.iter().take(n as usize).enumerate() {
            let crop = image::imageops::crop_imm(&to_rgb8(f), cx, cy, cw, ch).to_image();
            image::imageops::replace(
                &mut sheet,
                &zoom(&crop, z),
                (left + t as u32 * (zw + gap)) as i64,
                y as i64,
            );
        }
    }
    draw_labels(&mut sheet, &labels)?;
    write_rgb_png(&sheet, path)?;
    Ok(())
}

/// A named error measure of a row.
pub type Metric = (&'static str, fn(&Row) -> f64);

/// Error (by `metric`) against GPU ms, log-log, one curve per family and option (colour by
/// family, marker by option), the Pareto front circled.
pub fn plot(
    path: &Path,
    rows: &[Row],
    scenes: &[SceneSpec],
    device: &str,
    (metric_name, value): Metric,
) -> anyhow::Result<()> {
    let cols = if scenes.len() > 1 { 2 } else { 1 };
    let grid_rows = scenes.len().div_ceil(cols);
    // One legend for every panel, in a column of its own, so that it hides no point.
    let legend_w = 240u32;
    let (pw, ph) = (760 * cols as u32 + legend_w, 560 * grid_rows as u32);
    let mut buffer = vec![0u8; (pw * ph * 3) as usize];
    let mut legend: Vec<(String, RGBColor, usize)> = Vec::new();
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (pw, ph)).into_drawing_area();
        root.fill(&WHITE)?;
        let (charts, legend_area) = root.split_horizontally(pw - legend_w);
        let areas = charts.split_evenly((grid_rows, cols));
        for (spec, area) in scenes.iter().zip(areas.iter()) {
            let sr: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scene == spec.name && r.gpu_ms_median > 0.0 && value(r) > 0.0)
                .collect();
            if sr.is_empty() {
                continue;
            }
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, 0.0f64, f64::MAX, 0.0f64);
            for r in &sr {
                x0 = x0.min(r.gpu_ms_median);
                x1 = x1.max(r.gpu_ms_median);
                y0 = y0.min(value(r));
                y1 = y1.max(value(r));
            }
            let (x0, x1, y0, y1) = (x0 * 0.8, x1 * 1.25, y0 * 0.8, y1 * 1.25);
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{} ({}x{}) on {}",
                        spec.name, spec.size.0, spec.size.1, device
                    ),
                    ("sans-serif", 16),
                )
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(
                    (x0..x1).log_scale().with_key_points(log_ticks(x0, x1)),
                    (y0..y1).log_scale().with_key_points(log_ticks(y0, y1)),
                )?;
            chart
                .configure_mesh()
                .x_desc("GPU ms (median, log scale)")
                .y_desc(format!("{metric_name} vs truth (log scale)"))
                .label_style(("sans-serif", 13))
                .bold_line_style(BLACK.mix(0.12))
                .x_label_formatter(&|v| plain(*v))
                .y_label_formatter(&|v| plain(*v))
                .draw()?;
            for family in Family::ALL {
                let (r, g, b) = family.rgb();
                let color = RGBColor(r, g, b);
                let mut options: Vec<&str> = Vec::new();
                for row in sr.iter().filter(|row| row.family == family.name()) {
                    if !options.contains(&row.option.as_str()) {
                        options.push(&row.option);
                    }
                }
                for (oi, option) in options.iter().enumerate() {
                    let pts: Vec<(f64, f64)> = sr
                        .iter()
                        .filter(|row| row.family == family.name() && &row.option == option)
                        .map(|row| (row.gpu_ms_median, value(row)))
                        .collect();
                    let name = if option.is_empty() {
                        family.name().to_string()
                    } else {
                        format!("{} {option}", family.name())
                    };
                    let line = color.stroke_width(if oi == 0 { 2 } else { 1 });
                    chart.draw_series(LineSeries::new(pts.clone(), line))?;
                    // One marker per option (with_marker).
                    macro_rules! on_chart {
                        ($shape:expr) => {{
                            chart.draw_series(pts.iter().map(|&p| EmptyElement::at(p) + $shape))?;
                        }};
                    }
                    with_marker!(oi, color, on_chart);
                    if !legend.iter().any(|(n, _, _)| *n == name) {
                        legend.push((name, color, oi));
                    }
                }
            }
            let front = crate::tables::pareto(&sr, value);
            let mut fp: Vec<(f64, f64)> = front
                .iter()
                .map(|&i| (sr[i].gpu_ms_median, value(sr[i])))
                .collect();
            fp.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart.draw_series(LineSeries::new(fp.clone(), BLACK.stroke_width(1)))?;
            chart.draw_series(fp.iter().map(|&p| Circle::new(p, 7, BLACK.stroke_width(1))))?;
        }
        draw_legend(&legend_area, &legend)?;
        root.present()?;
    }
    let img =
        RgbImage::from_raw(pw, ph, buffer).ok_or_else(|| anyhow::anyhow!("plot buffer size"))?;
    write_rgb_png(&img, path)?;
    Ok(())
}

/// The plots' legend in its column: each family's colour and option's marker, in table order,
/// and the Pareto front's.
fn draw_legend(
    legend_area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    legend: &[(String, RGBColor, usize)],
) -> anyhow::Result<()> {
    // The legend: family colour, option marker, in table order.
    let font = ("sans-serif", 13).into_font();
    for (i, (name, color, oi)) in legend.iter().enumerate() {
        let (x, y) = (12, 40 + 22 * i as i32);
        legend_area.draw(&PathElement::new(
            vec![(x, y), (x + 28, y)],
            color.stroke_width(2),
        ))?;
        let at = (x + 14, y);
        macro_rules! on_legend {
            ($shape:expr) => {{
                legend_area.draw(&(EmptyElement::at(at) + $shape))?;
            }};
        }
        with_marker!(*oi, *color, on_legend);
        legend_area.draw(&Text::new(name.clone(), (x + 36, y - 8), font.clone()))?;
    }
    let y = 40 + 22 * legend.len() as i32;
    legend_area.draw(&PathElement::new(
        vec![(12, y), (40, y)],
        BLACK.stroke_width(1),
    ))?;
    legend_area.draw(&Circle::new((26, y), 7, BLACK.stroke_width(1)))?;
    legend_area.draw(&Text::new("Pareto front", (48, y - 8), font.clone()))?;
    legend_area.draw(&Text::new(
        "colour: family, marker: option",
        (12, y + 24),
        ("sans-serif", 12).into_font(),
    ))?;
    Ok(())
}

/// Apply `$draw` (a macro taking one element in pixel offsets from the point) to the marker
/// of a family's `$option`-th option: filled circle, filled triangle, cross, ring, filled
/// square, diamond, hollow square, plus (then round again; aniso has eight options).
macro_rules! with_marker {
    ($option:expr, $color:expr, $draw:ident) => {{
        let color: RGBColor = $color;
        let thin = color.stroke_width(2);
        match $option % 8 {
            0 => $draw!(Circle::new((0, 0), 4, color.filled())),
            1 => $draw!(TriangleMarker::new((0, 0), 6, color.filled())),
            2 => $draw!(Cross::new((0, 0), 5, thin)),
            3 => $draw!(Circle::new((0, 0), 5, thin)),
            4 => $draw!(Rectangle::new([(-4, -4), (4, 4)], color.filled())),
            5 => $draw!(PathElement::new(
                vec![(0, -6), (6, 0), (0, 6), (-6, 0), (0, -6)],
                thin
            )),
            6 => $draw!(Rectangle::new([(-4, -4), (4, 4)], thin)),
            // A plus in one stroke: across, back to the centre, down.
            _ => $draw!(PathElement::new(
                vec![(-5, 0), (5, 0), (0, 0), (0, -5), (0, 5)],
                thin
            )),
        }
    }};
}
use with_marker;
