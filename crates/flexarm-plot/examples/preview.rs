//! Render example plots of every type into a directory (default
//! `/tmp/plot-preview`), for visual inspection.
//!
//! `cargo run -p flexarm-plot --example preview [-- OUTDIR]`

use std::f64::consts::PI;
use std::fs;
use std::path::Path;

use flexarm_plot::{
    Band, BodeCurve, BodeMarker, BodePlot, Figure, Heatmap, LegendPosition, LinePlot, Marker,
    NyquistCurve, NyquistPlot, RefLine, Scale, Series,
};

/// Complex numbers as (re, im) — just enough for the example transfer functions.
#[derive(Clone, Copy)]
struct C(f64, f64);
impl C {
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
    fn arg_deg(self) -> f64 {
        self.1.atan2(self.0).to_degrees()
    }
}

fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
        .collect()
}

/// Unwrap a phase sequence in degrees.
fn unwrap(p: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(p.len());
    let mut off = 0.0;
    for (i, &v) in p.iter().enumerate() {
        if i > 0 {
            let d = v + off - out[i - 1];
            if d > 180.0 {
                off -= 360.0;
            } else if d < -180.0 {
                off += 360.0;
            }
        }
        out.push(v + off);
    }
    out
}

fn write(dir: &Path, name: &str, png: Vec<u8>, svg: String) {
    fs::write(dir.join(format!("{name}.png")), png).unwrap();
    fs::write(dir.join(format!("{name}.svg")), svg).unwrap();
    println!("wrote {}", dir.join(name).display());
}

fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/plot-preview".into());
    let dir = Path::new(&dir);
    fs::create_dir_all(dir).unwrap();

    // --- Time response: second-order servo + lightly damped arm ----------
    let t: Vec<f64> = (0..=1500).map(|i| i as f64 * 0.002).collect();
    let cmd: Vec<f64> = t
        .iter()
        .map(|&t| if t >= 0.1 { 45.0 } else { 0.0 })
        .collect();
    let wn: f64 = 12.0;
    let z: f64 = 0.6;
    let wd = wn * (1.0 - z * z).sqrt();
    let step = |t: f64| {
        if t < 0.0 {
            0.0
        } else {
            1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
        }
    };
    let servo: Vec<f64> = t.iter().map(|&t| 45.0 * step(t - 0.1)).collect();
    let arm: Vec<f64> = t
        .iter()
        .zip(&servo)
        .map(|(&t, &s)| {
            s + if t > 0.1 {
                6.0 * (-0.55 * (t - 0.1)).exp() * (7.4 * (t - 0.1)).sin() * (-(t - 0.1) * 0.4).exp()
            } else {
                0.0
            }
        })
        .collect();
    let corrected: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 0.1 {
                0.0
            } else if t < 0.525 {
                22.5
            } else {
                45.0
            }
        })
        .collect();
    let time = LinePlot::new("Step response, 45° move", "time [s]", "angle [deg]")
        .with_series(Series::new("command", t.clone(), cmd).dashed())
        .with_series(Series::new("corrected command", t.clone(), corrected).dotted())
        .with_series(Series::new("servo position", t.clone(), servo))
        .with_series(Series::new("arm (tip) position", t.clone(), arm))
        .with_h_line(RefLine::new(45.0).with_label("target 45°"))
        .with_band(Band::around(45.0, 0.5).with_label("±0.5° band"))
        .with_marker(Marker::new(1.23, 45.5, "settled 1.23 s"));
    write(
        dir,
        "time_response",
        time.to_png().unwrap(),
        time.to_svg().unwrap(),
    );

    // --- Bode of L = 1/(s(1+0.005s)) * 55/(s²+0.148s+55) * (1+0.0027s) ---
    let w = logspace(-1.0, 3.5, 900);
    let f1 = |w: f64| C(1.0, 0.0).div(C(0.0, w).mul(C(1.0, 0.005 * w)));
    let f2 = |w: f64| C(55.0, 0.0).div(C(55.0 - w * w, 0.148 * w));
    let f3 = |w: f64| C(1.0, 0.0027 * w);
    let k = 8.0;
    let total = |w: f64| C(k, 0.0).mul(f1(w)).mul(f2(w)).mul(f3(w));
    let curve = |label: &str, f: &dyn Fn(f64) -> C| {
        let v: Vec<C> = w.iter().map(|&w| f(w)).collect();
        BodeCurve::new(
            label,
            w.clone(),
            v.iter().map(|c| c.abs()).collect(),
            unwrap(&v.iter().map(|c| c.arg_deg()).collect::<Vec<_>>()),
        )
    };
    // Gain crossover.
    let wgc = w
        .iter()
        .copied()
        .find(|&w| total(w).abs() < 1.0)
        .unwrap_or(1.0);
    let pgc = unwrap(&w.iter().map(|&w| total(w).arg_deg()).collect::<Vec<_>>());
    let idx = w.iter().position(|&x| x >= wgc).unwrap();
    let bode = BodePlot::new("Open loop L(jω) = K·servo·arm·lead")
        .with_curve(curve("K/(s(1+0.005s))", &|w| C(k, 0.0).mul(f1(w))).dashed_style())
        .with_curve(curve("arm 55/(s²+0.148s+55)", &f2).dashed_style())
        .with_curve(curve("lead 1+0.0027s", &f3).dashed_style())
        .with_curve(curve("total L", &total).with_width(2.6))
        .with_marker(
            BodeMarker::new(wgc, format!("ω_gc = {wgc:.2} rad/s"))
                .with_magnitude(1.0)
                .with_phase(pgc[idx]),
        )
        .with_marker(BodeMarker::new(7.42, "arm resonance 7.42 rad/s"));
    write(dir, "bode", bode.to_png().unwrap(), bode.to_svg().unwrap());
    let bode_db = bode.clone().in_db();
    write(
        dir,
        "bode_db",
        bode_db.to_png().unwrap(),
        bode_db.to_svg().unwrap(),
    );

    // --- Nyquist of the same ------------------------------------------------
    let mut wn_ = logspace(-0.3, 3.5, 3000);
    // Resolve the lightly damped resonance finely.
    wn_.extend((0..8000).map(|i| 4.0 + 8.0 * i as f64 / 8000.0));
    wn_.sort_by(f64::total_cmp);
    let l: Vec<C> = wn_.iter().map(|&w| total(w)).collect();
    let ny = NyquistPlot::new("Nyquist diagram of L(jω)").with_curve(NyquistCurve::new(
        "L(jω), ω > 0",
        l.iter().map(|c| c.0).collect(),
        l.iter().map(|c| c.1).collect(),
    ));
    write(dir, "nyquist", ny.to_png().unwrap(), ny.to_svg().unwrap());
    let nz = ny.zoom_critical(2.5);
    write(
        dir,
        "nyquist_zoom",
        nz.to_png().unwrap(),
        nz.to_svg().unwrap(),
    );

    // --- Heat map: settling time over (damping, stiffness) with unstable cells
    let xs: Vec<f64> = logspace(-2.0, 0.0, 24);
    let ys: Vec<f64> = (0..16).map(|i| 20.0 + 5.0 * i as f64).collect();
    let zz: Vec<Vec<f64>> = ys
        .iter()
        .map(|&k| {
            xs.iter()
                .map(|&c| {
                    if c < 0.02 && k > 70.0 {
                        f64::NAN
                    } else {
                        4.0 / (c * k.sqrt() + 0.3) + 0.01 * k
                    }
                })
                .collect()
        })
        .collect();
    let hm = Heatmap::new(
        "Settling time",
        "damping c [N·m·s/rad]",
        "stiffness k [N·m/rad]",
        xs,
        ys,
        zz,
    )
    .with_scales(Scale::Log, Scale::Linear)
    .with_colorbar_label("settling time [s]")
    .with_nan_label("unstable")
    .with_marker(Marker::new(0.148, 55.0, "nominal"));
    write(dir, "heatmap", hm.to_png().unwrap(), hm.to_svg().unwrap());

    // --- Figure: metric-vs-parameter sweep, two panels --------------------
    let g: Vec<f64> = (0..=20).map(|i| 0.5 + i as f64 * 0.25).collect();
    let ts: Vec<f64> = g.iter().map(|g| 0.4 + 1.2 / g + 0.05 * g * g).collect();
    let os: Vec<f64> = g.iter().map(|g| 100.0 * (-PI * 0.8 / g).exp()).collect();
    let fig = Figure::new("Gain sweep")
        .with_panel(
            LinePlot::new("Settling time", "", "settling time [s]")
                .with_series(Series::new("t_s (±0.5°)", g.clone(), ts).with_points())
                .with_legend(LegendPosition::Hidden)
                .with_v_line(RefLine::new(2.0).with_label("chosen K = 2")),
        )
        .with_panel(
            LinePlot::new("Overshoot", "loop gain K [1/s]", "overshoot [%]")
                .with_series(Series::new("arm overshoot", g.clone(), os).with_points())
                .with_h_line(RefLine::new(20.0).with_label("limit 20 %"))
                .with_v_line(RefLine::new(2.0)),
        );
    write(
        dir,
        "figure_sweep",
        fig.to_png().unwrap(),
        fig.to_svg().unwrap(),
    );
}

trait DashedStyle {
    fn dashed_style(self) -> Self;
}
impl DashedStyle for BodeCurve {
    fn dashed_style(self) -> Self {
        self.with_style(flexarm_plot::LineStyle::Dashed)
    }
}
