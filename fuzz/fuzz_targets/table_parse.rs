//! `CommandTable::from_csv_str` on any UTF-8 text (issue 17, `[command] profile = "table"`):
//! `Ok` with finite derivatives at and between its knots, or a fault located inside the text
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
            let (ts, _) = t.knots();
            for w in ts.windows(2).take(64) {
                for tt in [w[0], 0.5 * (w[0] + w[1]), w[1]] {
                    let (r, l) = (t.eval_all(tt), t.eval_all_left(tt));
                    assert!(r.iter().chain(l.iter()).all(|v| v.is_finite()), "{tt}");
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
