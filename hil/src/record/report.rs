//! `report.html`: one self-contained page per run, for a person to look at.
//!
//! What it shows: the summary numbers and the expectation verdicts; the true
//! trajectory over a map of the arena (walls, obstacles, the dock's walls and
//! axis) coloured by time; state of charge, battery voltage, charge current,
//! physiology, drives and fuzz over time, with dock-contact episodes shaded
//! and brownouts and rescues marked.
//!
//! What it must not know: the loop or the firmware. It reads tick records,
//! events, the [`Summary`] and the world's layout.
//!
//! Invariants:
//! - the time series take bounded memory and page size whatever the run
//!   length: ticks are decimated online into at most [`BUCKETS`] buckets
//!   that keep each series' minimum and maximum, so spikes survive and every
//!   series has at most `2 * BUCKETS` points;
//! - the trajectory is drawn at full rate: every tick's position, except
//!   those that moved less than [`MIN_STEP_M`] from the last one kept
//!   (memory) or land on the same whole pixel as the point before it (the
//!   page; SVG coordinates are whole pixels, so that drops nothing drawn).
//!   It grows with the distance travelled, not the time spent still: a
//!   point (about eight bytes of page) per pixel of path, at most one per
//!   tick. A two-hour `first-life` (325 m travelled) draws 53,500 points
//!   and its page is 0.65 MB (0.27 MB with one vertex per bucket); any
//!   two hours at 20 Hz stay under 1.5 MB;
//! - self-contained: inline SVG and CSS, no scripts, no external assets;
//! - the page parses as XML (XHTML-compatible markup, all text escaped).

use std::fmt::Write as _;
use std::path::Path;

use emergent_twin::world::config::{ObstacleShape, PlanarPose, WorldConfig};
use plotters::prelude::*;

use super::RecordError;
use super::decimate::{Decimator, Merge};
use super::summary::Summary;
use crate::signals::{Event, EventKind, TickRecord, VARIABLES};

/// Buckets per run. Each plotted series then has at most twice as many points.
pub const BUCKETS: usize = 1000;

/// Moves shorter than this are not kept for the trajectory: an eighth of a
/// pixel on first-life's 3 m room, under a pixel on any room of a metre or
/// more; it only spares memory while the robot stands still.
pub const MIN_STEP_M: f32 = 0.0005;

/// The trajectory is this many polylines, one per slice of the run's time,
/// each in its own colour.
const TRAJECTORY_BANDS: usize = 100;

/// Series kept per bucket: soc, battery_v, charge_current_a, fuzz, then the
/// seven physiology variables and the seven drives.
const SERIES: usize = 4 + 2 * VARIABLES.len();
const SOC: usize = 0;
const BATTERY_V: usize = 1;
const CHARGE_A: usize = 2;
const FUZZ: usize = 3;
const PHYSIOLOGY: usize = 4;
const DRIVES: usize = 4 + VARIABLES.len();

/// A run of consecutive ticks, reduced to what the page draws.
#[derive(Clone, Debug)]
struct Bucket {
    first_s: f64,
    last_s: f64,
    min: [f32; SERIES],
    max: [f32; SERIES],
    contact: bool,
    brownouts: u32,
    rescues: u32,
}

impl Merge for Bucket {
    fn merge(&mut self, later: &Self) {
        self.last_s = later.last_s;
        for i in 0..SERIES {
            // f32::min/max skip NaN, so a bad sample cannot blank a bucket.
            self.min[i] = self.min[i].min(later.min[i]);
            self.max[i] = self.max[i].max(later.max[i]);
        }
        self.contact |= later.contact;
        self.brownouts += later.brownouts;
        self.rescues += later.rescues;
    }
}

/// Builds `report.html` from the run as it goes.
#[derive(Clone, Debug)]
pub struct ReportBuilder {
    buckets: Decimator<Bucket>,
    /// The trajectory: simulated seconds and true position (m) of every
    /// tick that moved at least [`MIN_STEP_M`] from the last one kept.
    path: Vec<(f64, f32, f32)>,
}

impl Default for ReportBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl ReportBuilder {
    /// An empty report.
    #[must_use]
    pub fn new() -> Self {
        Self {
            buckets: Decimator::new(BUCKETS),
            path: Vec::new(),
        }
    }

    /// Takes in one tick and the events that happened with it.
    pub fn observe(&mut self, r: &TickRecord, events: &[Event]) {
        let t = &r.truth;
        let mut v = [f32::NAN; SERIES];
        v[SOC] = t.soc;
        v[BATTERY_V] = t.battery_v;
        v[CHARGE_A] = t.charge_current_a;
        v[FUZZ] = r.fuzz;
        v[PHYSIOLOGY..DRIVES].copy_from_slice(&r.physiology);
        v[DRIVES..].copy_from_slice(&r.drives);
        let count = |f: fn(&EventKind) -> bool| events.iter().filter(|e| f(&e.kind)).count() as u32;
        let sim_s = if r.sim_s.is_finite() { r.sim_s } else { 0.0 };
        self.buckets.push(Bucket {
            first_s: sim_s,
            last_s: sim_s,
            min: v,
            max: v,
            contact: t.contact,
            brownouts: count(|k| matches!(k, EventKind::Brownout)),
            rescues: count(|k| matches!(k, EventKind::Rescue { .. })),
        });
        let (x, y) = (t.x_m, t.y_m);
        let moved = self
            .path
            .last()
            .is_none_or(|&(_, px, py)| (x - px).hypot(y - py) >= MIN_STEP_M);
        if x.is_finite() && y.is_finite() && moved {
            self.path.push((sim_s, x, y));
        }
    }

    /// Writes the page to `path`.
    pub fn finish(
        self,
        summary: &Summary,
        world: &WorldConfig,
        path: &Path,
    ) -> Result<(), RecordError> {
        let html = self
            .render(summary, world)
            .map_err(|(chart, what)| RecordError::Plot {
                path: path.to_path_buf(),
                chart,
                what,
            })?;
        std::fs::write(path, html).map_err(|source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// The page as text; an error names the chart that failed.
    fn render(&self, s: &Summary, world: &WorldConfig) -> Result<String, (&'static str, String)> {
        let buckets: Vec<&Bucket> = self.buckets.buckets().collect();
        let mut html = String::with_capacity(1 << 20);
        html.push_str(
            "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n\
             <meta charset=\"utf-8\"/>\n",
        );
        let _ = writeln!(
            html,
            "<title>{} seed {}</title>",
            escape(&s.scenario),
            s.seed
        );
        html.push_str(STYLE);
        html.push_str("</head>\n<body>\n");
        let verdict = if s.passed() { "pass" } else { "fail" };
        let _ = writeln!(
            html,
            "<h1>{} <span class=\"{verdict}\">{}</span></h1>",
            escape(&s.scenario),
            verdict.to_uppercase()
        );
        let _ = writeln!(
            html,
            "<p>seed {} · {} ticks · {:.1} simulated minutes · state hash <code>{}</code></p>",
            s.seed,
            s.ticks,
            s.sim_s / 60.0,
            escape(&s.state_hash)
        );

        html.push_str("<h2>Expectations</h2>\n");
        if s.expectations.is_empty() {
            html.push_str("<p>The scenario states no expectations.</p>\n");
        } else {
            html.push_str(
                "<table>\n<tr><th>expectation</th><th>verdict</th><th>detail</th></tr>\n",
            );
            for e in &s.expectations {
                let (class, word) = if e.passed {
                    ("pass", "pass")
                } else {
                    ("fail", "FAIL")
                };
                let _ = writeln!(
                    html,
                    "<tr><td><code>{}</code></td><td class=\"{class}\">{word}</td><td>{}</td></tr>",
                    escape(&e.name),
                    escape(&e.detail)
                );
            }
            html.push_str("</table>\n");
        }

        html.push_str("<h2>Summary</h2>\n<table>\n");
        let story = &s.storyline;
        let or_none =
            |v: Option<f64>, unit: &str| v.map_or("none".into(), |v| format!("{v:.2}{unit}"));
        let rows: [(&str, String); 21] = [
            ("simulated time", format!("{:.1} s", s.sim_s)),
            ("wall time", format!("{:.2} s", s.wall_s)),
            ("real-time factor", format!("{:.1}×", s.real_time_factor)),
            ("dock contacts", s.dock_contacts.to_string()),
            ("charging", format!("{:.1} s", s.charging_s)),
            ("min SoC", format!("{:.3}", s.min_soc)),
            ("final SoC", format!("{:.3}", s.final_soc)),
            ("collisions", s.collisions.to_string()),
            ("distance", format!("{:.2} m", s.distance_m)),
            ("brownouts", s.brownouts.to_string()),
            ("rescues", s.rescues.to_string()),
            (
                "self-docks (begun hungry)",
                format!("{} ({})", story.self_docks, story.self_docks_hungry),
            ),
            (
                "docking episodes (≥ 5 s)",
                story.docking_episodes.to_string(),
            ),
            (
                "seated per contact, median / p90",
                format!(
                    "{:.1} s / {:.1} s",
                    story.seated_s_median, story.seated_s_p90
                ),
            ),
            (
                "hunger onset SoC (median)",
                or_none(story.hunger_onset_soc, ""),
            ),
            (
                "hungry share of time alive",
                format!("{:.3}", story.hungry_fraction),
            ),
            (
                "stall fraction off the dock",
                format!("{:.3}", story.stall_fraction),
            ),
            ("clamped inputs", s.clamped_inputs.to_string()),
            ("tick p50", format!("{} ns", s.tick_ns.p50)),
            ("tick max", format!("{} ns", s.tick_ns.max)),
            ("ticks", s.ticks.to_string()),
        ];
        for (k, v) in rows {
            let _ = writeln!(html, "<tr><th>{k}</th><td>{}</td></tr>", escape(&v));
        }
        html.push_str("</table>\n");

        html.push_str("<h2>Trajectory</h2>\n");
        html.push_str(&strip_xml_decl(
            map_svg(&self.path, world).map_err(|e| ("map", e))?,
        ));
        html.push_str(
            "\n<p class=\"note\">True pose, dark (start) to yellow (end); caretaker moves \
             appear as straight jumps. Grey: walls and obstacles; blue: dock walls; dashed: \
             dock axis.</p>\n",
        );

        let line = |name, series, colour| Line {
            name,
            series,
            colour,
        };
        let variables = |first: usize| -> Vec<Line> {
            VARIABLES
                .iter()
                .enumerate()
                .map(|(i, v)| line(v, first + i, i))
                .collect()
        };
        let mut drives = variables(DRIVES);
        drives.push(line("fuzz", FUZZ, VARIABLES.len()));
        let sections = [
            (
                "Energy",
                vec![
                    TimeChart {
                        id: "soc",
                        title: "state of charge",
                        lines: vec![line("soc", SOC, 0)],
                        y_range: Some((0.0, 1.0)),
                    },
                    TimeChart {
                        id: "battery_v",
                        title: "battery voltage (V)",
                        lines: vec![line("battery_v", BATTERY_V, 1)],
                        y_range: None,
                    },
                    TimeChart {
                        id: "charge_current_a",
                        title: "charge current (A)",
                        lines: vec![line("charge_current_a", CHARGE_A, 2)],
                        y_range: None,
                    },
                ],
            ),
            (
                "Physiology and drives",
                vec![
                    TimeChart {
                        id: "physiology",
                        title: "physiology",
                        lines: variables(PHYSIOLOGY),
                        y_range: Some((0.0, 1.0)),
                    },
                    TimeChart {
                        id: "drives",
                        title: "drives and fuzz",
                        lines: drives,
                        y_range: None,
                    },
                ],
            ),
        ];
        for (heading, charts) in sections {
            let _ = writeln!(html, "<h2>{heading}</h2>");
            for chart in charts {
                let svg = time_svg(&buckets, &s.storyline.self_dock_spans_s, &chart)
                    .map_err(|e| (chart.id, e))?;
                html.push_str(&strip_xml_decl(svg));
                html.push('\n');
            }
        }
        html.push_str(
            "<p class=\"note\">Green bands: electrical contact with the dock; dark green: \
             self-docks, seatings of a minute or more that the robot reached on its own from \
             more than a metre away. Red lines: \
             brownouts; orange lines: rescues. Each bucket shows its minimum and maximum, so \
             one-tick spikes remain visible.</p>\n",
        );
        html.push_str("\n</body>\n</html>\n");
        Ok(html)
    }
}

pub(crate) const STYLE: &str = "<style>\n\
body { font-family: sans-serif; margin: 2em; color: #222; max-width: 1000px; }\n\
table { border-collapse: collapse; margin-bottom: 1em; }\n\
td, th { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }\n\
.pass { color: #1a7f37; font-weight: bold; }\n\
.fail { color: #cf222e; font-weight: bold; }\n\
.note { color: #666; font-size: 0.9em; }\n\
svg { display: block; margin: 0.5em 0; }\n\
</style>\n";

/// Escapes text for HTML and XML alike.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            // Control characters are not allowed in XML 1.0 text.
            c if c.is_control() && c != '\n' && c != '\t' => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}

/// An inline `<svg>` must not carry an XML declaration.
pub(crate) fn strip_xml_decl(svg: String) -> String {
    match svg.find("<svg") {
        Some(0) | None => svg,
        Some(i) => svg[i..].to_string(),
    }
}

/// Distinguishable line colours (Okabe–Ito, then two extra).
const PALETTE: [RGBColor; 9] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
    RGBColor(150, 60, 200),
];

/// Viridis, sampled at five stops and interpolated: dark purple at 0,
/// yellow at 1; readable in grey and by most colour-blind readers.
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Minimum and maximum of each bucket as a zig-zag, so the envelope and any
/// spike are drawn; non-finite values are left out.
fn envelope(buckets: &[&Bucket], series: usize) -> Vec<(f64, f64)> {
    let mut points = Vec::with_capacity(2 * buckets.len());
    for b in buckets {
        let t_min = b.first_s / 60.0;
        for v in [b.min[series], b.max[series]] {
            if v.is_finite() {
                points.push((t_min, f64::from(v)));
            }
        }
    }
    points
}

/// Time spans (minutes) of consecutive buckets with dock contact.
fn contact_spans(buckets: &[&Bucket]) -> Vec<(f64, f64)> {
    let mut spans: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<(f64, f64)> = None;
    for b in buckets {
        if b.contact {
            let end = b.last_s / 60.0;
            open = Some(match open {
                Some((start, _)) => (start, end),
                None => (b.first_s / 60.0, end),
            });
        } else if let Some(span) = open.take() {
            spans.push(span);
        }
    }
    spans.extend(open);
    spans
}

/// One plotted series: its legend name, its index in a bucket, its colour.
struct Line {
    name: &'static str,
    series: usize,
    colour: usize,
}

/// A chart over simulated time.
struct TimeChart {
    /// Names the chart in errors.
    id: &'static str,
    title: &'static str,
    lines: Vec<Line>,
    /// Fixed y range, or `None` to fit the data.
    y_range: Option<(f64, f64)>,
}

fn time_svg(
    buckets: &[&Bucket],
    self_docks: &[[f64; 2]],
    chart_spec: &TimeChart,
) -> Result<String, String> {
    let TimeChart {
        title,
        lines: series,
        y_range,
        ..
    } = chart_spec;
    let y_range = *y_range;
    let t_end = buckets.last().map_or(1.0, |b| b.last_s / 60.0);
    let t_end = if t_end > 0.0 { t_end } else { 1.0 };
    let lines: Vec<Vec<(f64, f64)>> = series.iter().map(|l| envelope(buckets, l.series)).collect();
    let (y0, y1) = y_range.unwrap_or_else(|| {
        let (lo, hi) = lines
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, v)| {
                (lo.min(*v), hi.max(*v))
            });
        if lo.is_finite() && hi.is_finite() {
            let pad = ((hi - lo) * 0.05).max(1e-3);
            (lo - pad, hi + pad)
        } else {
            (0.0, 1.0)
        }
    });
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 260)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(56)
            .right_y_label_area_size(if series.len() > 1 { 110 } else { 8 })
            .build_cartesian_2d(0.0..t_end, y0..y1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("simulated time (min)")
            .max_light_lines(0)
            .draw()
            .map_err(|x| e(&x))?;
        let shade = RGBColor(0, 170, 0).mix(0.15).filled();
        chart
            .draw_series(
                contact_spans(buckets)
                    .into_iter()
                    .map(|(a, b)| Rectangle::new([(a, y0), (b, y1)], shade)),
            )
            .map_err(|x| e(&x))?;
        let own = RGBColor(0, 110, 60).mix(0.35).filled();
        chart
            .draw_series(
                self_docks
                    .iter()
                    .map(|[a, b]| Rectangle::new([(a / 60.0, y0), (b / 60.0, y1)], own)),
            )
            .map_err(|x| e(&x))?;
        let brownout: fn(&&&Bucket) -> bool = |b| b.brownouts > 0;
        let rescue: fn(&&&Bucket) -> bool = |b| b.rescues > 0;
        for (colour, marked) in [
            (RGBColor(207, 34, 46), brownout),
            (RGBColor(230, 140, 0), rescue),
        ] {
            chart
                .draw_series(buckets.iter().filter(marked).map(|b| {
                    let t = b.first_s / 60.0;
                    PathElement::new(vec![(t, y0), (t, y1)], colour.stroke_width(1))
                }))
                .map_err(|x| e(&x))?;
        }
        for (line, points) in series.iter().zip(lines) {
            let (name, c) = (line.name, line.colour);
            let style = colour(c).stroke_width(1);
            let legend = colour(c);
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(|x| e(&x))?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], legend));
        }
        if series.len() > 1 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .margin(4)
                .label_font(("sans-serif", 11))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200))
                .draw()
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// A planar pose's transform of a point given in its frame.
fn place(pose: &PlanarPose, (x, y): (f64, f64)) -> (f64, f64) {
    let yaw = f64::from(pose.yaw_deg).to_radians();
    let (s, c) = yaw.sin_cos();
    (
        f64::from(pose.x_m) + c * x - s * y,
        f64::from(pose.y_m) + s * x + c * y,
    )
}

/// A straight wall or line from one point to another, metres.
type Segment = [(f64, f64); 2];

/// The dock's wall segments in the world, from the twin's own outline of
/// the dock, and its axis.
fn dock_walls(world: &WorldConfig) -> (Vec<Segment>, Segment) {
    let pose = &world.dock.pose;
    let outline = world.dock_outline();
    let local = |(x, y): (f32, f32)| place(pose, (f64::from(x), f64::from(y)));
    let walls = outline
        .walls()
        .map(|w| [local(w.from), local(w.to)])
        .filter(|[a, b]| [a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()))
        .collect();
    let axis = [
        local((outline.apex.0, 0.0)),
        place(pose, (f64::from(outline.mouth_x_m) + 0.4, 0.0)),
    ];
    (walls, axis)
}

fn obstacle_outline(shape: &ObstacleShape, pose: &PlanarPose) -> Vec<(f64, f64)> {
    match *shape {
        ObstacleShape::Box {
            size_x_m, size_y_m, ..
        } => {
            let (hx, hy) = (0.5 * f64::from(size_x_m), 0.5 * f64::from(size_y_m));
            [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
                .into_iter()
                .map(|p| place(pose, p))
                .collect()
        }
        ObstacleShape::Cylinder { radius_m, .. } => (0..32)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::TAU / 32.0;
                let r = f64::from(radius_m);
                place(pose, (r * a.cos(), r * a.sin()))
            })
            .collect(),
    }
}

/// The arena map with the trajectory `path` (seconds, x, y) over it.
fn map_svg(path: &[(f64, f32, f32)], world: &WorldConfig) -> Result<String, String> {
    let finite = |v: f32, fallback: f64| {
        let v = f64::from(v);
        if v.is_finite() && v > 0.0 {
            v
        } else {
            fallback
        }
    };
    let hx = 0.5 * finite(world.arena.size_x_m, 3.0);
    let hy = 0.5 * finite(world.arena.size_y_m, 2.0);
    let margin = 0.1;
    // Plot area in proportion to the arena, so circles stay round.
    let plot_w = 760.0;
    let plot_h = (plot_w * (hy + margin) / (hx + margin)).clamp(200.0, 1200.0);
    let (label_x, label_y, caption) = (32u32, 48u32, 28u32);
    let size = (
        plot_w as u32 + label_y + 16,
        plot_h as u32 + label_x + caption + 16,
    );
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption("trajectory over the arena", ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(label_x)
            .y_label_area_size(label_y)
            .build_cartesian_2d(-hx - margin..hx + margin, -hy - margin..hy + margin)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .max_light_lines(0)
            .draw()
            .map_err(|x| e(&x))?;
        let wall = RGBColor(110, 110, 110);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(-hx, -hy), (hx, hy)],
                wall.stroke_width(3),
            )))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(world.arena.obstacles.iter().map(|o| {
                Polygon::new(
                    obstacle_outline(&o.shape, &o.pose),
                    RGBColor(170, 170, 170).filled(),
                )
            }))
            .map_err(|x| e(&x))?;
        let (walls, axis) = dock_walls(world);
        let dock = RGBColor(0, 90, 200);
        chart
            .draw_series(
                walls
                    .into_iter()
                    .map(|[a, b]| PathElement::new(vec![a, b], dock.stroke_width(3))),
            )
            .map_err(|x| e(&x))?;
        chart
            .draw_series(DashedLineSeries::new(axis, 6, 4, dock.stroke_width(1)))
            .map_err(|x| e(&x))?;

        // Each point with its colour band, those on the pixel of the point
        // before left out.
        let t_end = path.last().map_or(0.0, |p| p.0).max(f64::MIN_POSITIVE);
        let mut points: Vec<(usize, (f64, f64))> = Vec::with_capacity(path.len());
        let mut last_pixel = None;
        for &(t, x, y) in path {
            let p = (f64::from(x), f64::from(y));
            let pixel = Some(chart.backend_coord(&p));
            if pixel != last_pixel {
                last_pixel = pixel;
                let band = (t / t_end * TRAJECTORY_BANDS as f64) as usize;
                points.push((band.min(TRAJECTORY_BANDS - 1), p));
            }
        }
        // One polyline per band, each starting where the one before ended.
        let mut joint = None;
        for band in points.chunk_by(|a, b| a.0 == b.0) {
            let c = viridis(band[0].0 as f64 / (TRAJECTORY_BANDS - 1) as f64);
            let line: Vec<(f64, f64)> = joint.into_iter().chain(band.iter().map(|p| p.1)).collect();
            joint = line.last().copied();
            chart
                .draw_series(std::iter::once(PathElement::new(line, c.stroke_width(2))))
                .map_err(|x| e(&x))?;
        }
        if let (Some(&(_, first)), Some(&(_, last))) = (points.first(), points.last()) {
            chart
                .draw_series([
                    Circle::new(first, 5, viridis(0.0).filled()),
                    Circle::new(last, 5, viridis(1.0).filled()),
                ])
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::SummaryBuilder;
    use crate::signals::Truth;

    fn tick(i: u32, (x_m, y_m): (f32, f32)) -> TickRecord {
        TickRecord {
            tick: i,
            sim_s: f64::from(i) / 20.0,
            sensors: vec![],
            actions: vec![],
            physiology: [0.5; VARIABLES.len()],
            drives: [0.1; VARIABLES.len()],
            fuzz: 0.0,
            truth: Truth {
                battery_v: 3.9,
                ..Truth::at(x_m, y_m, 0.8)
            },
        }
    }

    /// Points of the map's trajectory polylines (the only ones two pixels
    /// wide), each band's joint with the band before counted once.
    fn trajectory_points(html: &str) -> usize {
        let map = &html[html.find("<svg").expect("a map")..html.find("</svg>").expect("ends")];
        let lines: Vec<usize> = map
            .split("<polyline")
            .skip(1)
            .filter(|l| l.contains("stroke-width=\"2\""))
            .map(|l| {
                let points = l.split("points=\"").nth(1).expect("points");
                points[..points.find('"').expect("quoted")]
                    .split_whitespace()
                    .count()
            })
            .collect();
        lines.iter().sum::<usize>() - lines.len().saturating_sub(1)
    }

    #[test]
    fn the_trajectory_keeps_every_moving_tick_and_drops_standing_still() {
        let mut report = ReportBuilder::new();
        // Four laps of a 1 m circle at 1 cm a tick, 2.4 pixels on the
        // default 3 m room's map: 2,500 ticks, more than the buckets.
        let moving = 2500;
        for i in 0..moving {
            let a = i as f32 * 0.01;
            report.observe(&tick(i, (a.cos(), a.sin())), &[]);
        }
        // Then 500 ticks standing still with 0.1 mm of jitter.
        let a = (moving - 1) as f32 * 0.01;
        for i in moving..moving + 500 {
            let jitter = if i % 2 == 0 { 1e-4 } else { 0.0 };
            report.observe(&tick(i, (a.cos() + jitter, a.sin())), &[]);
        }
        let summary = SummaryBuilder::new("circle", 1, 20, (3.0, 3.0)).finish(1.0, 0, 0, vec![]);
        let html = report
            .render(&summary, &WorldConfig::default())
            .expect("renders");
        assert_eq!(trajectory_points(&html), moving as usize);
    }
}
