//! `flexarm sweep SWEEP.toml --out DIR`: every combination of the varied keys, on all cores,
//! streamed to `DIR/sweep.csv`, with a plot of the chosen metric.

use crate::io;
use anyhow::{bail, Context};
use flexarm::sweep::{PlotData, Sweep, SweepRow, SweepSpec, RESULT_COLUMNS};
use flexarm_plot::{Heatmap, LinePlot, Scale, Series};
use rayon::prelude::*;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Arguments of `flexarm sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The sweep file (TOML): `base`, `combine`, `[vary]`, optional `[plot]`.
    pub sweep: PathBuf,
    /// The output directory (created if needed).
    #[arg(long)]
    pub out: PathBuf,
    /// Combinations per streamed chunk (rows are written in order, a chunk at a time).
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub chunk: u32,
}

/// Runs the sweep.
///
/// # Errors
/// Unreadable files, an invalid sweep file, base scenario or combination (validated before any
/// output is written), or an I/O error while writing.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let text = fs::read_to_string(&args.sweep)
        .with_context(|| format!("cannot read sweep file `{}`", args.sweep.display()))?;
    let spec = SweepSpec::from_toml_str(&text, &args.sweep.display().to_string())?;
    let base_path = args
        .sweep
        .parent()
        .unwrap_or(Path::new("."))
        .join(&spec.base);
    let base_text = fs::read_to_string(&base_path).map_err(|e| {
        anyhow::Error::from(spec.base_error(format!(
            "cannot read the base scenario `{}`: {e}",
            base_path.display()
        )))
    })?;
    let sweep = Sweep::new(spec, &base_text, &base_path.display().to_string())?;
    let n = sweep.spec.len();

    // Validate every combination before writing anything (in parallel; nothing is kept).
    (0..n)
        .into_par_iter()
        .try_for_each(|i| sweep.scenario(i).map(|_| ()))?;

    if args.out.exists() && !args.out.is_dir() {
        bail!("`{}` exists and is not a directory", args.out.display());
    }
    fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create directory `{}`", args.out.display()))?;
    let final_csv = args.out.join("sweep.csv");
    let partial = args.out.join(".sweep.csv.partial");

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        // A second handler cannot be installed in the same process (tests); then Ctrl-C kills.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }

    let bar = progress_bar(n as u64);
    let mut out = BufWriter::new(
        fs::File::create(&partial)
            .with_context(|| format!("cannot write `{}`", partial.display()))?,
    );
    let mut header: Vec<String> = sweep.spec.axes.iter().map(|a| csv_field(&a.key)).collect();
    header.extend(RESULT_COLUMNS.iter().map(|c| c.to_string()));
    writeln!(out, "{}", header.join(","))?;

    let mut plot = PlotData::new(&sweep.spec);
    let chunk = args.chunk as usize;
    let mut done = 0usize;
    let mut failure: Option<anyhow::Error> = None;
    while done < n && !stop.load(Ordering::SeqCst) {
        let end = (done + chunk).min(n);
        let rows: Vec<anyhow::Result<SweepRow>> = (done..end)
            .into_par_iter()
            .map(|i| {
                let s = sweep.scenario(i)?;
                let row = flexarm::sweep::evaluate(i, &s)
                    .with_context(|| format!("combination {} of {n}", i + 1))?;
                Ok(row)
            })
            .collect();
        for row in rows {
            let row = match row {
                Ok(r) => r,
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            };
            let mut cells: Vec<String> = sweep
                .spec
                .values(row.index)
                .iter()
                .map(|v| csv_field(&v.to_cell()))
                .collect();
            cells.extend(row.cells());
            writeln!(out, "{}", cells.join(","))?;
            if let Some(p) = &mut plot {
                p.add(&sweep.spec, &row);
            }
            done += 1;
        }
        out.flush()?;
        bar.set_position(done as u64);
        if failure.is_some() {
            break;
        }
    }
    bar.finish_and_clear();
    out.flush()?;
    out.get_ref().sync_all()?;
    drop(out);
    // The CSV is valid at every row boundary: keep what was finished, under its final name.
    fs::rename(&partial, &final_csv)
        .with_context(|| format!("cannot write `{}`", final_csv.display()))?;
    if let Some(e) = failure {
        return Err(e.context(format!(
            "the sweep stopped after {done} of {n} combinations; `{}` holds them",
            final_csv.display()
        )));
    }
    if stop.load(Ordering::SeqCst) && done < n {
        eprintln!(
            "interrupted: {done} of {n} combinations written to {}",
            final_csv.display()
        );
        std::process::exit(130);
    }
    crate::outln!("{n} combinations written to {}", final_csv.display());
    if let Some(p) = &plot {
        let mut files = io::Outputs::new();
        let (svg, png) = render_plot(p)?;
        files.add("sweep.svg", svg);
        files.add("sweep.png", png);
        files.commit(&args.out)?;
        crate::outln!("plot: {}", args.out.join("sweep.png").display());
    }
    Ok(())
}

fn progress_bar(n: u64) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(n);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} combinations  {per_sec}  eta {eta}",
    ) {
        bar.set_style(style);
    }
    bar
}

/// Quotes a CSV field when it needs it.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn render_plot(p: &PlotData) -> anyhow::Result<(String, Vec<u8>)> {
    let scale = |log: bool| if log { Scale::Log } else { Scale::Linear };
    let x_log = p.x_log_scale;
    if let (Some(y), Some(ya)) = (&p.spec.y, &p.second) {
        let ys: Vec<f64> = ya.values.iter().filter_map(|v| v.as_number()).collect();
        let z: Vec<Vec<f64>> = (0..ys.len())
            .map(|iy| (0..p.x_values.len()).map(|ix| p.value(ix, iy)).collect())
            .collect();
        let h = Heatmap::new(
            p.title(),
            p.spec.x.clone(),
            y.clone(),
            p.x_values.clone(),
            ys,
            z,
        )
        .with_scales(scale(x_log), scale(ya.log_scale))
        .with_colorbar_label(p.spec.metric.clone())
        .with_nan_label("unstable / no value");
        return Ok((h.to_svg()?, h.to_png()?));
    }
    let mut plot = LinePlot::new(p.title(), p.spec.x.clone(), p.spec.metric.clone());
    plot.x_scale = scale(x_log);
    let groups: Vec<(String, usize)> = match &p.second {
        Some(a) => a
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| (format!("{} = {}", a.key, v.to_cell()), i))
            .collect(),
        None => vec![(String::new(), 0)],
    };
    for (name, i2) in groups {
        let mut xy: Vec<(f64, f64)> = (0..p.x_values.len())
            .map(|ix| (p.x_values[ix], p.value(ix, i2)))
            .collect();
        xy.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (x, y): (Vec<f64>, Vec<f64>) = xy.into_iter().unzip();
        plot.series.push(Series::new(name, x, y).with_points());
    }
    Ok((plot.to_svg()?, plot.to_png()?))
}
