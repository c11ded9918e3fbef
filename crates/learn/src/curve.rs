//! Learning curves: a per-episode CSV (`episode,return,length,epsilon,mean_abs_delta`)
//! and an SVG plot of the returns with their moving mean.
//!
//! The SVG is drawn on [`crate::svg_chart::SvgChart`]'s frame.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::svg_chart::{SvgChart, polyline_points};
use super::trainer::EpisodeStats;

/// A curve could not be written.
#[derive(Debug, Error)]
#[error("{path}: {source}")]
pub struct CurveError {
    /// The file.
    pub path: PathBuf,
    /// The cause.
    pub source: std::io::Error,
}

/// The CSV text of a learning curve.
pub fn curve_csv(stats: &[EpisodeStats]) -> String {
    let mut s = String::from("episode,return,length,epsilon,mean_abs_delta\n");
    for e in stats {
        // `{}` prints the shortest text that parses back to the same f64.
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            e.episode, e.ret, e.length, e.epsilon, e.mean_abs_delta
        );
    }
    s
}

/// Moving mean over the last `window` values (fewer at the start).
pub fn moving_mean(values: &[f64], window: usize) -> Vec<f64> {
    let w = window.max(1);
    let mut out = Vec::with_capacity(values.len());
    let mut sum = 0.0;
    for (k, v) in values.iter().enumerate() {
        sum += v;
        if k >= w {
            sum -= values[k - w];
        }
        out.push(sum / (k + 1).min(w) as f64);
    }
    out
}

/// The learning curve's canvas and plot area.
const CHART: SvgChart = SvgChart {
    width: 640.0,
    height: 380.0,
    area: (60.0, 30.0, 560.0, 300.0),
};

/// The SVG text: returns (grey), their `window`-episode mean (blue) and, if given, a
/// dashed `threshold` line (red).
pub fn curve_svg(
    stats: &[EpisodeStats],
    title: &str,
    window: usize,
    threshold: Option<f64>,
) -> String {
    let rets: Vec<f64> = stats.iter().map(|e| e.ret).collect();
    let mean = moving_mean(&rets, window);
    let (l, t, w, h) = CHART.area;
    let mut lo = rets
        .iter()
        .copied()
        .chain(threshold)
        .fold(f64::INFINITY, f64::min);
    let mut hi = rets
        .iter()
        .copied()
        .chain(threshold)
        .fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        (lo, hi) = (lo - 1.0, hi + 1.0);
    }
    let n = rets.len().max(2) as f64 - 1.0;
    let py = |v: f64| t + h * (hi - v) / (hi - lo);
    let line = |vals: &[f64]| {
        polyline_points(
            vals.iter()
                .enumerate()
                .map(|(k, v)| (CHART.episode_x(k, n), py(*v))),
        )
    };
    let mut s = String::new();
    CHART.begin(&mut s, title, CHART.width / 2.0, 18.0);
    CHART.episode_ticks(&mut s, 4, n, |k| {
        let v = lo + (hi - lo) * k as f64 / 4.0;
        (py(v), format!("{v:.0}"))
    });
    CHART.axis_labels(&mut s, "episode", 30.0, "return");
    if let Some(th) = threshold {
        let _ = writeln!(
            s,
            r#"<line x1="{l}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="red" stroke-dasharray="4 3"/>"#,
            l + w,
            y = py(th)
        );
    }
    let _ = writeln!(
        s,
        r##"<polyline id="return" fill="none" stroke="#aaaaaa" points="{}"/>"##,
        line(&rets)
    );
    let _ = writeln!(
        s,
        r##"<polyline id="mean" fill="none" stroke="#1f5fbf" stroke-width="2" points="{}"/>"##,
        line(&mean)
    );
    let _ = writeln!(
        s,
        r##"<text x="{}" y="{}" fill="#1f5fbf">mean of last {window}</text>"##,
        l + 8.0,
        t + 14.0
    );
    s.push_str("</svg>\n");
    s
}

/// Write `<dir>/<stem>.csv` and `<dir>/<stem>.svg` (creating `dir`); returns both paths.
pub fn write_curve(
    dir: &Path,
    stem: &str,
    stats: &[EpisodeStats],
    title: &str,
    window: usize,
    threshold: Option<f64>,
) -> Result<(PathBuf, PathBuf), CurveError> {
    let err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| CurveError { path, source }
    };
    std::fs::create_dir_all(dir).map_err(err(dir))?;
    let csv = dir.join(format!("{stem}.csv"));
    let svg = dir.join(format!("{stem}.svg"));
    std::fs::write(&csv, curve_csv(stats)).map_err(err(&csv))?;
    std::fs::write(&svg, curve_svg(stats, title, window, threshold)).map_err(err(&svg))?;
    Ok((csv, svg))
}
