//! The scaling plot (`docs/scaling.png`): milliseconds per frame against
//! particles (log-log) and the update pass against depth maps. Lines and
//! points by plotters' bitmap backend; plotters draws text only with a
//! system or TrueType font, so the labels are drawn here with a built-in
//! 5x7 pixel font, and the PNG is written with the `image` crate.

use std::path::Path;

use plotters::prelude::*;
use snowdrift::bench::ScalingRow;

const W: u32 = 1200;
const H: u32 = 520;

/// 5x7 glyphs, one row a string ('#' lit); the labels are upper-cased.
fn glyph(c: char) -> [&'static str; 7] {
    match c {
        '0' => [
            " ### ", "#   #", "#  ##", "# # #", "##  #", "#   #", " ### ",
        ],
        '1' => [
            "  #  ", " ##  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### ",
        ],
        '2' => [
            " ### ", "#   #", "    #", "   # ", "  #  ", " #   ", "#####",
        ],
        '3' => [
            "#####", "   # ", "  #  ", "   # ", "    #", "#   #", " ### ",
        ],
        '4' => [
            "   # ", "  ## ", " # # ", "#  # ", "#####", "   # ", "   # ",
        ],
        '5' => [
            "#####", "#    ", "#### ", "    #", "    #", "#   #", " ### ",
        ],
        '6' => [
            "  ## ", " #   ", "#    ", "#### ", "#   #", "#   #", " ### ",
        ],
        '7' => [
            "#####", "    #", "   # ", "  #  ", " #   ", " #   ", " #   ",
        ],
        '8' => [
            " ### ", "#   #", "#   #", " ### ", "#   #", "#   #", " ### ",
        ],
        '9' => [
            " ### ", "#   #", "#   #", " ####", "    #", "   # ", " ##  ",
        ],
        'A' => [
            " ### ", "#   #", "#   #", "#####", "#   #", "#   #", "#   #",
        ],
        'B' => [
            "#### ", "#   #", "#   #", "#### ", "#   #", "#   #", "#### ",
        ],
        'C' => [
            " ### ", "#   #", "#    ", "#    ", "#    ", "#   #", " ### ",
        ],
        'D' => [
            "#### ", "#   #", "#   #", "#   #", "#   #", "#   #", "#### ",
        ],
        'E' => [
            "#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#####",
        ],
        'F' => [
            "#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#    ",
        ],
        'G' => [
            " ### ", "#   #", "#    ", "# ###", "#   #", "#   #", " ####",
        ],
        'H' => [
            "#   #", "#   #", "#   #", "#####", "#   #", "#   #", "#   #",
        ],
        'I' => [
            " ### ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### ",
        ],
        'J' => [
            "  ###", "   # ", "   # ", "   # ", "   # ", "#  # ", " ##  ",
        ],
        'K' => [
            "#   #", "#  # ", "# #  ", "##   ", "# #  ", "#  # ", "#   #",
        ],
        'L' => [
            "#    ", "#    ", "#    ", "#    ", "#    ", "#    ", "#####",
        ],
        'M' => [
            "#   #", "## ##", "# # #", "# # #", "#   #", "#   #", "#   #",
        ],
        'N' => [
            "#   #", "#   #", "##  #", "# # #", "#  ##", "#   #", "#   #",
        ],
        'O' => [
            " ### ", "#   #", "#   #", "#   #", "#   #", "#   #", " ### ",
        ],
        'P' => [
            "#### ", "#   #", "#   #", "#### ", "#    ", "#    ", "#    ",
        ],
        'Q' => [
            " ### ", "#   #", "#   #", "#   #", "# # #", "#  # ", " ## #",
        ],
        'R' => [
            "#### ", "#   #", "#   #", "#### ", "# #  ", "#  # ", "#   #",
        ],
        'S' => [
            " ####", "#    ", "#    ", " ### ", "    #", "    #", "#### ",
        ],
        'T' => [
            "#####", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ",
        ],
        'U' => [
            "#   #", "#   #", "#   #", "#   #", "#   #", "#   #", " ### ",
        ],
        'V' => [
            "#   #", "#   #", "#   #", "#   #", "#   #", " # # ", "  #  ",
        ],
        'W' => [
            "#   #", "#   #", "#   #", "# # #", "# # #", "# # #", " # # ",
        ],
        'X' => [
            "#   #", "#   #", " # # ", "  #  ", " # # ", "#   #", "#   #",
        ],
        'Y' => [
            "#   #", "#   #", " # # ", "  #  ", "  #  ", "  #  ", "  #  ",
        ],
        'Z' => [
            "#####", "    #", "   # ", "  #  ", " #   ", "#    ", "#####",
        ],
        '.' => [
            "     ", "     ", "     ", "     ", "     ", " ##  ", " ##  ",
        ],
        ',' => [
            "     ", "     ", "     ", "     ", " ##  ", "  #  ", " #   ",
        ],
        ':' => [
            "     ", " ##  ", " ##  ", "     ", " ##  ", " ##  ", "     ",
        ],
        '-' => [
            "     ", "     ", "     ", "#####", "     ", "     ", "     ",
        ],
        '+' => [
            "     ", "  #  ", "  #  ", "#####", "  #  ", "  #  ", "     ",
        ],
        '/' => [
            "    #", "    #", "   # ", "  #  ", " #   ", "#    ", "#    ",
        ],
        '^' => [
            "  #  ", " # # ", "#   #", "     ", "     ", "     ", "     ",
        ],
        '(' => [
            "   # ", "  #  ", " #   ", " #   ", " #   ", "  #  ", "   # ",
        ],
        ')' => [
            " #   ", "  #  ", "   # ", "   # ", "   # ", "  #  ", " #   ",
        ],
        '=' => [
            "     ", "     ", "#####", "     ", "#####", "     ", "     ",
        ],
        _ => ["     "; 7],
    }
}

/// Draws `text` with its top-left corner at (x, y), `scale` pixels a dot.
fn text(buf: &mut [u8], x: i32, y: i32, scale: i32, s: &str, rgb: [u8; 3]) {
    for (i, c) in s.to_uppercase().chars().enumerate() {
        for (row, bits) in glyph(c).iter().enumerate() {
            for (col, b) in bits.bytes().enumerate() {
                if b != b'#' {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let px = x + (i as i32 * 6 + col as i32) * scale + dx;
                        let py = y + row as i32 * scale + dy;
                        if px >= 0 && py >= 0 && (px as u32) < W && (py as u32) < H {
                            let k = (py as usize * W as usize + px as usize) * 3;
                            buf[k..k + 3].copy_from_slice(&rgb);
                        }
                    }
                }
            }
        }
    }
}

/// Width in pixels of `s` drawn at `scale`.
fn width(s: &str, scale: i32) -> i32 {
    s.chars().count() as i32 * 6 * scale
}

const SERIES: [(&str, RGBColor); 3] = [
    ("simulate", RGBColor(31, 119, 180)),
    ("draw", RGBColor(214, 39, 40)),
    ("total", RGBColor(40, 40, 40)),
];

/// Writes the plot of the scaling rows to `path` (PNG, atomically).
pub fn plot(rows: &[ScalingRow], path: &Path, adapter: &str) -> Result<(), String> {
    let particles: Vec<&ScalingRow> = rows.iter().filter(|r| r.against == "particles").collect();
    let maps: Vec<&ScalingRow> = rows.iter().filter(|r| r.against == "depth maps").collect();
    let mut buf = vec![255u8; (W * H * 3) as usize];
    let err = |e: DrawingAreaErrorKind<_>| format!("cannot draw the plot: {e}");
    // Labels are drawn after plotters lets go of the buffer, at pixel
    // positions worked out while the charts exist.
    let mut labels: Vec<(i32, i32, i32, String, [u8; 3])> = Vec::new();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        let (left, right) = root.split_horizontally(W * 11 / 20);
        let grey = RGBColor(220, 220, 220);
        // Left: log2 particles against log10 ms.
        let xs: Vec<f64> = particles
            .iter()
            .map(|r| (r.particles as f64).log2())
            .collect();
        let (x0, x1) = (
            xs.iter().cloned().fold(f64::INFINITY, f64::min).floor(),
            xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil(),
        );
        let ms = |r: &ScalingRow, k: usize| match k {
            0 => r.simulate_ms,
            1 => r.draw_ms,
            _ => r.total_ms.median,
        };
        let all: Vec<f64> = particles
            .iter()
            .flat_map(|r| (0..3).map(move |k| ms(r, k)))
            .filter(|v| *v > 0.0)
            .map(f64::log10)
            .collect();
        let y0 = all.iter().cloned().fold(f64::INFINITY, f64::min).floor();
        let y1 = all.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil();
        if !particles.is_empty() && x1 > x0 && y1 > y0 {
            let mut chart = ChartBuilder::on(&left)
                .margin_top(50)
                .margin_bottom(60)
                .margin_left(80)
                .margin_right(20)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(err)?;
            let mut e = x0 as i32;
            while e as f64 <= x1 {
                let x = e as f64;
                chart
                    .draw_series(LineSeries::new([(x, y0), (x, y1)], grey))
                    .map_err(err)?;
                let (px, py) = chart.backend_coord(&(x, y0));
                let s = format!("2^{e}");
                labels.push((px - width(&s, 2) / 2, py + 12, 2, s, [0; 3]));
                e += 2;
            }
            let mut e = y0 as i32;
            while e as f64 <= y1 {
                let y = e as f64;
                chart
                    .draw_series(LineSeries::new([(x0, y), (x1, y)], grey))
                    .map_err(err)?;
                let (px, py) = chart.backend_coord(&(x0, y));
                let s = format!("{}", 10f64.powi(e));
                labels.push((px - width(&s, 2) - 8, py - 7, 2, s, [0; 3]));
                e += 1;
            }
            for (k, (name, color)) in SERIES.iter().enumerate() {
                let pts: Vec<(f64, f64)> = particles
                    .iter()
                    .zip(&xs)
                    .filter(|(r, _)| ms(r, k) > 0.0)
                    .map(|(r, &x)| (x, ms(r, k).log10()))
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                    .map_err(err)?;
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(err)?;
                let (lx, ly) = chart.backend_coord(&(x0, y1));
                labels.push((
                    lx + 16,
                    ly + 10 + 22 * k as i32,
                    2,
                    name.to_string(),
                    [color.0, color.1, color.2],
                ));
            }
            let (px, py) = chart.backend_coord(&(x0, y1));
            labels.push((
                px,
                py - 36,
                2,
                "fountain, ms per frame (640x360, splat)".into(),
                [0; 3],
            ));
            let (px, py) = chart.backend_coord(&((x0 + x1) / 2.0, y0));
            labels.push((
                px - width("particles", 2) / 2,
                py + 32,
                2,
                "particles".into(),
                [0; 3],
            ));
        }
        // Right: depth maps against the update pass.
        if !maps.is_empty() {
            let m1 = maps.iter().map(|r| r.depth_maps).max().unwrap_or(1).max(1) as f64;
            let t1 = maps
                .iter()
                .map(|r| r.total_ms.max)
                .fold(0.0, f64::max)
                .max(1e-3)
                * 1.15;
            let mut chart = ChartBuilder::on(&right)
                .margin_top(50)
                .margin_bottom(60)
                .margin_left(80)
                .margin_right(30)
                .build_cartesian_2d(-0.3..m1 + 0.3, 0.0..t1)
                .map_err(err)?;
            let step = nice_step(t1 / 5.0);
            let mut y = 0.0;
            while y <= t1 {
                chart
                    .draw_series(LineSeries::new([(-0.3, y), (m1 + 0.3, y)], grey))
                    .map_err(err)?;
                let (px, py) = chart.backend_coord(&(-0.3, y));
                let s = trim(y);
                labels.push((px - width(&s, 2) - 8, py - 7, 2, s, [0; 3]));
                y += step;
            }
            for k in 0..=m1 as u32 {
                let (px, py) = chart.backend_coord(&(k as f64, 0.0));
                let s = k.to_string();
                labels.push((px - width(&s, 2) / 2, py + 12, 2, s, [0; 3]));
            }
            let color = RGBColor(44, 160, 44);
            let pts: Vec<(f64, f64)> = maps
                .iter()
                .map(|r| (r.depth_maps as f64, r.total_ms.median))
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                .map_err(err)?;
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(err)?;
            // The spread as a bar at each point.
            for r in &maps {
                let x = r.depth_maps as f64;
                chart
                    .draw_series(LineSeries::new(
                        [(x, r.total_ms.min), (x, r.total_ms.max)],
                        color,
                    ))
                    .map_err(err)?;
            }
            let (px, py) = chart.backend_coord(&(-0.3, t1));
            let n = maps[0].particles;
            labels.push((px, py - 36, 2, format!("step ms at {n} particles"), [0; 3]));
            let (px, py) = chart.backend_coord(&(m1 / 2.0, 0.0));
            labels.push((
                px - width("depth maps", 2) / 2,
                py + 32,
                2,
                "depth maps".into(),
                [0; 3],
            ));
        }
        root.present().map_err(err)?;
    }
    for (x, y, s, t, rgb) in &labels {
        text(&mut buf, *x, *y, *s, t, *rgb);
    }
    let name: String = adapter.chars().take(90).collect();
    text(&mut buf, 10, H as i32 - 14, 1, &name, [90; 3]);
    let img = image::RgbImage::from_raw(W, H, buf).ok_or("the plot's buffer has the wrong size")?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| format!("cannot encode the plot: {e}"))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    snowdrift::io::write_atomic(path, &png)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// 1, 2 or 5 times a power of ten, at least `x`.
fn nice_step(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= x)
        .unwrap_or(10.0 * p)
}

/// A tick label without trailing zeros.
fn trim(y: f64) -> String {
    let s = format!("{y:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}
