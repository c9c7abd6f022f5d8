//! The identification log on any input (issue 23): the first two bytes scale the log's time
//! and angles by `10^(3·i8)` (1e-384 … 1e381: underflow to zero, subnormals, overflow), the rest
//! is the CSV text. `Log::from_csv_str` returns a log or an error located inside the text;
//! a log of at most 3 000 rows, scaled, is identified (at most 50 iterations a pass, with and
//! without `allow_poor_fit`): either refused with a message, or every value finite, each
//! identified parameter with a finite interval around it, each other one without an interval
//! — never a panic, a hang or a NaN.
#![no_main]

use flexarm::identify::{identify, Estimate, Log, Options};
use libfuzzer_sys::fuzz_target;

fn check_estimate(e: &Estimate) {
    assert!(e.value.is_finite() && e.value > 0.0, "{e:?}");
    match (e.identified, e.ci95) {
        (true, Some([lo, hi])) => assert!(
            lo.is_finite() && hi.is_finite() && lo <= e.value && e.value <= hi,
            "{e:?}"
        ),
        (false, None) => {}
        _ => panic!("identified without an interval or an interval without identification: {e:?}"),
    }
}

/// The lines of a CSV text as the log reader splits them: `\n`, `\r\n` and a lone `\r` each
/// end a line (a CR-only file is many rows, not one).
fn csv_line_count(text: &str) -> usize {
    text.matches('\n').count() + text.matches('\r').count() - text.matches("\r\n").count() + 1
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 2 {
        return;
    }
    let scale = |b: u8| 10f64.powi(3 * i32::from(b as i8));
    let (kt, ka) = (scale(data[0]), scale(data[1]));
    let Ok(text) = std::str::from_utf8(&data[2..]) else {
        return;
    };
    let log = match Log::from_csv_str(text) {
        Ok(l) => l,
        Err(e) => {
            let flexarm::Error::Log { row, column, .. } = e else {
                panic!("not a located log error: {e}");
            };
            assert!(
                row >= 1 && row <= csv_line_count(text) + 2 && column >= 1,
                "{e}"
            );
            return;
        }
    };
    if log.len() > 3000 {
        return;
    }
    let Ok(log) = Log::new(
        log.t_s().iter().map(|t| t * kt).collect(),
        log.command_rad().iter().map(|x| x * ka).collect(),
        log.channels()
            .iter()
            .map(|(c, v)| (*c, v.iter().map(|x| x * ka).collect()))
            .collect(),
    ) else {
        return;
    };
    for allow_poor_fit in [false, true] {
        let options = Options {
            max_iterations: 50,
            allow_poor_fit,
            ..Options::default()
        };
        match identify(&log, options) {
            Ok(id) => {
                assert!(allow_poor_fit || id.not_identified.is_empty());
                for e in [
                    Some(id.time_constant_s),
                    Some(id.gain_per_s),
                    id.omega_a_rad_s,
                    id.damping_ratio,
                ]
                .iter()
                .flatten()
                {
                    check_estimate(e);
                }
                assert!(id.rest_position_rad.is_finite());
                for c in &id.channels {
                    assert!(c.rms_residual.is_finite());
                    flexarm_fuzz::check_finite_slice("fitted", &c.fitted);
                }
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
});
