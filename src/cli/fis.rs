//! `ambit fis`: evaluate, benchmark and convert fuzzy engines (FLL or TOML).
//!
//! - `ambit fis eval ENGINE.fll --fld DATA.fld`: FLD out (header, inputs and outputs,
//!   9 decimals, `nan` where no rule fired); `--input NAME=VALUE ... [--explain]` for one
//!   point. Rules fire on any positive degree, as in pyfuzzylite 8 (the reference for
//!   results); `--firing-threshold 1e-6` drops small degrees as fuzzylite 6 C++ does.
//! - `ambit fis bench ENGINE.fll --fld DATA.fld [--runs N] --json`: best-run ns per
//!   evaluation of Ambit and of `fuzzylite benchmark` (same file and data, same run),
//!   plus fuzzylite on the file with the integration resolution written out (fuzzylite 6
//!   integrates at 100 midpoints by default, pyfuzzylite and Ambit at 1000). Ambit fires
//!   rules as fuzzylite 6 does here (degree > 1e-6), so both sides do the same work.
//! - `ambit fis convert IN --to fll|toml`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use ambit_fuzzy::{EngineDef, FuzzyEngine, fll_export, from_toml, parse_fll, to_fll, to_toml};
use anyhow::{Context, bail};

/// `ambit fis ...`
#[derive(clap::Args)]
pub struct FisArgs {
    #[command(subcommand)]
    pub command: FisCommand,
}

/// The fis subcommands.
#[derive(clap::Subcommand)]
pub enum FisCommand {
    /// Evaluate an engine on the input columns of an FLD file, or on one point.
    Eval {
        /// Engine file (.fll, or .toml for the TOML form).
        engine: PathBuf,
        /// FLD file whose first columns (one per input) are evaluated.
        #[arg(long, conflicts_with = "input")]
        fld: Option<PathBuf>,
        /// One input value, NAME=VALUE (repeat for each input).
        #[arg(long, value_name = "NAME=VALUE")]
        input: Vec<String>,
        /// With --input: also print rule degrees and activated output terms (as # lines).
        #[arg(long, requires = "input")]
        explain: bool,
        /// Degree a rule must exceed to fire (pyfuzzylite 8: 0, the default; fuzzylite 6 C++: 1e-6).
        #[arg(long, default_value_t = ambit_fuzzy::FIRING_THRESHOLD)]
        firing_threshold: f64,
    },
    /// Time evaluation over an FLD file, side by side with `fuzzylite benchmark` if on PATH.
    Bench {
        /// Engine file (.fll).
        engine: PathBuf,
        /// FLD file with the input rows.
        #[arg(long)]
        fld: PathBuf,
        /// Passes over the data; both sides report their best pass, so more passes
        /// filter out more interference from other load.
        #[arg(long, default_value_t = 100)]
        runs: usize,
        /// Print the JSON report (the only output format).
        #[arg(long)]
        json: bool,
    },
    /// Convert an engine between FLL and TOML.
    Convert {
        /// Engine file (.fll or .toml).
        input: PathBuf,
        /// Target format.
        #[arg(long, value_parser = ["fll", "toml"])]
        to: String,
    },
}

/// Run a fis subcommand.
pub fn run(args: FisArgs) -> anyhow::Result<()> {
    match args.command {
        FisCommand::Eval {
            engine,
            fld,
            input,
            explain,
            firing_threshold,
        } => eval(&engine, fld.as_deref(), &input, explain, firing_threshold),
        FisCommand::Bench {
            engine,
            fld,
            runs,
            json,
        } => bench(&engine, &fld, runs, json),
        FisCommand::Convert { input, to } => convert(&input, &to),
    }
}

fn load_def(path: &Path) -> anyhow::Result<EngineDef> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file = path.display().to_string();
    let def = if path.extension().is_some_and(|e| e == "toml") {
        from_toml(&text)
    } else {
        parse_fll(&text)
    };
    def.map_err(|e| anyhow::anyhow!("{}", e.with_file(file)))
}

fn load_engine(path: &Path) -> anyhow::Result<FuzzyEngine> {
    let def = load_def(path)?;
    FuzzyEngine::new(def)
        .map_err(|e| anyhow::anyhow!("{}", e.with_file(path.display().to_string())))
}

/// Rows of the first `n` columns of an FLD file (header and `#` lines skipped).
fn read_fld(path: &Path, n: usize) -> anyhow::Result<Vec<f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut data = Vec::new();
    let mut header_seen = false;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if !header_seen {
            header_seen = true;
            if l.split_whitespace()
                .next()
                .is_some_and(|t| ambit_fuzzy::term::parse_number(t).is_none())
            {
                continue;
            }
        }
        let mut cols = l.split_whitespace();
        for c in 0..n {
            let Some(tok) = cols.next() else {
                bail!(
                    "{}:{}: expected {n} input columns, found {c}",
                    path.display(),
                    i + 1
                );
            };
            let v = ambit_fuzzy::term::parse_number(tok).with_context(|| {
                format!(
                    "{}:{}: expected a number in column {}, found '{tok}'",
                    path.display(),
                    i + 1,
                    c + 1
                )
            })?;
            data.push(v);
        }
    }
    Ok(data)
}

fn fmt9(v: f64, out: &mut String) {
    if v.is_nan() {
        out.push_str("nan");
    } else if v.is_infinite() {
        out.push_str(if v > 0.0 { "inf" } else { "-inf" });
    } else {
        let _ = write!(out, "{v:.9}");
    }
}

fn header(engine: &FuzzyEngine) -> String {
    let d = engine.def();
    d.inputs
        .iter()
        .map(|v| v.name.as_str())
        .chain(d.outputs.iter().map(|v| v.name.as_str()))
        .collect::<Vec<_>>()
        .join(" ")
}

fn write_row(engine: &FuzzyEngine, line: &mut String) {
    line.clear();
    for i in 0..engine.n_inputs() {
        if i > 0 {
            line.push(' ');
        }
        fmt9(engine.input(i), line);
    }
    for o in 0..engine.n_outputs() {
        if engine.n_inputs() + o > 0 {
            line.push(' ');
        }
        fmt9(engine.output(o), line);
    }
    line.push('\n');
}

fn eval(
    path: &Path,
    fld: Option<&Path>,
    inputs: &[String],
    explain: bool,
    threshold: f64,
) -> anyhow::Result<()> {
    let mut engine = load_engine(path)?;
    engine.set_firing_threshold(threshold);
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut line = String::new();
    writeln!(out, "{}", header(&engine))?;
    let n = engine.n_inputs();
    if let Some(fld) = fld {
        let data = read_fld(fld, n)?;
        if n == 0 {
            bail!("engine has no inputs");
        }
        for row in data.chunks(n) {
            engine.set_inputs(row);
            engine.process();
            write_row(&engine, &mut line);
            out.write_all(line.as_bytes())?;
        }
        return Ok(());
    }
    if inputs.is_empty() {
        bail!("give --fld DATA.fld or --input NAME=VALUE for each input");
    }
    let mut given = vec![false; n];
    for kv in inputs {
        let Some((name, value)) = kv.split_once('=') else {
            bail!("--input expects NAME=VALUE, found '{kv}'")
        };
        let i = engine.input_index(name.trim()).with_context(|| {
            let names: Vec<&str> = engine
                .def()
                .inputs
                .iter()
                .map(|v| v.name.as_str())
                .collect();
            format!(
                "no input named '{}' (inputs: {})",
                name.trim(),
                names.join(", ")
            )
        })?;
        let v = ambit_fuzzy::term::parse_number(value)
            .with_context(|| format!("--input {name}: expected a number, found '{value}'"))?;
        engine.set_input(i, v);
        given[i] = true;
    }
    if let Some(i) = given.iter().position(|g| !g) {
        bail!("missing --input {}=VALUE", engine.def().inputs[i].name);
    }
    engine.process();
    write_row(&engine, &mut line);
    out.write_all(line.as_bytes())?;
    if explain {
        out.write_all(explanation(&engine).as_bytes())?;
    }
    Ok(())
}

/// Rule degrees and activated terms as `#` lines (so the output stays FLD).
fn explanation(engine: &FuzzyEngine) -> String {
    let def = engine.def();
    let mut s = String::new();
    for (i, v) in def.inputs.iter().enumerate() {
        let mut mu = vec![0.0; v.terms.len()];
        engine.fuzzify_input(i, &mut mu);
        let parts: Vec<String> = v
            .terms
            .iter()
            .zip(&mu)
            .map(|(t, m)| format!("{m:.6}/{}", t.name))
            .collect();
        let _ = writeln!(
            s,
            "# input {} = {}: {}",
            v.name,
            engine.input(i),
            parts.join(" + ")
        );
    }
    for (b, block) in def.blocks.iter().enumerate() {
        let name = if block.name.is_empty() {
            format!("#{}", b + 1)
        } else {
            block.name.clone()
        };
        let _ = writeln!(s, "# rule block {name}");
        let mut phi = vec![0.0; block.rules.len()];
        engine.normalized_firing(b, &mut phi);
        for (r, rule) in block.rules.iter().enumerate() {
            let fired = if engine.rules_fired(b)[r] {
                "fired"
            } else {
                "     "
            };
            let _ = writeln!(
                s,
                "#   {:.6} {fired} phi={:.6}  {}",
                engine.rule_degrees(b)[r],
                phi[r],
                fll_export::rule_text(def, rule)
            );
        }
    }
    for (o, v) in def.outputs.iter().enumerate() {
        let parts: Vec<String> = v
            .terms
            .iter()
            .enumerate()
            .map(|(t, term)| format!("{:.6}/{}", engine.activation_degree(o, t), term.name))
            .collect();
        let _ = writeln!(
            s,
            "# output {} = {}: {}",
            v.name,
            engine.output(o),
            parts.join(" + ")
        );
    }
    s
}

#[derive(serde::Serialize)]
struct BenchReport {
    engine: String,
    /// Both sides report their best pass over the data (ns per evaluation).
    statistic: &'static str,
    evaluations: usize,
    runs: usize,
    ambit_ns_per_eval: f64,
    fuzzylite_ns_per_eval: Option<f64>,
    speedup: Option<f64>,
    /// fuzzylite 6 integrates at resolution 100 by default, pyfuzzylite (and Ambit) at 1000:
    /// the same file with the resolution written out, so both do the same work.
    fuzzylite_same_resolution_ns_per_eval: Option<f64>,
    speedup_same_resolution: Option<f64>,
    fuzzylite_note: Option<String>,
    /// The rule Ambit fired by here, and why.
    firing_rule: &'static str,
}

/// ns per evaluation of `fuzzylite benchmark ENGINE DATA RUNS` (mean(t) / evaluations).
fn fuzzylite_bench(engine: &Path, fld: &Path, runs: usize) -> Result<f64, String> {
    let out = std::process::Command::new("fuzzylite")
        .arg("benchmark")
        .arg(engine)
        .arg(fld)
        .arg(runs.to_string())
        .output()
        .map_err(|e| format!("fuzzylite not runnable: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "fuzzylite benchmark failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines = text.lines().filter(|l| l.contains('\t'));
    let (Some(head), Some(vals)) = (lines.next(), lines.next()) else {
        return Err(format!("unexpected fuzzylite output: {}", text.trim()));
    };
    let head: Vec<&str> = head.split('\t').collect();
    let vals: Vec<&str> = vals.split('\t').collect();
    let col = |name: &str| -> Result<f64, String> {
        let i = head
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("no '{name}' column in fuzzylite output"))?;
        vals.get(i)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("bad '{name}' value in fuzzylite output"))
    };
    // best run (columns t1..tN), as for Ambit: the least disturbed by other load
    let mut best = f64::INFINITY;
    for (h, v) in head.iter().zip(&vals) {
        let run_column =
            h.len() > 1 && h.starts_with('t') && h[1..].chars().all(|c| c.is_ascii_digit());
        if let (true, Ok(t)) = (run_column, v.parse::<f64>()) {
            best = best.min(t);
        }
    }
    if !best.is_finite() {
        best = col("mean(t)")?;
    }
    Ok(best / col("evaluations")?)
}

fn bench(path: &Path, fld: &Path, runs: usize, _json: bool) -> anyhow::Result<()> {
    if runs == 0 {
        bail!("--runs must be at least 1");
    }
    let mut engine = load_engine(path)?;
    // like for like with the fuzzylite 6 binary, which drops degrees <= 1e-6
    engine.set_firing_threshold(ambit_fuzzy::FUZZYLITE6_FIRING_THRESHOLD);
    let n = engine.n_inputs();
    if n == 0 {
        bail!("engine has no inputs");
    }
    let data = read_fld(fld, n)?;
    let rows = data.len() / n;
    // warm-up pass, then timed passes
    let mut sink = 0.0;
    for row in data.chunks(n) {
        engine.set_inputs(row);
        engine.process();
        sink += engine
            .outputs()
            .iter()
            .filter(|v| v.is_finite())
            .sum::<f64>();
    }
    let mut best = f64::INFINITY;
    for _ in 0..runs {
        let start = Instant::now();
        for row in data.chunks(n) {
            engine.set_inputs(std::hint::black_box(row));
            engine.process();
            sink += std::hint::black_box(engine.outputs()[0]);
        }
        best = best.min(start.elapsed().as_nanos() as f64);
    }
    std::hint::black_box(sink);
    let ambit = best / rows as f64;

    let mut note = None;
    let fl = match fuzzylite_bench(path, fld, runs) {
        Ok(v) => Some(v),
        Err(e) => {
            note = Some(e);
            None
        }
    };
    let mut same = None;
    if fl.is_some() {
        let text = std::fs::read_to_string(path)?;
        let mut changed = false;
        let with_res: String = text
            .lines()
            .map(|l| {
                let t = l.trim();
                if let Some(d) = t.strip_prefix("defuzzifier:") {
                    let d = d.trim();
                    let integral = [
                        "Centroid",
                        "Bisector",
                        "LargestOfMaximum",
                        "MeanOfMaximum",
                        "SmallestOfMaximum",
                    ]
                    .contains(&d);
                    if integral {
                        changed = true;
                        return format!(
                            "  defuzzifier: {d} {}\n",
                            ambit_fuzzy::defuzzifier::DEFAULT_RESOLUTION
                        );
                    }
                }
                format!("{l}\n")
            })
            .collect();
        if changed {
            let tmp =
                std::env::temp_dir().join(format!("ambit-fis-bench-{}.fll", std::process::id()));
            std::fs::write(&tmp, with_res)?;
            same = fuzzylite_bench(&tmp, fld, runs).ok();
            let _ = std::fs::remove_file(&tmp);
        } else {
            same = fl;
        }
    }
    let report = BenchReport {
        engine: path.display().to_string(),
        statistic: "best of runs",
        evaluations: rows,
        runs,
        ambit_ns_per_eval: ambit,
        fuzzylite_ns_per_eval: fl,
        speedup: fl.map(|f| f / ambit),
        fuzzylite_same_resolution_ns_per_eval: same,
        speedup_same_resolution: same.map(|f| f / ambit),
        fuzzylite_note: note,
        firing_rule: "degree > 1e-6 (fuzzylite 6), as the fuzzylite binary timed beside it; \
                      `ambit fis eval` fires on degree > 0 (pyfuzzylite 8)",
    };
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

fn convert(path: &Path, to: &str) -> anyhow::Result<()> {
    let def = load_def(path)?;
    // Build once so that an engine that cannot run is reported now, not after conversion.
    FuzzyEngine::new(def.clone())
        .map_err(|e| anyhow::anyhow!("{}", e.with_file(path.display().to_string())))?;
    let text = match to {
        "fll" => to_fll(&def),
        "toml" => to_toml(&def),
        other => bail!("unknown format '{other}'; expected fll or toml"),
    }
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    print!("{text}");
    Ok(())
}
