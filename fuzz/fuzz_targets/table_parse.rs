//! `CommandTable::from_csv_str` on any UTF-8 text (issue 17, `[command] profile = "table"`):
//! `Ok` with finite derivatives at and between its knots and a spline within its knots' range
//! widened by `limits::MAX_TABLE_OVERSHOOT` times its span, or a fault located inside the text
//! (its row a line of the text, its span within it) — never a panic. A scenario parsed from
//! text (`scenario_parse`) reads no file at all: its `command.file` is a located error.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match flexarm::table::CommandTable::from_csv_str(text) {
        Ok(t) => {
            assert!(t.len() >= 2 && t.len() <= flexarm::table::MAX_TABLE_ROWS);
            let (ts, ys) = t.knots();
            // Issue 23: the spline stays within its knots' range widened by
            // `MAX_TABLE_OVERSHOOT` times its span (1e43 deg once passed), and every knot
            // value within the command range.
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let margin = flexarm::limits::MAX_TABLE_OVERSHOOT * (hi - lo);
            let slack = 1e-9 * (hi - lo).max(f64::MIN_POSITIVE);
            let limit = flexarm::limits::ANGLE_DEG.max * flexarm::RAD_PER_DEG * (1.0 + 1e-12);
            assert!(lo >= -limit && hi <= limit, "{lo} {hi}");
            for w in ts.windows(2).take(64) {
                for k in 0..=8 {
                    let tt = w[0] + (w[1] - w[0]) * k as f64 / 8.0;
                    let (r, l) = (t.eval_all(tt), t.eval_all_left(tt));
                    assert!(r.iter().chain(l.iter()).all(|v| v.is_finite()), "{tt}");
                    for y in [r[0], l[0]] {
                        assert!(
                            y >= lo - margin - slack && y <= hi + margin + slack,
                            "the spline reaches {y} rad at {tt} s, beyond [{lo}, {hi}] ± {margin}"
                        );
                    }
                }
            }
        }
        Err(f) => {
            assert!(
                f.span.start <= f.span.end && f.span.end <= text.len(),
                "{f:?}"
            );
            let e = f
                .clone()
                .into_scenario_error(text, "fuzz.csv", "command.file");
            flexarm_fuzz::check_located(text, &flexarm::Error::Scenario(e));
            assert!(f.row >= 1 && f.column >= 1);
        }
    }
});
