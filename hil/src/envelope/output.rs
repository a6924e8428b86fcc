//! What `rig dock-envelope` writes: heat maps, CSVs, the fraction lines.
//!
//! - `<design>-<speed>m_s.svg`: one heat map per design and speed, lateral
//!   offset at the mouth across, heading off the dock axis up, each cell
//!   coloured by its outcome, the mouth's edges marked;
//! - `compare.svg` (with two designs): every speed's map of both side by side;
//! - `runs.csv`: one row per approach;
//! - `capture.csv`: captured cells and the capture-area fraction per design
//!   and speed (`all` for the whole grid), and beside them the held cells
//!   and held-area fraction (captured, then on the pins for the rest hold
//!   with the motors off); with two designs, `difference` rows hold the
//!   second minus the first.
//!
//! What it must not know: how approaches are run.
//!
//! Invariants: CSV fields need no quoting (design names are letters,
//! digits, `-`, `_` and `.`; everything else is a number or an outcome
//! name); every file is written whole or the command fails naming it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::run::Outcome;
use super::{Envelope, EnvelopeError};

/// Pixels of one heat-map panel, its key included.
const PANEL_PX: (u32, u32) = (640, 420);
/// Pixels of the key at a panel's right.
const LEGEND_PX: u32 = 130;

/// Outcome colours (Okabe–Ito greens and oranges, a light grey for a miss).
fn colour(outcome: Outcome) -> RGBColor {
    match outcome {
        Outcome::Captured => RGBColor(0, 158, 115),
        Outcome::Bounced => RGBColor(230, 159, 0),
        Outcome::OutOfBand => RGBColor(213, 94, 0),
        Outcome::Missed => RGBColor(225, 225, 225),
    }
}

/// A speed as file names and captions show it (shortest exact form).
fn speed_text(speed_m_s: f32) -> String {
    format!("{speed_m_s}")
}

fn per_speed_file(e: &Envelope, speed_index: usize) -> String {
    let speed = e
        .design
        .grid
        .speeds_m_s
        .get(speed_index)
        .copied()
        .unwrap_or(0.0);
    format!("{}-{}m_s.svg", e.design.name, speed_text(speed))
}

/// The `runs.csv` text.
pub fn runs_csv(envelopes: &[Envelope]) -> String {
    let mut out = String::from(
        "design,speed_m_s,offset_m,yaw_deg,outcome,first_contact_s,captured_s,longest_hold_s,peak_pin_force_n,peak_speed_m_s,rest_held_s,held\n",
    );
    let opt = |v: Option<f32>| v.map_or(String::new(), |v| format!("{v:.3}"));
    for e in envelopes {
        for r in &e.results {
            let a = &r.approach;
            let _ = writeln!(
                out,
                "{},{},{:.4},{:.2},{},{},{},{:.3},{:.4},{:.3},{:.3},{}",
                e.design.name,
                speed_text(a.speed_m_s),
                a.offset_m,
                a.yaw_deg,
                r.outcome.name(),
                opt(r.first_contact_s),
                opt(r.captured_s),
                r.longest_hold_s,
                r.peak_pin_force_n,
                r.peak_speed_m_s,
                r.rest_held_s,
                r.held
            );
        }
    }
    out
}

/// Per-speed and whole-grid rows of `(label, speed index)`.
fn speed_rows(e: &Envelope) -> Vec<(String, Option<usize>)> {
    let g = &e.design.grid;
    g.speeds_m_s
        .iter()
        .enumerate()
        .map(|(i, &s)| (speed_text(s), Some(i)))
        .chain(core::iter::once(("all".to_owned(), None)))
        .collect()
}

/// The `capture.csv` text.
pub fn capture_csv(envelopes: &[Envelope]) -> String {
    let mut out =
        String::from("design,speed_m_s,cells,captured,capture_fraction,held,held_fraction\n");
    for e in envelopes {
        for (label, speed) in speed_rows(e) {
            let (captured, cells) = e.captured(speed);
            let (held, _) = e.held(speed);
            let _ = writeln!(
                out,
                "{},{label},{cells},{captured},{:.4},{held},{:.4}",
                e.design.name,
                e.capture_fraction(speed),
                e.held_fraction(speed)
            );
        }
    }
    if let [first, other] = envelopes {
        for (label, speed) in speed_rows(first) {
            let (a, cells) = first.captured(speed);
            let (b, _) = other.captured(speed);
            let (ha, _) = first.held(speed);
            let (hb, _) = other.held(speed);
            let _ = writeln!(
                out,
                "difference,{label},{cells},{},{:.4},{},{:.4}",
                b as i64 - a as i64,
                other.capture_fraction(speed) - first.capture_fraction(speed),
                hb as i64 - ha as i64,
                other.held_fraction(speed) - first.held_fraction(speed)
            );
        }
    }
    out
}

/// What the terminal shows: each design's fractions, and the difference.
pub fn fraction_lines(envelopes: &[Envelope]) -> Vec<String> {
    let pct = |f: f64| format!("{:.1} %", 100.0 * f);
    let mut lines: Vec<String> = envelopes
        .iter()
        .map(|e| {
            let (captured, cells) = e.captured(None);
            let speeds: Vec<String> = speed_rows(e)
                .into_iter()
                .filter_map(|(label, s)| {
                    s.map(|s| format!("{label} m/s {}", pct(e.capture_fraction(Some(s)))))
                })
                .collect();
            let (held, _) = e.held(None);
            format!(
                "{}: capture area {} of the grid ({captured} / {cells} approaches; held {:.0} s at rest: {}, {held}); {}",
                e.design.name,
                pct(e.capture_fraction(None)),
                e.design.success.rest_hold_s,
                pct(e.held_fraction(None)),
                speeds.join(", ")
            )
        })
        .collect();
    if let [first, other] = envelopes {
        let points = |s: Option<usize>| {
            format!(
                "{:+.1} points",
                100.0 * (other.capture_fraction(s) - first.capture_fraction(s))
            )
        };
        let speeds: Vec<String> = speed_rows(first)
            .into_iter()
            .filter_map(|(label, s)| s.map(|s| format!("{label} m/s {}", points(Some(s)))))
            .collect();
        lines.push(format!(
            "{} − {}: {}; {}; held {:+.1} points",
            other.design.name,
            first.design.name,
            points(None),
            speeds.join(", "),
            100.0 * (other.held_fraction(None) - first.held_fraction(None))
        ));
    }
    lines
}

/// Half a cell along an axis, or `fallback` when the axis has one value.
fn half_cell(step: f32, fallback: f32) -> f64 {
    f64::from(if step > 0.0 { 0.5 * step } else { fallback })
}

/// Draws one heat map on `area`.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    e: &Envelope,
    speed_index: usize,
) -> Result<(), String> {
    let err = |x: &dyn std::fmt::Display| x.to_string();
    let g = &e.design.grid;
    let hx = half_cell(g.offset_m.step(), 0.01);
    let hy = half_cell(g.yaw_deg.step(), 1.0);
    let x = f64::from(g.offset_m.from) - hx..f64::from(g.offset_m.to) + hx;
    let y = f64::from(g.yaw_deg.from) - hy..f64::from(g.yaw_deg.to) + hy;
    let speed = g.speeds_m_s.get(speed_index).copied().unwrap_or(0.0);
    let (captured, cells) = e.captured(Some(speed_index));
    let caption = format!(
        "{} at {} m/s: {:.0} % captured ({captured} / {cells})",
        e.design.name,
        speed_text(speed),
        100.0 * e.capture_fraction(Some(speed_index))
    );
    let (plot, key) = area.split_horizontally(PANEL_PX.0 - LEGEND_PX);
    let mut chart = ChartBuilder::on(&plot)
        .caption(caption, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(48)
        .build_cartesian_2d(x.clone(), y.clone())
        .map_err(|x| err(&x))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("lateral offset at the mouth (m)")
        .y_desc("heading off the dock axis (°)")
        .x_label_formatter(&|v| format!("{v:.2}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()
        .map_err(|x| err(&x))?;
    chart
        .draw_series(e.at_speed(speed_index).map(|r| {
            let (cx, cy) = (
                f64::from(r.approach.offset_m),
                f64::from(r.approach.yaw_deg),
            );
            let fill = colour(r.outcome).filled();
            Rectangle::new([(cx - hx, cy - hy), (cx + hx, cy + hy)], fill)
        }))
        .map_err(|x| err(&x))?;
    // Cell borders, so single cells read as cells.
    chart
        .draw_series(e.at_speed(speed_index).map(|r| {
            let (cx, cy) = (
                f64::from(r.approach.offset_m),
                f64::from(r.approach.yaw_deg),
            );
            Rectangle::new(
                [(cx - hx, cy - hy), (cx + hx, cy + hy)],
                WHITE.stroke_width(1),
            )
        }))
        .map_err(|x| err(&x))?;
    let half_mouth_m = f64::from(0.5 * e.design.dock.mouth_width_m);
    let edge = BLACK.mix(0.6).stroke_width(1);
    chart
        .draw_series(
            [-half_mouth_m, half_mouth_m]
                .into_iter()
                .filter(|m| x.contains(m))
                .map(|m| PathElement::new(vec![(m, y.start), (m, y.end)], edge)),
        )
        .map_err(|x| err(&x))?;

    // The key, beside the map so it hides no cell.
    let font = ("sans-serif", 12).into_font().color(&BLACK);
    let row = |i: i32| 60 + 22 * i;
    for (i, outcome) in (0i32..).zip(Outcome::ALL) {
        let count = e
            .at_speed(speed_index)
            .filter(|r| r.outcome == outcome)
            .count();
        let y = row(i);
        key.draw(&Rectangle::new(
            [(4, y - 6), (16, y + 6)],
            colour(outcome).filled(),
        ))
        .map_err(|x| err(&x))?;
        key.draw(&Text::new(
            format!("{} ({count})", outcome.name()),
            (22, y - 7),
            font.clone(),
        ))
        .map_err(|x| err(&x))?;
    }
    let y = row(Outcome::ALL.len() as i32);
    key.draw(&PathElement::new(vec![(4, y), (16, y)], edge))
        .map_err(|x| err(&x))?;
    key.draw(&Text::new("mouth edges", (22, y - 7), font))
        .map_err(|x| err(&x))?;
    Ok(())
}

/// An SVG of heat maps, `(envelope, speed index)` each, `columns` wide.
pub fn heat_maps_svg(panels: &[(&Envelope, usize)], columns: usize) -> Result<String, String> {
    let columns = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(columns).max(1);
    let mut svg = String::new();
    {
        let size = (PANEL_PX.0 * columns as u32, PANEL_PX.1 * rows as u32);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|x| x.to_string())?;
        for (area, (e, speed_index)) in root.split_evenly((rows, columns)).iter().zip(panels) {
            panel(area, e, *speed_index)?;
        }
        root.present().map_err(|x| x.to_string())?;
    }
    Ok(svg)
}

fn write(path: PathBuf, text: &str, written: &mut Vec<PathBuf>) -> Result<(), EnvelopeError> {
    std::fs::write(&path, text).map_err(|source| EnvelopeError::Output {
        path: path.clone(),
        source,
    })?;
    written.push(path);
    Ok(())
}

fn write_svg(
    path: PathBuf,
    panels: &[(&Envelope, usize)],
    columns: usize,
    written: &mut Vec<PathBuf>,
) -> Result<(), EnvelopeError> {
    let svg = heat_maps_svg(panels, columns).map_err(|message| EnvelopeError::Draw {
        path: path.clone(),
        message,
    })?;
    write(path, &svg, written)
}

/// Writes every output into `dir` (created if missing); returns the files.
///
/// # Errors
/// [`EnvelopeError::Output`] or [`EnvelopeError::Draw`] naming the file.
pub fn write_all(dir: &Path, envelopes: &[Envelope]) -> Result<Vec<PathBuf>, EnvelopeError> {
    std::fs::create_dir_all(dir).map_err(|source| EnvelopeError::Output {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    write(dir.join("runs.csv"), &runs_csv(envelopes), &mut written)?;
    write(
        dir.join("capture.csv"),
        &capture_csv(envelopes),
        &mut written,
    )?;
    for e in envelopes {
        for speed_index in 0..e.design.grid.speeds_m_s.len() {
            write_svg(
                dir.join(per_speed_file(e, speed_index)),
                &[(e, speed_index)],
                1,
                &mut written,
            )?;
        }
    }
    if let [first, other] = envelopes {
        let panels: Vec<(&Envelope, usize)> = (0..first.design.grid.speeds_m_s.len())
            .flat_map(|s| [(first, s), (other, s)])
            .collect();
        write_svg(dir.join("compare.svg"), &panels, 2, &mut written)?;
    }
    Ok(written)
}
