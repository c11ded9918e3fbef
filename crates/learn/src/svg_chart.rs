//! The frame of a hand-written SVG chart of something per episode: canvas, title, plot
//! area, ticks and axis labels, polyline points. Shared by the learning curve here and
//! the experiment's plots in the CLI, so that both draw axes one way.
//!
//! Hand-written because each chart is under 100 lines of deterministic text a test can
//! check, which spares the workspace a plotting dependency tree.

use std::fmt::Write as _;

/// A chart's canvas and plot area, SVG pixels.
#[derive(Debug, Clone, Copy)]
pub struct SvgChart {
    /// Canvas width, px.
    pub width: f64,
    /// Canvas height, px.
    pub height: f64,
    /// Plot area: left, top, width, height, px.
    pub area: (f64, f64, f64, f64),
}

impl SvgChart {
    /// Opens the SVG: canvas, white background, `title` centred at `title_x` (px) on
    /// baseline `title_y` (px), and the plot area's frame.
    pub fn begin(&self, s: &mut String, title: &str, title_x: f64, title_y: f64) {
        let (cw, ch) = (self.width, self.height);
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{cw}" height="{ch}" viewBox="0 0 {cw} {ch}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="{cw}" height="{ch}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{title_x}" y="{title_y}" text-anchor="middle" font-size="13">{}</text>"#,
            xml_escape(title)
        );
        let (l, t, w, h) = self.area;
        let _ = writeln!(
            s,
            r#"<rect x="{l}" y="{t}" width="{w}" height="{h}" fill="none" stroke="black"/>"#
        );
    }

    /// x of episode index `k` (0-based) when the x axis spans `last` episodes after the
    /// first, px.
    pub fn episode_x(&self, k: usize, last: f64) -> f64 {
        let (l, _, w, _) = self.area;
        l + w * k as f64 / last
    }

    /// `ticks + 1` ticks on both axes: tick `k` of the y axis at the pixel and with the
    /// label `y_tick(k)` gives, tick `k` of the x axis at the episode `k / ticks` of the
    /// way along `last` (labelled 1-based).
    pub fn episode_ticks(
        &self,
        s: &mut String,
        ticks: usize,
        last: f64,
        y_tick: impl Fn(usize) -> (f64, String),
    ) {
        let (l, t, _, h) = self.area;
        for k in 0..=ticks {
            let (y, label) = y_tick(k);
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{:.1}" text-anchor="end">{label}</text>"#,
                l - 4.0,
                y + 4.0
            );
            let e = (last * k as f64 / ticks as f64).round() as usize;
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{}" text-anchor="middle">{}</text>"#,
                self.episode_x(e, last),
                t + h + 14.0,
                e + 1
            );
        }
    }

    /// The axis titles: `x_label` centred `x_dy` px under the plot area, `y_label`
    /// rotated along the left edge.
    pub fn axis_labels(&self, s: &mut String, x_label: &str, x_dy: f64, y_label: &str) {
        let (l, t, w, h) = self.area;
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            l + w / 2.0,
            t + h + x_dy,
            xml_escape(x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="14" y="{0}" text-anchor="middle" transform="rotate(-90 14 {0})">{1}</text>"#,
            t + h / 2.0,
            xml_escape(y_label)
        );
    }
}

/// The `points` attribute of a polyline: `x,y` pairs at 0.1 px, space-separated.
pub fn polyline_points(xy: impl Iterator<Item = (f64, f64)>) -> String {
    let mut s = String::new();
    for (k, (x, y)) in xy.enumerate() {
        let _ = write!(s, "{}{x:.1},{y:.1}", if k == 0 { "" } else { " " });
    }
    s
}

/// `s` with `&`, `<` and `>` escaped for SVG text.
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_escapes() {
        assert_eq!(
            polyline_points([(1.0, 2.04), (3.06, 4.0)].into_iter()),
            "1.0,2.0 3.1,4.0"
        );
        assert_eq!(xml_escape("a<b&c>"), "a&lt;b&amp;c&gt;");
    }

    #[test]
    fn ticks_span_first_to_last_episode() {
        let c = SvgChart {
            width: 100.0,
            height: 100.0,
            area: (10.0, 10.0, 80.0, 80.0),
        };
        let mut s = String::new();
        c.episode_ticks(&mut s, 2, 9.0, |k| (90.0 - 40.0 * k as f64, k.to_string()));
        // x ticks at episodes 1, 6 (index 4.5 rounds to 5) and 10
        assert!(s.contains(r#"<text x="10.0" y="104" text-anchor="middle">1</text>"#));
        assert!(s.contains(">6</text>"));
        assert!(s.contains(r#"<text x="90.0" y="104" text-anchor="middle">10</text>"#));
    }
}
