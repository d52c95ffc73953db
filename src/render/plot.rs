//! The irregularity plot of the paper's figure 8: each hole's score, grouped by
//! class, with the class threshold as a dashed line; the y axis names the
//! [`Score`] plotted (the model's artifact probability or the paper's
//! irregularity). Hand-written SVG 1.1 text, no dependency.
//!
//! Holes are grouped artifact, opening, unclassified (in that order, each in the
//! order given); the x axis is the hole's position, the y axis its score. Marks
//! differ in shape as well as colour (artifact: circle, opening: square,
//! unclassified: diamond), so the plot also reads in grey. Each mark is an element
//! of class `mark` with a `<title>` (its label and value) that viewers show on
//! hover. Points whose value is not finite are left out and counted under the
//! plot.

use std::fmt::Write;

use crate::calibrate::LabeledScore;
use crate::outcome::Class;

use super::{BLACK, class_colour, hex};

/// What the plotted values are: it names the plot's axis (and, through
/// [`Score::name`], the callers' titles).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Score {
    /// The `model` profile's score: the model's artifact probability.
    Probability,
    /// The `paper` profile's score: the irregularity `I` of the paper's eq. 13.
    Irregularity,
}

impl Score {
    /// The score of the first report that names its profile
    /// (`params.classify.profile`), [`Score::Probability`] (the default profile)
    /// when none does.
    ///
    /// ```
    /// use lacuna::render::plot::Score;
    /// let paper = serde_json::json!({"params": {"classify": {"profile": "paper"}}});
    /// assert_eq!(Score::of_reports(&[paper]), Score::Irregularity);
    /// assert_eq!(Score::of_reports(&[]), Score::Probability);
    /// ```
    pub fn of_reports(reports: &[serde_json::Value]) -> Score {
        let profile = reports
            .iter()
            .find_map(|r| r.pointer("/params/classify/profile")?.as_str());
        match profile {
            Some("paper") => Score::Irregularity,
            _ => Score::Probability,
        }
    }

    /// What the values are, for a title: `Model artifact probability`, `Paper
    /// irregularity`.
    pub fn name(self) -> &'static str {
        match self {
            Score::Probability => "Model artifact probability",
            Score::Irregularity => "Paper irregularity",
        }
    }

    /// The y axis' label.
    pub fn axis(self) -> &'static str {
        match self {
            Score::Probability => "artifact probability (model)",
            Score::Irregularity => "irregularity I (paper, eq. 13)",
        }
    }
}

/// One hole of the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotPoint {
    /// The hole's score or irregularity.
    pub value: f64,
    /// The class it is plotted under (for labelled holes: the true class).
    pub class: Class,
    /// Shown on hover, e.g. `input view hole`; none: the class and value only.
    pub label: Option<String>,
}

/// Plot points of labelled scores (as `calibrate` joins them): each under its
/// true class, unlabelled on hover.
pub fn labelled_points(samples: &[LabeledScore]) -> Vec<PlotPoint> {
    samples
        .iter()
        .map(|s| PlotPoint {
            value: s.score,
            class: if s.artifact {
                Class::Artifact
            } else {
                Class::Opening
            },
            label: None,
        })
        .collect()
}

const WIDTH: f64 = 760.0;
const HEIGHT: f64 = 480.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 30.0;
const TOP: f64 = 80.0;
const BOTTOM: f64 = 70.0;
const CLASSES: [Class; 3] = [Class::Artifact, Class::Opening, Class::Unclassified];

/// Escapes text for XML content and attributes.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A short decimal form of `v` (at most 4 decimals, trailing zeros dropped).
fn num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// A round step near `span / 5`: 1, 2 or 5 times a power of ten.
fn tick_step(span: f64) -> f64 {
    let raw = span / 5.0;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let k = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    k * p
}

/// The SVG shape of a mark of `class` centred at `(x, y)`; `role` is its first
/// SVG class: `mark` for a hole, `key` in the legend.
fn mark(role: &str, class: Class, x: f64, y: f64, extra: &str) -> String {
    let fill = hex(class_colour(class));
    let style = format!(
        "fill=\"{fill}\" stroke=\"{}\" stroke-width=\"0.8\"",
        hex(BLACK)
    );
    let name = class.name();
    match class {
        Class::Artifact => format!(
            "<circle class=\"{role} {name}\" cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"5.5\" {style}>{extra}</circle>"
        ),
        Class::Opening => format!(
            "<rect class=\"{role} {name}\" x=\"{:.1}\" y=\"{:.1}\" width=\"10\" height=\"10\" {style}>{extra}</rect>",
            x - 5.0,
            y - 5.0
        ),
        Class::Unclassified => format!(
            "<polygon class=\"{role} {name}\" points=\"{:.1},{y:.1} {x:.1},{:.1} {:.1},{y:.1} {x:.1},{:.1}\" {style}>{extra}</polygon>",
            x - 6.5,
            y - 6.5,
            x + 6.5,
            y + 6.5
        ),
    }
}

/// The plot as an SVG document: `points` by class against the `threshold`
/// (not drawn when not finite), with `title` on top and the y axis named after
/// `score`.
///
/// ```
/// use lacuna::classify::Class;
/// use lacuna::render::plot::{irregularity_svg, PlotPoint, Score};
/// let pts = [
///     PlotPoint { value: 4.2, class: Class::Artifact, label: None },
///     PlotPoint { value: 1.3, class: Class::Opening, label: Some("hole 1".into()) },
/// ];
/// let svg = irregularity_svg(&pts, 3.1, Score::Irregularity, "Irregularity of 2 holes");
/// assert!(svg.starts_with("<?xml"));
/// assert!(svg.contains("irregularity I (paper, eq. 13)"));
/// assert_eq!(svg.matches("class=\"mark ").count(), 2);
/// ```
pub fn irregularity_svg(points: &[PlotPoint], threshold: f64, score: Score, title: &str) -> String {
    let shown: Vec<&PlotPoint> = CLASSES
        .iter()
        .flat_map(|&c| {
            points
                .iter()
                .filter(move |p| p.class == c && p.value.is_finite())
        })
        .collect();
    let left_out = points.len() - shown.len();
    let mut lo = shown.iter().map(|p| p.value).fold(0.0f64, f64::min);
    let mut hi = shown.iter().map(|p| p.value).fold(0.0f64, f64::max);
    if threshold.is_finite() {
        lo = lo.min(threshold);
        hi = hi.max(threshold);
    }
    if hi - lo <= 0.0 || !(hi - lo).is_finite() {
        hi = lo + 1.0;
    }
    let step = tick_step(hi - lo);
    let (y0, y1) = ((lo / step).floor() * step, (hi / step).ceil() * step);
    let (pw, ph) = (WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM);
    let ys = |v: f64| TOP + ph - (v - y0) / (y1 - y0) * ph;
    let n = shown.len().max(1) as f64;
    let xs = |i: usize| LEFT + (i as f64 + 0.5) * pw / n;

    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{WIDTH}\" height=\"{HEIGHT}\" viewBox=\"0 0 {WIDTH} {HEIGHT}\" font-family=\"DejaVu Sans, Arial, sans-serif\">"
    );
    let _ = writeln!(
        s,
        "<rect width=\"{WIDTH}\" height=\"{HEIGHT}\" fill=\"#FFFFFF\"/>"
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"30\" font-size=\"18\" text-anchor=\"middle\">{}</text>",
        WIDTH / 2.0,
        esc(title)
    );
    // Legend row.
    let mut lx = LEFT;
    for c in CLASSES {
        let count = shown.iter().filter(|p| p.class == c).count();
        if count == 0 && c == Class::Unclassified {
            continue;
        }
        let _ = writeln!(s, "{}", mark("key", c, lx + 6.0, 55.0, ""));
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"60\" font-size=\"14\">{} ({count})</text>",
            lx + 18.0,
            c.name()
        );
        lx += 150.0;
    }
    if threshold.is_finite() {
        let _ = writeln!(
            s,
            "<line x1=\"{lx:.1}\" y1=\"55\" x2=\"{:.1}\" y2=\"55\" stroke=\"#000000\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>",
            lx + 30.0
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"60\" font-size=\"14\">threshold {}</text>",
            lx + 38.0,
            num(threshold)
        );
    }
    // Axes, grid and ticks.
    let _ = writeln!(
        s,
        "<rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#000000\"/>"
    );
    let ticks = ((y1 - y0) / step).round() as usize;
    for k in 0..=ticks.min(50) {
        let v = y0 + k as f64 * step;
        let y = ys(v);
        let _ = writeln!(
            s,
            "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#DDDDDD\"/>",
            LEFT + pw
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"13\" text-anchor=\"end\">{}</text>",
            LEFT - 8.0,
            y + 4.0,
            num(v)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"20\" y=\"{:.1}\" font-size=\"14\" text-anchor=\"middle\" transform=\"rotate(-90 20 {:.1})\">{}</text>",
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        score.axis()
    );
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"14\" text-anchor=\"middle\">holes, grouped by class</text>",
        LEFT + pw / 2.0,
        HEIGHT - BOTTOM + 28.0
    );
    // Group names and separators.
    let mut start = 0;
    for c in CLASSES {
        let count = shown.iter().filter(|p| p.class == c).count();
        if count == 0 {
            continue;
        }
        if start > 0 {
            let x = LEFT + start as f64 * pw / n;
            let _ = writeln!(
                s,
                "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#999999\" stroke-dasharray=\"2 3\"/>",
                TOP + ph
            );
        }
        let mid = LEFT + (start as f64 + count as f64 / 2.0) * pw / n;
        let _ = writeln!(
            s,
            "<text x=\"{mid:.1}\" y=\"{:.1}\" font-size=\"13\" text-anchor=\"middle\" fill=\"#444444\">{}</text>",
            HEIGHT - BOTTOM + 12.0 + 0.0,
            c.name()
        );
        start += count;
    }
    if threshold.is_finite() {
        let y = ys(threshold);
        let _ = writeln!(
            s,
            "<line class=\"threshold\" x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#000000\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>",
            LEFT + pw
        );
    }
    for (i, p) in shown.iter().enumerate() {
        let tip = match &p.label {
            Some(l) => format!("{}: {} {}", esc(l), p.class.name(), num(p.value)),
            None => format!("{} {}", p.class.name(), num(p.value)),
        };
        let _ = writeln!(
            s,
            "{}",
            mark(
                "mark",
                p.class,
                xs(i),
                ys(p.value),
                &format!("<title>{tip}</title>")
            )
        );
    }
    if left_out > 0 {
        let _ = writeln!(
            s,
            "<text x=\"{LEFT}\" y=\"{:.1}\" font-size=\"12\" fill=\"#444444\">{left_out} without a finite score left out</text>",
            HEIGHT - 12.0
        );
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_and_skips_non_finite() {
        let pts = [
            PlotPoint {
                value: f64::NAN,
                class: Class::Artifact,
                label: None,
            },
            PlotPoint {
                value: 2.0,
                class: Class::Opening,
                label: Some("a<b & \"c\"".into()),
            },
        ];
        let svg = irregularity_svg(&pts, f64::INFINITY, Score::Probability, "x & y");
        assert!(svg.contains("x &amp; y"));
        assert!(svg.contains("a&lt;b &amp; &quot;c&quot;"));
        assert_eq!(svg.matches("<title>").count(), 1);
        assert!(svg.contains("1 without a finite score"));
        assert!(!svg.contains("class=\"threshold\""));
        let empty = irregularity_svg(&[], 3.1, Score::Irregularity, "");
        assert!(empty.ends_with("</svg>\n"));
    }

    #[test]
    fn round_ticks() {
        assert_eq!(tick_step(10.0), 2.0);
        assert_eq!(tick_step(3.0), 1.0);
        assert!((tick_step(0.07) - 0.02).abs() < 1e-12);
        assert_eq!(num(3.1), "3.1");
        assert_eq!(num(2.0), "2");
        assert_eq!(num(-0.00001), "0");
    }
}
