//! Learning curves: a per-episode CSV (`episode,return,length,epsilon,mean_abs_delta`)
//! and an SVG plot of the returns with their moving mean.
//!
//! The SVG is written by hand (one polyline per series, axes, ticks, labels): that is
//! under 100 lines, deterministic text a test can check, and spares the workspace the
//! plotters dependency tree for one chart.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use thiserror::Error;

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

/// Plot area in SVG pixels: left, top, width, height.
const PLOT: (f64, f64, f64, f64) = (60.0, 30.0, 560.0, 300.0);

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
    let (l, t, w, h) = PLOT;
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
    let px = |k: usize| l + w * k as f64 / n;
    let py = |v: f64| t + h * (hi - v) / (hi - lo);
    let line = |vals: &[f64]| -> String {
        let mut s = String::new();
        for (k, v) in vals.iter().enumerate() {
            let _ = write!(
                s,
                "{}{:.1},{:.1}",
                if k == 0 { "" } else { " " },
                px(k),
                py(*v)
            );
        }
        s
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="640" height="380" viewBox="0 0 640 380" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="640" height="380" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="320" y="18" text-anchor="middle" font-size="13">{}</text>"#,
        xml_escape(title)
    );
    let _ = writeln!(
        s,
        r#"<rect x="{l}" y="{t}" width="{w}" height="{h}" fill="none" stroke="black"/>"#
    );
    for k in 0..=4 {
        let v = lo + (hi - lo) * k as f64 / 4.0;
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{:.1}" text-anchor="end">{v:.0}</text>"#,
            l - 4.0,
            py(v) + 4.0
        );
        let e = (n * k as f64 / 4.0).round() as usize;
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{}</text>"#,
            px(e),
            t + h + 14.0,
            e + 1
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">episode</text>"#,
        l + w / 2.0,
        t + h + 30.0
    );
    let _ = writeln!(
        s,
        r#"<text x="14" y="{}" text-anchor="middle" transform="rotate(-90 14 {})">return</text>"#,
        t + h / 2.0,
        t + h / 2.0
    );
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

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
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
