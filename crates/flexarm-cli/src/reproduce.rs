//! `flexarm reproduce --out DIR`: every paper figure the project covers, and the claims table.
//!
//! Writes `DIR/figNN.csv` (columns as `response.csv`), `DIR/figNN.svg`, `DIR/figNN.png` per
//! figure, and `DIR/claims.md` (printed too) and `DIR/claims.json`: one row per quantitative
//! claim of the paper with the paper's value, the simulated value and the verdict; and
//! `DIR/report.html`, one self-contained page with the claims, their notes, every figure
//! (inline SVG) and the numbers behind each ([`crate::report::reproduction_page`]).

use crate::io::{self, Outputs};
use crate::report::claim_value as value;
use crate::simulate::{response_csv, response_plot};
use anyhow::{bail, Context};
use flexarm::reproduce::{Agreement, Claim, FigureData, Reproduction};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `flexarm reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if needed; written only when everything succeeded).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs `flexarm reproduce`.
///
/// # Errors
/// A failed simulation, plot or write; nothing is written unless everything was computed.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let rep = flexarm::reproduce::run_all().context("reproducing the paper failed")?;
    let mut out = Outputs::new();
    // Each figure's SVG, for report.html as well.
    let mut svgs = Vec::with_capacity(rep.figures.len());
    for fig in &rep.figures {
        match fig {
            FigureData::Time(f) => {
                let id = &f.id;
                out.add(format!("{id}.csv"), response_csv(&f.result)?);
                let titled = f.scenario.to_builder().name(f.title.clone()).build()?;
                let plot = response_plot(&titled, &f.result);
                let svg = plot
                    .to_svg()
                    .with_context(|| format!("cannot draw {id}.svg"))?;
                out.add(format!("{id}.svg"), svg.clone());
                svgs.push(svg);
                out.add(
                    format!("{id}.png"),
                    plot.to_png()
                        .with_context(|| format!("cannot draw {id}.png"))?,
                );
            }
            FigureData::Frequency(f) => svgs.push(crate::bode::add_reproduced(&mut out, f)?),
            FigureData::Lines(f) => svgs.push(add_lines(&mut out, f)?),
            other => bail!("internal: no renderer for figure `{}`", other.id()),
        }
    }
    let md = claims_markdown(&rep);
    out.add("claims.md", md.clone());
    out.add("claims.json", io::json_pretty(&claims_json(&rep))?);
    out.add(
        "report.html",
        crate::report::reproduction_page(&rep, MODEL, &svgs)?,
    );
    out.commit(&args.out)?;
    crate::console::print(&md)?;
    crate::outln!(
        "\nwrote {} files to {}",
        out.names().len(),
        args.out.display()
    );
    Ok(())
}

/// `claims.json`: the claims, and each figure's metrics.
fn claims_json(rep: &Reproduction) -> serde_json::Value {
    let figures: Vec<serde_json::Value> = rep
        .figures
        .iter()
        .map(|f| match f {
            FigureData::Time(t) => serde_json::json!({
                "id": t.id, "title": t.title, "note": t.note, "metrics": t.metrics,
            }),
            FigureData::Frequency(f) => serde_json::json!({
                "id": f.id, "title": f.title, "note": f.note,
                "analysis": flexarm::json::analysis("none", &f.analysis),
            }),
            FigureData::Lines(f) => serde_json::json!({
                "id": f.id, "title": f.title, "note": f.note,
            }),
            other => serde_json::json!({ "id": other.id() }),
        })
        .collect();
    serde_json::json!({ "claims": rep.claims, "figures": figures })
}

/// The model and simulation behind every claim (claims.md's and report.html's first lines).
const MODEL: &str = "Model: the paper's Table (servo τ_d = 0.005 s, G = 3.4 1/s; arm m = 0.60 kg, k = 33 N/m, ζ_a = 0.01), \
         one arm mode, linear, never tuned; rows marked \"beam, 3 modes\" use the paper's aluminium strip and payload \
         in three bending modes instead, read through the root strain gauge as the rig measured (docs/beam.md). \
         Simulations: 5 s at 1 ms, exact (matrix exponential).";

fn verdict(c: &Claim) -> &'static str {
    match c.agreement {
        Agreement::Agrees => "agrees",
        Agreement::Disagrees => "**disagrees**",
        Agreement::Qualitative => "not testable",
        _ => "?",
    }
}

/// `claims.md`: a table, then one note per claim (source, criterion, why it differs).
pub fn claims_markdown(rep: &Reproduction) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# The paper's claims against the simulation\n");
    let _ = writeln!(s, "{MODEL}\n");
    let _ = writeln!(
        s,
        "| # | Figure | Claim | Paper | Simulated | Tolerance | Verdict |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    // A `|` inside a cell would end it.
    let cell = |x: &str| x.replace('|', "\\|");
    for (i, c) in rep.claims.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            i + 1,
            cell(&c.figure),
            cell(&c.quantity),
            cell(&c.paper),
            value(c.simulated_value, &c.unit),
            c.tolerance.map_or("—".into(), |t| value(Some(t), &c.unit)),
            verdict(c)
        );
    }
    let _ = writeln!(s, "\n## Notes\n");
    for (i, c) in rep.claims.iter().enumerate() {
        let _ = writeln!(s, "{}. `{}` — {}", i + 1, c.id, c.explanation);
    }
    s
}

/// A [`flexarm::reproduce::LinesFigure`]: `ID.csv` (`t_s`, then one column per series) and
/// `ID.svg/png`; returns the SVG for report.html.
fn add_lines(out: &mut Outputs, f: &flexarm::reproduce::LinesFigure) -> anyhow::Result<String> {
    use flexarm_plot::{Figure, LinePlot, Series, PALETTE};
    let mut csv = String::from("t_s");
    for (_, col, _) in &f.series {
        csv.push(',');
        csv.push_str(col);
    }
    csv.push('\n');
    for (k, t) in f.t_s.iter().enumerate() {
        csv.push_str(&t.to_string());
        for (_, _, v) in &f.series {
            csv.push(',');
            csv.push_str(&v[k].to_string());
        }
        csv.push('\n');
    }
    let mut plot = LinePlot::new(f.y_label.clone(), "t [s]", f.y_label.clone());
    for (i, (label, _, v)) in f.series.iter().enumerate() {
        plot = plot.with_series(
            Series::new(label.clone(), f.t_s.clone(), v.clone())
                .with_color(PALETTE[i % PALETTE.len()]),
        );
    }
    let fig = Figure::new(f.title.clone())
        .with_columns(1)
        .with_panel(plot)
        .with_size(1200, 700);
    let id = &f.id;
    let svg = fig
        .to_svg()
        .with_context(|| format!("cannot draw {id}.svg"))?;
    out.add(format!("{id}.csv"), csv);
    out.add(format!("{id}.svg"), svg.clone());
    out.add(
        format!("{id}.png"),
        fig.to_png()
            .with_context(|| format!("cannot draw {id}.png"))?,
    );
    Ok(svg)
}
