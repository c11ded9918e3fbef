//! SVG plots of the come-to-me experiment, on the chart frame of
//! `ambit_learn::svg_chart` (deterministic text a test can check):
//!
//! - [`learning_curves_svg`]: success rate over a 20-episode window vs episode, per
//!   seed (thin) and the median over seeds (thick), both conditions, criterion line.
//! - [`paths_svg`]: top-down view (map frame, equal axes) of robot and human paths.

use std::fmt::Write as _;

use ambit_learn::curve::moving_mean;
use ambit_learn::svg_chart::{SvgChart, polyline_points as points, xml_escape};

use super::experiment_summary::{EpisodePath, RunResult};

/// Window of the success rate, episodes (the criterion's window).
pub const WINDOW: usize = 20;
/// The criterion's success rate.
pub const CRITERION: f64 = 0.9;

/// Colour of each condition: context blue, no-context orange.
pub fn colour(condition: &str) -> &'static str {
    if condition == "context" {
        "#1f5fbf"
    } else {
        "#d9730d"
    }
}

/// Success rate over the last [`WINDOW`] episodes after each episode of a run (fewer at
/// the start).
pub fn window_success(run: &RunResult) -> Vec<f64> {
    let s: Vec<f64> = run
        .episode_log
        .iter()
        .map(|e| if e.success { 1.0 } else { 0.0 })
        .collect();
    moving_mean(&s, WINDOW)
}

/// Median over runs of their window success rate at each episode; a run that ended
/// earlier (stopped after the criterion) keeps its last value.
pub fn median_curve(curves: &[Vec<f64>]) -> Vec<f64> {
    let len = curves.iter().map(Vec::len).max().unwrap_or(0);
    (0..len)
        .filter_map(|k| {
            let at: Vec<f64> = curves
                .iter()
                .filter_map(|c| c.get(k).or(c.last()).copied())
                .collect();
            super::experiment_summary::median(&at)
        })
        .collect()
}

/// One seed's window success rates per episode.
type SeedCurve = (u64, Vec<f64>);

/// The canvas and plot area of both plots.
const CHART: SvgChart = SvgChart {
    width: 720.0,
    height: 400.0,
    area: (60.0, 34.0, 450.0, 310.0),
};
/// Plot area: left, top, width, height (px).
const AREA: (f64, f64, f64, f64) = CHART.area;

fn header(s: &mut String, title: &str) {
    CHART.begin(s, title, AREA.0 + AREA.2 / 2.0, 20.0);
}

fn legend(s: &mut String, row: usize, colour: &str, dash: &str, label: &str) {
    let x = AREA.0 + AREA.2 + 14.0;
    let y = AREA.1 + 10.0 + 18.0 * row as f64;
    let _ = writeln!(
        s,
        r#"<line x1="{x}" y1="{y}" x2="{}" y2="{y}" stroke="{colour}" stroke-width="2"{dash}/>"#,
        x + 22.0
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}">{}</text>"#,
        x + 28.0,
        y + 4.0,
        xml_escape(label)
    );
}

/// The learning curves of both conditions: `runs` is `(condition, runs)` per condition.
/// Each run's curve is a `<polyline class="seed" data-condition=.. data-seed=..>`, each
/// condition's median a `<polyline class="median" data-condition=..>`.
pub fn learning_curves_svg(runs: &[(&str, &[RunResult])], title: &str) -> String {
    let curves: Vec<(&str, Vec<SeedCurve>)> = runs
        .iter()
        .map(|(c, rs)| (*c, rs.iter().map(|r| (r.seed, window_success(r))).collect()))
        .collect();
    let longest = curves
        .iter()
        .flat_map(|(_, cs)| cs.iter().map(|(_, v)| v.len()))
        .max()
        .unwrap_or(0)
        .max(2);
    let (l, t, w, h) = AREA;
    let n = (longest - 1) as f64;
    let px = |k: usize| CHART.episode_x(k, n);
    let py = |v: f64| t + h * (1.0 - v);
    let mut s = String::new();
    header(&mut s, title);
    CHART.episode_ticks(&mut s, 5, n, |k| {
        let v = k as f64 / 5.0;
        (py(v), format!("{:.0}%", v * 100.0))
    });
    CHART.axis_labels(
        &mut s,
        "episode",
        32.0,
        &format!("success rate over the last {WINDOW} episodes"),
    );
    let _ = writeln!(
        s,
        r#"<line class="criterion" x1="{l}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="red" stroke-dasharray="4 3"/>"#,
        l + w,
        y = py(CRITERION)
    );
    let mut row = 0;
    for (cond, cs) in &curves {
        let c = colour(cond);
        for (seed, v) in cs {
            let _ = writeln!(
                s,
                r#"<polyline class="seed" data-condition="{cond}" data-seed="{seed}" fill="none" stroke="{c}" stroke-opacity="0.25" points="{}"/>"#,
                points(v.iter().enumerate().map(|(k, v)| (px(k), py(*v))))
            );
        }
        let med = median_curve(&cs.iter().map(|(_, v)| v.clone()).collect::<Vec<_>>());
        let _ = writeln!(
            s,
            r#"<polyline class="median" data-condition="{cond}" fill="none" stroke="{c}" stroke-width="2.5" points="{}"/>"#,
            points(med.iter().enumerate().map(|(k, v)| (px(k), py(*v))))
        );
        legend(
            &mut s,
            row,
            c,
            "",
            &format!("{cond} (median of {})", cs.len()),
        );
        row += 1;
    }
    legend(
        &mut s,
        row,
        "red",
        r#" stroke-dasharray="4 3""#,
        &format!("criterion {:.0}%", CRITERION * 100.0),
    );
    s.push_str("</svg>\n");
    s
}

/// Episode colours of the path plot, cycled.
const PALETTE: [&str; 6] = [
    "#1f5fbf", "#d9730d", "#2a9d3a", "#b02a8a", "#6a4fb0", "#7a7a7a",
];

/// A top-down view of `paths` (map frame, m, equal axes): the robot's path solid, the
/// human's dashed, in one colour per episode; a circle at each start, a cross at the
/// robot's end; grey dots where the robot's belief had lost the human. Each robot path
/// is a `<polyline class="robot" data-episode=..>`, each human path `class="human"`.
pub fn paths_svg(paths: &[EpisodePath], title: &str) -> String {
    let all = paths
        .iter()
        .flat_map(|p| p.samples.iter().flat_map(|s| [s.robot, s.human]));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for [x, y] in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    // Equal scales with a 0.3 m margin, centred in the plot area.
    let (l, t, w, h) = AREA;
    let span = ((x1 - x0).max(y1 - y0) + 0.6).max(1.0);
    let scale = w.min(h) / span;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let px = |x: f64| l + w / 2.0 + (x - cx) * scale;
    let py = |y: f64| t + h / 2.0 - (y - cy) * scale;
    let mut s = String::new();
    header(&mut s, title);
    // A 1 m grid, labelled.
    let (gx0, gx1) = (
        (cx - w / 2.0 / scale).ceil(),
        (cx + w / 2.0 / scale).floor(),
    );
    let (gy0, gy1) = (
        (cy - h / 2.0 / scale).ceil(),
        (cy + h / 2.0 / scale).floor(),
    );
    let mut g = gx0;
    while g <= gx1 {
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{t}" x2="{x:.1}" y2="{}" stroke="#e4e4e4"/><text x="{x:.1}" y="{}" text-anchor="middle">{g:.0}</text>"##,
            t + h,
            t + h + 14.0,
            x = px(g)
        );
        g += 1.0;
    }
    let mut g = gy0;
    while g <= gy1 {
        let _ = writeln!(
            s,
            r##"<line x1="{l}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#e4e4e4"/><text x="{}" y="{:.1}" text-anchor="end">{g:.0}</text>"##,
            l + w,
            l - 4.0,
            py(g) + 4.0,
            y = py(g)
        );
        g += 1.0;
    }
    CHART.axis_labels(&mut s, "x (m, map)", 32.0, "y (m, map)");
    for (k, p) in paths.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let e = p.episode;
        let _ = writeln!(
            s,
            r#"<polyline class="human" data-episode="{e}" fill="none" stroke="{c}" stroke-dasharray="5 3" points="{}"/>"#,
            points(p.samples.iter().map(|q| (px(q.human[0]), py(q.human[1]))))
        );
        let _ = writeln!(
            s,
            r#"<polyline class="robot" data-episode="{e}" fill="none" stroke="{c}" stroke-width="2" points="{}"/>"#,
            points(p.samples.iter().map(|q| (px(q.robot[0]), py(q.robot[1]))))
        );
        for q in p.samples.iter().filter(|q| q.lost).step_by(5) {
            let _ = writeln!(
                s,
                r##"<circle class="lost" cx="{:.1}" cy="{:.1}" r="1.5" fill="#999999"/>"##,
                px(q.robot[0]),
                py(q.robot[1])
            );
        }
        if let (Some(a), Some(b)) = (p.samples.first(), p.samples.last()) {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="4" fill="none" stroke="{c}"/><rect x="{:.1}" y="{:.1}" width="7" height="7" fill="{c}"/>"#,
                px(a.robot[0]),
                py(a.robot[1]),
                px(a.human[0]) - 3.5,
                py(a.human[1]) - 3.5
            );
            let (ex, ey) = (px(b.robot[0]), py(b.robot[1]));
            let _ = writeln!(
                s,
                r#"<path d="M{:.1},{:.1}L{:.1},{:.1}M{:.1},{:.1}L{:.1},{:.1}" stroke="{c}" stroke-width="2"/>"#,
                ex - 4.0,
                ey - 4.0,
                ex + 4.0,
                ey + 4.0,
                ex - 4.0,
                ey + 4.0,
                ex + 4.0,
                ey - 4.0
            );
        }
        legend(&mut s, k, c, "", &format!("episode {}", e + 1));
    }
    let row = paths.len();
    legend(&mut s, row, "black", "", "robot (o start, x end)");
    legend(
        &mut s,
        row + 1,
        "black",
        r#" stroke-dasharray="5 3""#,
        "human (square: start)",
    );
    s.push_str("</svg>\n");
    s
}
