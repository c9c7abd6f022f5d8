//! Integration tests: text in SVG, PNG validity and size, error handling.

use flexarm_plot::{
    Band, BodeCurve, BodeMarker, BodePlot, Figure, Heatmap, LegendPosition, LinePlot, Marker,
    NyquistCurve, NyquistPlot, PlotError, RefLine, Scale, Series,
};

const PNG_SIG: &[u8] = b"\x89PNG\r\n\x1a\n";

fn decode(png: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(png);
    let mut r = dec.read_info().expect("valid PNG header");
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).expect("valid PNG data");
    buf.truncate(info.buffer_size());
    assert_eq!(info.color_type, png::ColorType::Rgb);
    (info.width, info.height, buf)
}

fn step_plot() -> LinePlot {
    let t: Vec<f64> = (0..300).map(|i| i as f64 * 0.01).collect();
    let y: Vec<f64> = t.iter().map(|t| 45.0 * (1.0 - (-4.0 * t).exp())).collect();
    let c: Vec<f64> = t.iter().map(|_| 45.0).collect();
    LinePlot::new("Servo step response", "time [s]", "angle [deg]")
        .with_series(Series::new("command", t.clone(), c).dashed())
        .with_series(Series::new("servo position", t, y))
        .with_h_line(RefLine::new(45.0).with_label("target 45°"))
        .with_band(Band::around(45.0, 0.5).with_label("±0.5° band"))
        .with_marker(Marker::new(1.0, 44.0, "t_s"))
}

fn bode() -> BodePlot {
    let w: Vec<f64> = (0..200)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 199.0))
        .collect();
    let mag: Vec<f64> = w
        .iter()
        .map(|w| 10.0 / (w * (1.0 + 0.005 * w * 0.005 * w).sqrt()))
        .collect();
    let ph: Vec<f64> = w
        .iter()
        .map(|w| -90.0 - (0.005 * w).atan().to_degrees())
        .collect();
    BodePlot::new("Open-loop Bode")
        .with_curve(BodeCurve::new("L(jω)", w, mag, ph))
        .with_marker(BodeMarker::new(10.0, "ω_gc").with_magnitude(1.0))
}

fn nyquist() -> NyquistPlot {
    let w: Vec<f64> = (1..400).map(|i| i as f64 * 0.1).collect();
    let re: Vec<f64> = w.iter().map(|w| -2.0 / (1.0 + w * w)).collect();
    let im: Vec<f64> = w.iter().map(|w| -2.0 * w / (1.0 + w * w) * 30.0).collect();
    NyquistPlot::new("Nyquist").with_curve(NyquistCurve::new("L", re, im))
}

fn heatmap() -> Heatmap {
    let x = vec![0.01, 0.1, 1.0];
    let y = vec![1.0, 2.0];
    let z = vec![vec![1.0, 2.0, f64::NAN], vec![3.0, 4.0, 5.0]];
    Heatmap::new("Settling time map", "damping", "stiffness", x, y, z)
        .with_scales(Scale::Log, Scale::Linear)
        .with_colorbar_label("t_s [s]")
        .with_nan_label("unstable")
}

#[test]
fn svg_contains_text() {
    let svg = step_plot().to_svg().unwrap();
    assert!(svg.starts_with("<svg"));
    for s in [
        "Servo step response",
        "time [s]",
        "angle [deg]",
        "command",
        "servo position",
        "target 45°",
        "±0.5° band",
        "t_s",
    ] {
        assert!(svg.contains(s), "SVG lacks {s:?}");
    }
    assert!(svg.contains(r#"width="1200" height="750""#));
}

#[test]
fn png_signature_and_size() {
    let png = step_plot().to_png().unwrap();
    assert_eq!(&png[..8], PNG_SIG);
    let (w, h, px) = decode(&png);
    assert_eq!((w, h), (1200, 750));
    // Text was rendered: the title band holds dark pixels.
    let dark = (20..45)
        .flat_map(|y| (300..900).map(move |x| (y, x)))
        .filter(|&(y, x)| px[(y * 1200 + x) * 3] < 100)
        .count();
    assert!(dark > 200, "title text seems missing ({dark} dark px)");

    let png2 = step_plot().with_size(640, 400).to_png_scaled(2).unwrap();
    assert_eq!(decode(&png2).0, 1280);
    assert_eq!(decode(&png2).1, 800);
}

#[test]
fn every_plot_type_renders() {
    let fig = Figure::new("Two panels")
        .with_panel(step_plot())
        .with_panel(step_plot().with_legend(LegendPosition::OutsideRight));
    let (w, h, _) = decode(&fig.to_png().unwrap());
    assert_eq!((w, h), fig.size);
    assert!(fig.to_svg().unwrap().contains("Two panels"));

    let b = bode();
    let svg = b.to_svg().unwrap();
    for s in [
        "Open-loop Bode",
        "frequency ω [rad/s]",
        "phase [deg]",
        "ω_gc",
        "|L| = 1",
        "−180°",
    ] {
        assert!(svg.contains(s), "Bode SVG lacks {s:?}");
    }
    assert_eq!(&b.to_png().unwrap()[..8], PNG_SIG);
    assert!(b
        .clone()
        .in_db()
        .to_svg()
        .unwrap()
        .contains("magnitude [dB]"));

    let n = nyquist();
    let svg = n.to_svg().unwrap();
    for s in [
        "Nyquist",
        "Re L(jω)",
        "critical point −1",
        "mirror (ω &lt; 0)",
    ] {
        assert!(svg.contains(s), "Nyquist SVG lacks {s:?}");
    }
    assert_eq!(decode(&n.to_png().unwrap()).0, 1200);

    let hm = heatmap();
    let svg = hm.to_svg().unwrap();
    for s in ["Settling time map", "t_s [s]", "unstable", "damping"] {
        assert!(svg.contains(s), "heat map SVG lacks {s:?}");
    }
    assert_eq!(decode(&hm.to_png().unwrap()).1, 750);
}

/// Every polyline vertex of an SVG lies within its view box.
fn assert_points_inside(svg: &str) {
    let vb = svg.split("viewBox=\"0 0 ").nth(1).unwrap();
    let mut it = vb.split(['"', ' ']);
    let vw: f64 = it.next().unwrap().parse().unwrap();
    let vh: f64 = it.next().unwrap().parse().unwrap();
    for chunk in svg.split("points=\"").skip(1) {
        let pts = chunk.split('"').next().unwrap();
        for p in pts.split_whitespace() {
            let (x, y) = p.split_once(',').unwrap();
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(
                (0.0..=vw).contains(&x) && (0.0..=vh).contains(&y),
                "point {x},{y} outside"
            );
        }
    }
}

#[test]
fn nyquist_zoom_clips() {
    let z = nyquist().zoom_critical(1.5);
    assert_eq!(z.x_range, Some((-2.5, 0.5)));
    assert!(z.title.ends_with("(zoom)"));
    let svg = z.to_svg().unwrap();
    assert_points_inside(&svg);
    // Huge values (a resonance) with explicit limits still render.
    let big = NyquistPlot::new("huge")
        .with_curve(NyquistCurve::new(
            "L",
            vec![-1e12, 0.0, 1e12],
            vec![1e15, 0.0, -1e15],
        ))
        .with_limits((-2.0, 2.0), (-2.0, 2.0));
    assert_points_inside(&big.to_svg().unwrap());
    assert!(big.to_png().is_ok());
}

#[test]
fn empty_and_mismatched_input_are_errors() {
    let empty = LinePlot::new("t", "x", "y");
    assert!(matches!(empty.to_svg(), Err(PlotError::EmptyData { .. })));
    let no_data = LinePlot::new("t", "x", "y").with_series(Series::new("s", vec![], vec![]));
    assert!(matches!(no_data.to_png(), Err(PlotError::EmptyData { .. })));
    let mism =
        LinePlot::new("t", "x", "y").with_series(Series::new("s", vec![1.0, 2.0], vec![1.0]));
    assert!(matches!(
        mism.to_svg(),
        Err(PlotError::LengthMismatch {
            expected: 2,
            found: 1,
            ..
        })
    ));
    let mut b = bode();
    b.curves[0].phase_deg.pop();
    assert!(matches!(b.to_svg(), Err(PlotError::LengthMismatch { .. })));
    assert!(matches!(
        BodePlot::new("x").to_png(),
        Err(PlotError::EmptyData { .. })
    ));
    let n = NyquistPlot::new("n").with_curve(NyquistCurve::new("L", vec![1.0], vec![]));
    assert!(matches!(n.to_svg(), Err(PlotError::EmptyData { .. })));
    let mut hm = heatmap();
    hm.z[1].pop();
    assert!(matches!(hm.to_svg(), Err(PlotError::LengthMismatch { .. })));
    let mut hm = heatmap();
    hm.x = vec![1.0, 0.5, 2.0];
    assert!(matches!(hm.to_svg(), Err(PlotError::InvalidData { .. })));
    assert!(matches!(
        Figure::new("f").to_svg(),
        Err(PlotError::EmptyData { .. })
    ));
    assert!(matches!(
        step_plot().with_size(0, 10).to_png(),
        Err(PlotError::InvalidSize { .. })
    ));
    // Errors render as readable messages.
    let msg = mism.to_svg().unwrap_err().to_string();
    assert!(msg.contains("length mismatch"), "{msg}");
}

#[test]
fn non_finite_samples_are_skipped() {
    let p = LinePlot::new("gaps", "x", "y").with_series(Series::new(
        "s",
        vec![0.0, 1.0, 2.0, 3.0, 4.0],
        vec![0.0, f64::NAN, 2.0, f64::INFINITY, 4.0],
    ));
    assert!(p.to_svg().is_ok());
    assert!(p.to_png().is_ok());
    let all_nan = LinePlot::new("nan", "x", "y").with_series(Series::new(
        "s",
        vec![f64::NAN; 3],
        vec![1.0; 3],
    ));
    assert!(matches!(
        all_nan.to_svg(),
        Err(PlotError::NoDrawableData { .. })
    ));
}

#[test]
fn log_axis_policy() {
    // Non-positive samples are skipped on a log axis.
    let p = LinePlot::new("log", "x", "y")
        .with_scales(Scale::Log, Scale::Log)
        .with_series(Series::new(
            "s",
            vec![-1.0, 0.0, 1.0, 10.0],
            vec![1.0, 1.0, 0.5, 0.05],
        ));
    assert!(p.to_svg().is_ok());
    // Nothing positive at all: a clear error mentioning the log axis.
    let p = LinePlot::new("log", "x", "y")
        .with_scales(Scale::Linear, Scale::Log)
        .with_series(Series::new("s", vec![1.0, 2.0], vec![0.0, -3.0]));
    let e = p.to_svg().unwrap_err();
    assert!(matches!(e, PlotError::NoDrawableData { .. }));
    assert!(e.to_string().contains("logarithmic"), "{e}");
    // Explicit non-positive limits on a log axis are rejected.
    let p = step_plot()
        .with_scales(Scale::Log, Scale::Linear)
        .with_x_range(0.0, 3.0);
    assert!(matches!(p.to_svg(), Err(PlotError::InvalidRange { .. })));
    let p = step_plot().with_y_range(5.0, 1.0);
    assert!(matches!(p.to_svg(), Err(PlotError::InvalidRange { .. })));
}

#[test]
fn rendering_is_thread_safe() {
    let handles: Vec<_> = (0..4)
        .map(|_| std::thread::spawn(|| step_plot().to_png().map(|v| v.len())))
        .collect();
    for h in handles {
        assert!(h.join().unwrap().unwrap() > 1000);
    }
}

#[test]
fn single_points_and_constant_data() {
    let p = LinePlot::new("one", "x", "y").with_series(Series::new("s", vec![1.0], vec![2.0]));
    assert!(p.to_svg().is_ok());
    let p = LinePlot::new("flat", "x", "y").with_series(Series::new(
        "s",
        vec![0.0, 1.0],
        vec![3.0, 3.0],
    ));
    assert!(p.to_png().is_ok());
    let hm = Heatmap::new("1x1", "x", "y", vec![1.0], vec![1.0], vec![vec![f64::NAN]]);
    assert!(hm.to_svg().is_ok());
}

/// A title wider than its plot is drawn smaller, and one too long even then is shortened with an
/// ellipsis, instead of running off the image (figure titles and panel titles alike).
#[test]
fn long_titles_are_fitted() {
    let moderate =
        "Residual vibration against the modal mass of the arm for every correction scheme";
    let long = "x".repeat(400);
    for (title, whole) in [(moderate.to_string(), true), (long.clone(), false)] {
        let mut plot = step_plot().with_size(640, 400);
        plot.title = title.clone();
        let svg = plot.to_svg().unwrap();
        assert_eq!(svg.contains(&title), whole, "{title}");
        assert_eq!(svg.contains('…'), !whole);
        let fig = Figure::new(title.clone())
            .with_panel(step_plot())
            .with_size(640, 400)
            .to_svg()
            .unwrap();
        assert_eq!(fig.contains(&title), whole, "figure: {title}");
    }
}

/// The text of every `<text>` element of an SVG document (plotters writes it on a line of its
/// own).
fn svg_texts(svg: &str) -> Vec<&str> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim())
        })
        .collect()
}

/// Regression: fitting shortened a title one character at a time, measuring the whole rest each
/// time, so 10 000 characters took seconds and 100 000 never finished. Now it needs O(log n)
/// measurements of short prefixes and one of the whole title (0.1 s for this test in release;
/// a few seconds unoptimised, the cost of plotters measuring 200 000 glyphs per fit).
#[test]
fn a_200k_character_title_renders_shortened() {
    let title = "x".repeat(200_000);
    let mut plot = step_plot().with_size(640, 400);
    plot.title = title.clone();
    let svg = plot.to_svg().unwrap();
    let drawn: Vec<&str> = svg_texts(&svg)
        .into_iter()
        .filter(|t| t.starts_with("xx"))
        .collect();
    assert_eq!(drawn.len(), 1, "one title");
    let kept = drawn[0]
        .strip_suffix('…')
        .expect("title ends with the ellipsis");
    // It fits: the room is the same as for a title of 400 characters, which is shortened to the
    // same prefix (and is far shorter than either).
    let mut short = plot.clone();
    short.title = "x".repeat(400);
    assert!(svg_texts(&short.to_svg().unwrap()).contains(&drawn[0]));
    assert!(
        !kept.is_empty() && kept.len() < 200,
        "{} characters kept",
        kept.len()
    );
    assert!(plot.to_png().is_ok());

    let fig = Figure::new(title.clone())
        .with_panel(plot)
        .with_size(640, 400);
    let svg = fig.to_svg().unwrap();
    assert!(svg_texts(&svg)
        .iter()
        .filter(|t| t.starts_with("xx"))
        .all(|t| t.ends_with('…') && t.len() < 400));
}

/// Regression: a control character in any text went into the SVG raw, and XML 1.0 forbids the
/// C0 controls other than tab, line feed and carriage return, so the document was invalid.
/// Every text is now sanitised where it enters drawing (controls become U+FFFD).
#[test]
fn control_characters_never_reach_the_svg() {
    let bad = "a\u{1}b\u{7}c\u{1b}d\u{7f}e\u{85}f\tg\nh";
    let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    let y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    let line = LinePlot::new(
        format!("title {bad}"),
        format!("x {bad}"),
        format!("y {bad}"),
    )
    .with_series(Series::new(format!("series {bad}"), t.clone(), y.clone()))
    .with_h_line(RefLine::new(0.5).with_label(format!("ref {bad}")))
    .with_v_line(RefLine::new(2.0).with_label(format!("vref {bad}")))
    .with_band(Band::around(0.0, 0.2).with_label(format!("band {bad}")))
    .with_marker(Marker::new(1.0, 0.5, format!("marker {bad}")))
    .with_legend(LegendPosition::OutsideRight);
    let hm = Heatmap::new(
        format!("heat {bad}"),
        format!("x {bad}"),
        format!("y {bad}"),
        vec![1.0, 2.0],
        vec![1.0, 2.0],
        vec![vec![1.0, f64::NAN], vec![3.0, 4.0]],
    )
    .with_colorbar_label(format!("bar {bad}"))
    .with_nan_label(format!("nan {bad}"));
    let fig = Figure::new(format!("figure {bad}")).with_panel(line.clone());
    let bode = BodePlot::new(format!("bode {bad}")).with_curve(BodeCurve::new(
        format!("L {bad}"),
        vec![1.0, 10.0],
        vec![2.0, 0.5],
        vec![-90.0, -150.0],
    ));
    let nyq = NyquistPlot::new(format!("nyquist {bad}")).with_curve(NyquistCurve::new(
        format!("L {bad}"),
        vec![-2.0, -0.5],
        vec![-1.0, -0.2],
    ));
    for (what, svg) in [
        ("line", line.to_svg().unwrap()),
        ("heatmap", hm.to_svg().unwrap()),
        ("figure", fig.to_svg().unwrap()),
        ("bode", bode.to_svg().unwrap()),
        ("nyquist", nyq.to_svg().unwrap()),
    ] {
        // XML 1.0 `Char`: tab, LF, CR, U+0020–U+D7FF, U+E000–U+FFFD, U+10000–.
        let bad_xml: Vec<char> = svg
            .chars()
            .filter(|c| c.is_control() && !matches!(c, '\t' | '\n' | '\r'))
            .collect();
        assert!(bad_xml.is_empty(), "{what}: {bad_xml:?}");
        let texts = svg_texts(&svg);
        assert!(
            texts.iter().all(|t| !t.contains(|c: char| c.is_control())),
            "{what}"
        );
        assert!(
            texts.iter().any(|t| t.contains("a\u{FFFD}b\u{FFFD}c")),
            "{what}"
        );
    }
    assert!(line.to_png().is_ok() && hm.to_png().is_ok());
}
