//! A small SVG chart: axes with ticks and units, a legend, lines, bands and
//! points with error bars, on linear or logarithmic axes. Text is plain SVG, so
//! no fonts are embedded and the page needs nothing from the network.

use std::fmt::Write as _;

/// One thing drawn on a chart.
#[derive(Debug, Clone)]
pub enum Series {
    /// A polyline.
    Line {
        /// The legend's name.
        name: String,
        /// An SVG colour.
        color: &'static str,
        /// The vertices (x, y).
        points: Vec<(f64, f64)>,
        /// Drawn dashed.
        dashed: bool,
    },
    /// Markers, optionally with vertical error bars (low, high).
    Points {
        /// The legend's name.
        name: String,
        /// An SVG colour.
        color: &'static str,
        /// The markers (x, y).
        points: Vec<(f64, f64)>,
        /// Each marker's error bar (low, high), if any.
        errors: Option<Vec<(f64, f64)>>,
    },
    /// A filled band between two curves over the same x.
    Band {
        /// The legend's name.
        name: String,
        /// An SVG colour.
        color: &'static str,
        /// The abscissae.
        x: Vec<f64>,
        /// The lower curve at each x.
        low: Vec<f64>,
        /// The upper curve at each x.
        high: Vec<f64>,
    },
}

/// A chart.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Logarithmic x.
    pub log_x: bool,
    /// Logarithmic y.
    pub log_y: bool,
    /// One unit of x as long on the page as one unit of y (both axes linear):
    /// a crater's shape, not stretched to fill the plot.
    pub equal_aspect: bool,
    /// What is drawn.
    pub series: Vec<Series>,
}

const W: f64 = 640.0;
const H: f64 = 400.0;
const L: f64 = 70.0;
const R: f64 = 170.0;
const T: f64 = 36.0;
const B: f64 = 50.0;

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 7.0)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() * step;
    (0..20)
        .map(|i| first + i as f64 * step)
        .take_while(|t| *t <= hi + 1e-9 * span)
        .collect()
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The x and y ranges widened so that one unit of each is as long on the
/// plot: the range that is short for its side grows, x to the right (a radius
/// starts at the axis), y equally at both ends.
fn equal_aspect(x: (f64, f64), y: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let (per_x, per_y) = ((x.1 - x.0) / (W - L - R), (y.1 - y.0) / (H - T - B));
    if per_x > per_y {
        let grow = 0.5 * (per_x * (H - T - B) - (y.1 - y.0));
        (x, (y.0 - grow, y.1 + grow))
    } else {
        ((x.0, x.0 + per_y * (W - L - R)), y)
    }
}

impl Chart {
    fn all_points(&self) -> Vec<(f64, f64)> {
        let mut v = Vec::new();
        for s in &self.series {
            match s {
                Series::Line { points, .. } => v.extend(points.iter().copied()),
                Series::Points { points, errors, .. } => {
                    v.extend(points.iter().copied());
                    if let Some(e) = errors {
                        v.extend(points.iter().zip(e).flat_map(|(p, (lo, hi))| [(p.0, *lo), (p.0, *hi)]));
                    }
                }
                Series::Band { x, low, high, .. } => {
                    v.extend(x.iter().copied().zip(low.iter().copied()));
                    v.extend(x.iter().copied().zip(high.iter().copied()));
                }
            }
        }
        v.into_iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && (!self.log_x || *x > 0.0) && (!self.log_y || *y > 0.0))
            .collect()
    }

    /// The chart as a standalone `<svg>` element.
    pub fn render(&self) -> String {
        let f = self.frame();
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {W} {H}" width="{W}" height="{H}" font-family="sans-serif" font-size="12" role="img" aria-label="{}">"#,
            esc(&self.title)
        );
        let _ = write!(s, r#"<rect x="0" y="0" width="{W}" height="{H}" fill="white"/>"#);
        let _ = write!(
            s,
            r#"<text x="{}" y="20" text-anchor="middle" font-size="14" font-weight="bold">{}</text>"#,
            (L + W - R) / 2.0,
            esc(&self.title)
        );
        self.axes(&f, &mut s);
        for series in &self.series {
            f.draw(series, &mut s);
        }
        self.legend(&mut s);
        s.push_str("</svg>");
        s
    }

    /// The plotted ranges (in log10 on a logarithmic axis): the data's, with
    /// 5% room in y (and 0 in view when the data are positive), equal scales
    /// where asked.
    fn frame(&self) -> Frame {
        let f = Frame {
            log_x: self.log_x,
            log_y: self.log_y,
            x: (0.0, 1.0),
            y: (0.0, 1.0),
        };
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in self.all_points() {
            x0 = x0.min(f.tx(x));
            x1 = x1.max(f.tx(x));
            y0 = y0.min(f.ty(y));
            y1 = y1.max(f.ty(y));
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        if x1 - x0 < 1e-12 {
            x0 -= 0.5;
            x1 += 0.5;
        }
        if y1 - y0 < 1e-12 {
            y0 -= 0.5;
            y1 += 0.5;
        }
        let pad = 0.05 * (y1 - y0);
        let (y0, y1) = (
            if self.log_y {
                y0 - pad
            } else {
                (y0 - pad).min(if y0 >= 0.0 { 0.0 } else { y0 - pad })
            },
            y1 + pad,
        );
        let (x, y) = if self.equal_aspect && !self.log_x && !self.log_y {
            equal_aspect((x0, x1), (y0, y1))
        } else {
            ((x0, x1), (y0, y1))
        };
        Frame { x, y, ..f }
    }

    /// The plot's border, ticks, grid and axis labels.
    fn axes(&self, f: &Frame, s: &mut String) {
        let _ = write!(
            s,
            r##"<rect x="{L}" y="{T}" width="{}" height="{}" fill="none" stroke="#333"/>"##,
            W - L - R,
            H - T - B
        );
        let ticks = |lo: f64, hi: f64, log: bool| -> Vec<(f64, String)> {
            if log {
                (lo.floor() as i32..=hi.ceil() as i32)
                    .map(|e| e as f64)
                    .filter(|e| *e >= lo && *e <= hi)
                    .map(|e| (10f64.powf(e), format!("1e{e}")))
                    .collect()
            } else {
                nice_ticks(lo, hi).into_iter().map(|t| (t, fmt_tick(t))).collect()
            }
        };
        for (v, label) in ticks(f.x.0, f.x.1, self.log_x) {
            let x = f.px(v);
            let _ = write!(
                s,
                r##"<line x1="{x:.1}" y1="{T}" x2="{x:.1}" y2="{}" stroke="#ddd"/><text x="{x:.1}" y="{}" text-anchor="middle">{label}</text>"##,
                H - B,
                H - B + 16.0
            );
        }
        for (v, label) in ticks(f.y.0, f.y.1, self.log_y) {
            let y = f.py(v);
            let _ = write!(
                s,
                r##"<line x1="{L}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{label}</text>"##,
                W - R,
                L - 6.0,
                y + 4.0
            );
        }
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (L + W - R) / 2.0,
            H - 12.0,
            esc(&self.x_label)
        );
        let _ = write!(
            s,
            r#"<text x="16" y="{}" text-anchor="middle" transform="rotate(-90 16 {})">{}</text>"#,
            (T + H - B) / 2.0,
            (T + H - B) / 2.0,
            esc(&self.y_label)
        );
    }

    /// One entry per series, right of the plot.
    fn legend(&self, s: &mut String) {
        for (i, series) in self.series.iter().enumerate() {
            let (name, color, kind) = match series {
                Series::Line {
                    name, color, dashed, ..
                } => (name, color, if *dashed { 1 } else { 0 }),
                Series::Points { name, color, .. } => (name, color, 2),
                Series::Band { name, color, .. } => (name, color, 3),
            };
            let y = T + 14.0 + 18.0 * i as f64;
            let x = W - R + 10.0;
            let mark = match kind {
                0 => format!(
                    r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" stroke="{color}" stroke-width="2"/>"#,
                    x + 18.0
                ),
                1 => format!(
                    r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" stroke="{color}" stroke-width="2" stroke-dasharray="6 4"/>"#,
                    x + 18.0
                ),
                2 => format!(r#"<circle cx="{}" cy="{y}" r="3.5" fill="{color}"/>"#, x + 9.0),
                _ => format!(
                    r#"<rect x="{x}" y="{}" width="18" height="10" fill="{color}" fill-opacity="0.25"/>"#,
                    y - 5.0
                ),
            };
            let _ = write!(
                s,
                r#"{mark}<text x="{}" y="{}">{}</text>"#,
                x + 24.0,
                y + 4.0,
                esc(name)
            );
        }
    }
}

/// The plotted ranges and the map from data to page coordinates.
struct Frame {
    log_x: bool,
    log_y: bool,
    /// x range on the axis (log10 where logarithmic).
    x: (f64, f64),
    /// y range on the axis (log10 where logarithmic).
    y: (f64, f64),
}

impl Frame {
    fn tx(&self, x: f64) -> f64 {
        if self.log_x {
            x.log10()
        } else {
            x
        }
    }

    fn ty(&self, y: f64) -> f64 {
        if self.log_y {
            y.log10()
        } else {
            y
        }
    }

    fn px(&self, x: f64) -> f64 {
        L + (self.tx(x) - self.x.0) / (self.x.1 - self.x.0) * (W - L - R)
    }

    fn py(&self, y: f64) -> f64 {
        H - B - (self.ty(y) - self.y.0) / (self.y.1 - self.y.0) * (H - T - B)
    }

    /// Whether a point can be drawn: finite, and positive on a log axis.
    fn ok(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) && (!self.log_y || y > 0.0)
    }

    /// One series' marks.
    fn draw(&self, series: &Series, s: &mut String) {
        let (px, py, ok) = (|x| self.px(x), |y| self.py(y), |x, y| self.ok(x, y));
        match series {
            Series::Band {
                color, x, low, high, ..
            } => {
                let mut d = String::new();
                for (i, (&xi, &yi)) in x.iter().zip(high).enumerate().filter(|(_, (a, b))| ok(**a, **b)) {
                    let _ = write!(d, "{}{:.1},{:.1} ", if i == 0 { "M" } else { "L" }, px(xi), py(yi));
                }
                for (&xi, &yi) in x.iter().zip(low).rev().filter(|(a, b)| ok(**a, **b)) {
                    let _ = write!(d, "L{:.1},{:.1} ", px(xi), py(yi));
                }
                let _ = write!(
                    s,
                    r#"<path d="{d}Z" fill="{color}" fill-opacity="0.25" stroke="none"/>"#
                );
            }
            Series::Line {
                color, points, dashed, ..
            } => {
                let p: Vec<String> = points
                    .iter()
                    .filter(|(x, y)| ok(*x, *y))
                    .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
                    .collect();
                let dash = if *dashed { r#" stroke-dasharray="6 4""# } else { "" };
                let _ = write!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{color}" stroke-width="2"{dash}/>"#,
                    p.join(" ")
                );
            }
            Series::Points {
                color, points, errors, ..
            } => {
                for (i, &(x, y)) in points.iter().enumerate().filter(|(_, (x, y))| ok(*x, *y)) {
                    if let Some((lo, hi)) = errors
                        .as_ref()
                        .and_then(|e| e.get(i))
                        .copied()
                        .filter(|(lo, hi)| ok(x, *lo) && ok(x, *hi))
                    {
                        let _ = write!(
                            s,
                            r#"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="{color}"/>"#,
                            px(x),
                            py(lo),
                            py(hi)
                        );
                    }
                    let _ = write!(
                        s,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="3.5" fill="{color}"/>"#,
                        px(x),
                        py(y)
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_gives_one_unit_the_same_length_on_both_axes() {
        for (x, y) in [((0.0, 20.0), (-60.0, 5.0)), ((0.0, 80.0), (-10.0, 0.0))] {
            let ((x0, x1), (y0, y1)) = equal_aspect(x, y);
            let (per_x, per_y) = ((x1 - x0) / (W - L - R), (y1 - y0) / (H - T - B));
            assert!((per_x / per_y - 1.0).abs() < 1e-12, "{x:?} {y:?}");
            // Only widened: the data still fit, and x still starts where it did.
            assert!(x0 == x.0 && x1 >= x.1 - 1e-12 && y0 <= y.0 && y1 >= y.1);
        }
    }

    #[test]
    fn renders_axes_legend_and_data() {
        let c = Chart {
            title: "t".into(),
            x_label: "v0 (km/s)".into(),
            y_label: "Lf (mm)".into(),
            log_x: false,
            log_y: false,
            equal_aspect: false,
            series: vec![
                Series::Line {
                    name: "model".into(),
                    color: "#1f77b4",
                    points: vec![(0.5, 7.0), (2.5, 70.0)],
                    dashed: false,
                },
                Series::Points {
                    name: "SPH".into(),
                    color: "#d62728",
                    points: vec![(1.0, 20.0)],
                    errors: Some(vec![(19.5, 20.5)]),
                },
            ],
        };
        let s = c.render();
        assert!(s.starts_with("<svg") && s.ends_with("</svg>"));
        assert!(s.contains("v0 (km/s)") && s.contains("Lf (mm)") && s.contains(">model<") && s.contains("<circle"));
        assert!(nice_ticks(0.0, 73.0).contains(&20.0));
    }
}
