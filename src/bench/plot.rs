//! The accuracy/time plot: error against time, log-log, one marker per pipeline, the Pareto front
//! drawn, one panel per scene.

use super::Row;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // DejaVu Sans (fixtures/fonts/LICENSE): plotters' ab_glyph backend needs a font in memory.
        let bytes: &'static [u8] = include_bytes!("../../fixtures/fonts/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Draws the plot as RGB pixels (width x height).
pub fn render(rows: &[Row], width: u32, height: u32) -> anyhow::Result<Vec<u8>> {
    register_font();
    let mut buf = vec![255u8; (width * height * 3) as usize];
    let mut scenes: Vec<&str> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.pipeline.as_str()) {
            names.push(&r.pipeline);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        let cols = if scenes.len() > 1 { 2 } else { 1 };
        let nrows = scenes.len().div_ceil(cols).max(1);
        let panels = root.split_evenly((nrows, cols));
        for (panel, scene) in panels.iter().zip(&scenes) {
            let pts: Vec<(f64, f64, usize, bool)> = rows
                .iter()
                .filter(|r| r.scene == *scene)
                .filter_map(|r| {
                    let e = r.mean?;
                    (e > 0.0 && r.median_ms > 0.0).then(|| {
                        (
                            r.median_ms,
                            e,
                            names.iter().position(|n| *n == r.pipeline).unwrap_or(0),
                            r.pareto,
                        )
                    })
                })
                .collect();
            if pts.is_empty() {
                continue;
            }
            let (t0, t1) = pts
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
            let (e0, e1) = pts
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
            let mut chart = ChartBuilder::on(panel)
                .caption(*scene, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(
                    (t0 / 2.0..t1 * 2.0).log_scale(),
                    (e0 / 3.0..e1 * 3.0).log_scale(),
                )
                .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
            chart
                .configure_mesh()
                .x_desc("median time (ms)")
                .y_desc("mean abs error vs truth")
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .x_label_formatter(&|v| {
                    if *v >= 10.0 {
                        format!("{v:.0}")
                    } else if *v >= 1.0 {
                        format!("{v:.1}")
                    } else {
                        format!("{v:.2}")
                    }
                })
                .draw()
                .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
            let mut front: Vec<(f64, f64)> =
                pts.iter().filter(|p| p.3).map(|p| (p.0, p.1)).collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(front, BLACK.stroke_width(1)))
                .map_err(|e| anyhow::anyhow!("plot: {e}"))?
                .label("Pareto front")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
            for (i, name) in names.iter().enumerate() {
                let color = PALETTE[i % PALETTE.len()];
                let mine: Vec<_> = pts.iter().filter(|p| p.2 == i).collect();
                if mine.is_empty() {
                    continue;
                }
                chart
                    .draw_series(
                        mine.iter()
                            .map(|p| Circle::new((p.0, p.1), 6, color.filled())),
                    )
                    .map_err(|e| anyhow::anyhow!("plot: {e}"))?
                    .label(*name)
                    .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        }
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    Ok(buf)
}

/// Draws the plot and writes it atomically as PNG.
pub fn write(path: &Path, rows: &[Row]) -> anyhow::Result<()> {
    let n_scenes = {
        let mut s: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
        s.dedup();
        s.len()
    };
    let (w, h) = (1400, 520 * n_scenes.div_ceil(2).max(1) as u32);
    let rgb = render(rows, w, h)?;
    let img = crate::image_io::Image {
        width: w,
        height: h,
        pixels: rgb
            .chunks(3)
            .map(|c| {
                [
                    c[0] as f64 / 255.0,
                    c[1] as f64 / 255.0,
                    c[2] as f64 / 255.0,
                    1.0,
                ]
            })
            .collect(),
    };
    crate::image_io::write(path, &img, crate::scene::Encoding::Linear)?;
    Ok(())
}
