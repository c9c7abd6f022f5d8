//! The API through the router itself (`tower::ServiceExt::oneshot`, no socket): answers, the
//! located 400s, the 413 of a large body, the 503 of a run past its time, and the page's assets.

use axum::body::Body;
use axum::http::{header, Request, StatusCode};
use flexarm::scenario::Scenario;
use flexarm_serve::{router, AppState, Limits};
use http_body_util::BodyExt;
use serde_json::Value;
use std::time::Duration;
use tower::ServiceExt;

const FIG11: &str = include_str!("../../../../examples/fig11-double-lead.toml");

fn app(limits: Limits) -> axum::Router {
    router(AppState::new(limits, ""))
}

async fn call(app: axum::Router, path: &str, ct: Option<&str>, body: &str) -> (StatusCode, Value) {
    let mut req = Request::post(path);
    if let Some(ct) = ct {
        req = req.header(header::CONTENT_TYPE, ct);
    }
    let res = app
        .oneshot(req.body(Body::from(body.to_string())).unwrap())
        .await
        .unwrap();
    let status = res.status();
    let bytes = res.into_body().collect().await.unwrap().to_bytes();
    let v = serde_json::from_slice(&bytes)
        .unwrap_or(Value::String(String::from_utf8_lossy(&bytes).into_owned()));
    (status, v)
}

async fn post(path: &str, ct: Option<&str>, body: &str) -> (StatusCode, Value) {
    call(app(Limits::default()), path, ct, body).await
}

#[tokio::test]
async fn simulate_answers_the_response_columns_and_the_metrics() {
    let (status, v) = post("/api/simulate", Some("application/toml"), "").await;
    assert_eq!(status, StatusCode::OK, "{v}");
    for k in [
        "t_s",
        "command_deg",
        "corrected_command_deg",
        "servo_deg",
        "arm_deg",
    ] {
        assert_eq!(v[k].as_array().unwrap().len(), 5001, "{k}");
    }
    // The library's own numbers for the paper's Fig. 4.
    let s = Scenario::paper_default();
    let r = flexarm::run::simulate(&s).unwrap().into_response();
    let m = flexarm::run::metrics(&r, &s).unwrap();
    assert_eq!(
        v["metrics"]["velocity_lag_deg"].as_f64(),
        m.velocity_lag_deg
    );
    let (got, want) = (
        v["arm_deg"][5000].as_f64().unwrap(),
        r.arm_rad()[5000].to_degrees(),
    );
    assert!((got - want).abs() <= 1e-13 * want.abs(), "{got} vs {want}");
}

#[tokio::test]
async fn json_and_toml_give_the_same_answer() {
    let toml = "[arm]\nmass_kg = 0.5\n[feedback]\nscheme = \"double_lead\"\nlead_s = 0.25\n";
    let json =
        r#"{"arm": {"mass_kg": 0.5}, "feedback": {"scheme": "double_lead", "lead_s": 0.25}}"#;
    let (a, x) = post("/api/simulate", Some("application/toml"), toml).await;
    let (b, y) = post("/api/simulate", Some("application/json"), json).await;
    assert_eq!((a, b), (StatusCode::OK, StatusCode::OK));
    assert_eq!(x["metrics"], y["metrics"]);
    assert_eq!(x["arm_deg"], y["arm_deg"]);
}

#[tokio::test]
async fn analyze_is_the_cli_s_json_object() {
    let (status, v) = post("/api/analyze", Some("application/toml"), FIG11).await;
    assert_eq!(status, StatusCode::OK, "{v}");
    let s = Scenario::from_toml_str(FIG11, "fig11").unwrap();
    let want = flexarm::json::scenario_analysis(&s).unwrap();
    // Through the same text (serde_json's parse of a float is not always the nearest double).
    let want: Value = serde_json::from_str(&want.to_string()).unwrap();
    assert_eq!(v, want);
    // The paper: least phase about −148 deg at 8.3 rad/s for Fig. 11's loop.
    assert!((v["min_phase_deg"].as_f64().unwrap() + 148.0).abs() < 2.0);
}

#[tokio::test]
async fn analyze_without_feedback_says_what_it_needs() {
    let (status, v) = post("/api/analyze", None, "").await;
    assert_eq!(status, StatusCode::OK, "{v}");
    assert!(v["loop_analysis"].is_null());
    assert_eq!(v["stability"]["verdict"], "stable");
    assert_eq!(
        v["stability"]["closed_loop_poles"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    assert!(v["note"].as_str().unwrap().contains("[feedback]"));
    assert!(v["params"]["zeta_d"].as_f64().unwrap() > 3.0);
}

#[tokio::test]
async fn a_bad_toml_scenario_is_400_with_key_line_and_column() {
    let text = "name = \"bad\"\n[arm]\nmass_kg = -0.6\n";
    let (status, v) = post("/api/simulate", Some("application/toml"), text).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert_eq!(v["key"], "arm.mass_kg");
    assert_eq!(
        (v["line"].as_u64(), v["column"].as_u64()),
        (Some(3), Some(11))
    );
    assert!(v["error"].as_str().unwrap().contains("positive"), "{v}");
    // An unknown key, with the parser's hint.
    let (status, v) = post("/api/analyze", None, "[arm]\nmas_kg = 0.6\n").await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert_eq!(v["key"], "arm.mas_kg");
    assert_eq!(
        (v["line"].as_u64(), v["column"].as_u64()),
        (Some(2), Some(1))
    );
    assert!(v["help"].as_str().unwrap().contains("mass_kg"), "{v}");
    // A TOML syntax error is located too.
    let (status, v) = post("/api/design", None, "[arm\n").await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert_eq!(v["line"].as_u64(), Some(1));
}

#[tokio::test]
async fn a_bad_json_scenario_is_400_naming_the_key() {
    let (status, v) = post(
        "/api/design",
        Some("application/json"),
        r#"{"feedback": {"scheme": "double_lead", "lead_s": -1}}"#,
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert_eq!(v["key"], "feedback.lead_s");
    assert!(v["line"].is_null());
    let (status, v) = post("/api/design", Some("application/json"), "{\"arm\": ").await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(v["error"].as_str().unwrap().starts_with("invalid JSON"));
    let (status, _) = post("/api/design", Some("image/png"), "x").await;
    assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    let (status, v) = post("/api/design", None, "name = \"\u{0}\"").await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{v}");
}

#[tokio::test]
async fn a_body_over_the_cap_is_413() {
    let limits = Limits {
        max_body_bytes: 1000,
        ..Limits::default()
    };
    let body = format!("# {}\n", "x".repeat(2000));
    let (status, v) = call(app(limits), "/api/simulate", None, &body).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE, "{v}");
    assert!(v["error"].as_str().unwrap().contains("1000 bytes"));
    // The default cap is 1 MB.
    let body = format!("# {}\n", "x".repeat(1 << 20));
    let (status, _) = post("/api/simulate", None, &body).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE);
}

#[tokio::test]
async fn a_run_longer_than_the_cap_is_refused_at_its_key() {
    let text = "[simulation]\nduration_s = 1000.0\nstep_s = 0.001\n";
    let (status, v) = post("/api/simulate", None, text).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert_eq!(v["key"], "simulation.duration_s");
    // 10⁶ ticks: within the library's 2·10⁶, beyond this server's 2·10⁵.
    let text = "[simulation]\nduration_s = 100.0\n[hardware]\nsample_rate_hz = 1e4\n";
    let (status, v) = post("/api/simulate", None, text).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert_eq!(v["key"], "simulation.duration_s", "{v}");
}

#[tokio::test]
async fn a_run_past_the_timeout_is_503_and_the_server_still_answers() {
    let limits = Limits {
        timeout: Duration::from_millis(1),
        max_concurrent_runs: 1,
        ..Limits::default()
    };
    let a = app(limits);
    // The paper's 5000 steps, their metrics and figures take far longer than 1 ms.
    let (status, v) = call(a.clone(), "/api/design", None, "").await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{v}");
    assert!(v["error"].as_str().unwrap().contains("did not finish"));
    // The page and the limits still answer at once (they need no worker).
    let res = a
        .clone()
        .oneshot(Request::get("/api/limits").body(Body::empty()).unwrap())
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::OK);
    // And once the cancelled run's permit is back, a run within the limits is served again.
    let limits = Limits {
        timeout: Duration::from_secs(30),
        max_concurrent_runs: 1,
        ..Limits::default()
    };
    let (status, _) = call(app(limits), "/api/design", None, "").await;
    assert_eq!(status, StatusCode::OK);
}

#[tokio::test]
async fn waiting_for_a_busy_worker_past_the_timeout_is_503() {
    let limits = Limits {
        timeout: Duration::from_millis(200),
        max_concurrent_runs: 1,
        ..Limits::default()
    };
    let a = app(limits);
    // The P-D forward loop (its analysis, Bode diagram and figures) over 199 000 steps: seconds
    // in the (unoptimised) test build, even on an idle machine. (60 000 steps of the servo loop
    // were seen to finish inside the 250 ms this test needs on an idle CI machine.)
    let long = "[feedback]\nscheme = \"pd_forward\"\n[simulation]\nduration_s = 199.0\n";
    let slow = tokio::spawn(call(a.clone(), "/api/design", None, long));
    tokio::time::sleep(Duration::from_millis(50)).await;
    // The second waits for the worker the first holds. Since runs are cancelled at their
    // deadline (issue 23), the first gives its worker back at 200 ms, before the second's
    // deadline (250 ms): a short second run could then still finish in time, so it is long too.
    // Waiting or running, it is answered 503 at its own deadline.
    let (status, v) = call(a.clone(), "/api/design", None, long).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE);
    assert!(
        v["error"].as_str().unwrap().contains("did not finish"),
        "{v}"
    );
    let (status, _) = slow.await.unwrap();
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE);
}

#[tokio::test]
async fn design_has_verdict_metrics_and_figures() {
    let (status, v) = post("/api/design", Some("application/toml"), FIG11).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(v["stability"]["verdict"], "stable");
    for f in ["response_svg", "bode_svg", "poles_svg"] {
        assert!(v["figures"][f].as_str().unwrap().starts_with("<svg"), "{f}");
    }
    assert!(v["analysis"]["phase_margins_deg"].is_array());
    // Without the lead (a = 0: unity tip feedback, critical gain about 1.6 1/s) the loop at
    // G = 3.4 1/s is unstable: the verdict turns and nothing is blank.
    assert!(v["stability"]["critical_gain_per_s"].is_null());
    let text = FIG11.replace("lead_s = 0.2", "lead_s = 0.0");
    let (status, v) = post("/api/design", None, &text).await;
    assert_eq!(status, StatusCode::OK, "{v}");
    assert_eq!(v["stability"]["verdict"], "unstable");
    assert!(v["metrics"].is_null());
    // Simulated for a bounded time and drawn diverging, flagged (issue 28).
    assert!(v["figures"]["response_svg"]
        .as_str()
        .unwrap()
        .contains("UNSTABLE, diverging: simulated for"));
}

#[tokio::test]
async fn toml_download_is_accepted_by_the_parser() {
    let json = r#"{"name": "from the page", "arm": {"beam": {"payload_kg": 0.3}}, "hardware": {"sample_rate_hz": 200, "adc_bits": 12}, "feedback": {"scheme": "pd_forward", "pd_s": 0.2, "pd2_s2": 0.04}}"#;
    let res = app(Limits::default())
        .oneshot(
            Request::post("/api/toml")
                .header(header::CONTENT_TYPE, "application/json")
                .body(Body::from(json))
                .unwrap(),
        )
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::OK);
    let text =
        String::from_utf8(res.into_body().collect().await.unwrap().to_bytes().to_vec()).unwrap();
    let s = Scenario::from_toml_str(&text, "download.toml").unwrap();
    assert_eq!(s.name(), "from the page");
    assert_eq!(s.hardware().unwrap().adc_bits, Some(12));
    assert!(s.beam().is_some());
}

/// Issue 15: a design that uses the page's new controls — a custom compensator, a custom
/// shaper, a designed shaper on a given frequency with its tolerance, the `[hardware]` keys of
/// the converters, noise, drive and controller — downloads as TOML that the parser (what
/// `flexarm simulate` reads it with) accepts unchanged and that runs to the API's answer.
#[tokio::test]
async fn toml_download_of_the_new_controls_is_accepted_and_runs_the_same() {
    let designs = [
        r#"{"name": "custom loop", "feedback": {"scheme": "custom", "forward_num": [1], "forward_den": [1], "feedback_num": [1, 0.4, 0.04], "feedback_den": [1]},
            "shaper": {"type": "custom", "amplitudes": [0.5, 0.5], "times_s": [0, 0.42], "allow_negative": false},
            "hardware": {"sample_rate_hz": 500, "discretization": "matched", "match_rad_s": 2.0, "hub_range_deg": 90, "deflection_noise_deg": 0.01, "seed": 7, "velocity_estimate": "leaky", "velocity_corner_rad_s": 0.3, "stop_rate_deg_s2": 400}}"#,
        r#"{"name": "shaped servo", "shaper": {"type": "ei", "frequency_hz": 1.1, "damping_ratio": 0.02, "vibration_tolerance": 0.1},
            "hardware": {"adc_bits": 12, "velocity_limit_deg_s": 120, "backlash_deg": 0.1, "coulomb_friction_deg_s": 0.5, "static_friction_deg_s": 1.0, "substep_s": 1e-4, "accel_range_deg_s2": 2000, "dac_position_range_deg": 90, "accel_bias_deg_s2": 1.0}}"#,
        r#"{"name": "P-D board", "feedback": {"scheme": "pd_forward"}, "shaper": {"type": "zvd", "design": "closed_loop"},
            "hardware": {"derivative_filter_rad_s": 80, "dac_velocity_range_deg_s": 150, "hub_noise_deg": 0.02, "accel_noise_deg_s2": 2.0}}"#,
    ];
    for json in designs {
        let (status, v) = post("/api/toml", Some("application/json"), json).await;
        assert_eq!(status, StatusCode::OK, "{json}: {v}");
        let text = v.as_str().unwrap().to_string();
        let s = Scenario::from_toml_str(&text, "download.toml")
            .unwrap_or_else(|e| panic!("refused: {e}\n{text}"));
        assert!(
            s.hardware().is_some() && text.contains("[shaper]"),
            "{text}"
        );
        let (status, sim) = post("/api/simulate", Some("application/json"), json).await;
        assert_eq!(status, StatusCode::OK, "{json}: {sim}");
        let r = flexarm::run::simulate(&s).unwrap().into_response();
        let m = flexarm::run::metrics(&r, &s).unwrap();
        // The same run: every metric equal up to the JSON round trip (serde_json's default
        // float parser may be one unit in the last place off, without `float_roundtrip`).
        let want = serde_json::to_value(m).unwrap();
        for (k, w) in want.as_object().unwrap() {
            let g = &sim["metrics"][k];
            match (g.as_f64(), w.as_f64()) {
                (Some(g), Some(w)) => assert!((g - w).abs() <= 1e-12 * w.abs(), "{k}: {g} vs {w}"),
                _ => assert_eq!(g, w, "{k}"),
            }
        }
    }
}

/// Issue 15: the new controls' keys are refused with the located 400 beside their control.
#[tokio::test]
async fn the_new_controls_bad_values_are_located_400s() {
    for (json, key) in [
        (
            r#"{"hardware": {"backlash_deg": -1}}"#,
            "hardware.backlash_deg",
        ),
        (
            r#"{"hardware": {"velocity_estimate": "kalman"}}"#,
            "hardware.velocity_estimate",
        ),
        (
            r#"{"hardware": {"discretization": "zoh", "prewarp_rad_s": 5}, "feedback": {"scheme": "custom"}}"#,
            "hardware.prewarp_rad_s",
        ),
        (
            r#"{"feedback": {"scheme": "custom", "forward_den": [0]}}"#,
            "feedback.forward_den",
        ),
        (
            r#"{"feedback": {"scheme": "custom", "feedback_num": "1, x"}}"#,
            "feedback.feedback_num",
        ),
        (
            r#"{"shaper": {"type": "custom", "amplitudes": [0.5, 0.6], "times_s": [0, 0.4]}}"#,
            "shaper.amplitudes",
        ),
        (
            r#"{"shaper": {"type": "zvd", "vibration_tolerance": 0.1}}"#,
            "shaper.vibration_tolerance",
        ),
        (
            r#"{"shaper": {"type": "zv", "design": "closed_loop", "frequency_hz": 1.0}}"#,
            "shaper.",
        ),
    ] {
        let (status, v) = post("/api/design", Some("application/json"), json).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{json}: {v}");
        let got = v["key"].as_str().unwrap_or_default();
        assert!(got.starts_with(key), "{json}: key {got}, want {key}: {v}");
        assert!(v["error"].as_str().is_some_and(|e| !e.is_empty()));
        assert!(v.as_object().unwrap().contains_key("line"));
        assert!(v.as_object().unwrap().contains_key("column"));
    }
}

#[tokio::test]
async fn the_page_and_its_assets_are_served() {
    for (path, ct) in [
        ("/", "text/html"),
        ("/app.js", "text/javascript"),
        ("/style.css", "text/css"),
    ] {
        let res = app(Limits::default())
            .oneshot(Request::get(path).body(Body::empty()).unwrap())
            .await
            .unwrap();
        assert_eq!(res.status(), StatusCode::OK, "{path}");
        let got = res.headers()[header::CONTENT_TYPE]
            .to_str()
            .unwrap()
            .to_string();
        assert!(got.starts_with(ct), "{path}: {got}");
        let body = res.into_body().collect().await.unwrap().to_bytes();
        // Offline: nothing is fetched from elsewhere.
        let text = String::from_utf8_lossy(&body);
        assert!(
            !text.contains("http://") && !text.contains("https://"),
            "{path}"
        );
    }
    let res = app(Limits::default())
        .oneshot(Request::get("/nope").body(Body::empty()).unwrap())
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::NOT_FOUND);
}

/// Every shipped scenario, and each cut off in the middle (mostly a TOML or scenario error),
/// is answered by `/api/design` without a server error: 200 with a verdict, or a located 4xx.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_example_and_its_broken_half_is_answered_without_a_server_error() {
    let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples"));
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15);
    // The time limit is not what this test is about: a debug build on a loaded 2-core machine
    // takes seconds for the sampled P-D forward board (hw-pd-forward-12bit.toml), and a 503
    // there would hide nothing but hide the server errors this looks for.
    let generous = || {
        app(Limits {
            timeout: std::time::Duration::from_secs(300),
            ..Limits::default()
        })
    };
    let post = |path: &'static str, ct: Option<&'static str>, body: String| {
        let a = generous();
        async move { call(a, path, ct, &body).await }
    };
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let (status, v) = post("/api/design", None, text.clone()).await;
        assert_eq!(status, StatusCode::OK, "{}: {v}", f.display());
        assert!(v["stability"]["verdict"].is_string());
        let cut = text.char_indices().nth(text.chars().count() / 2).unwrap().0;
        let (status, v) = post("/api/design", None, text[..cut].to_string()).await;
        assert!(
            status == StatusCode::OK || status.is_client_error(),
            "{} cut at {cut}: {status} {v}",
            f.display()
        );
        if status.is_client_error() {
            assert!(v["error"].is_string(), "{v}");
        }
    }
}

/// Issue 12: the page's loop analysis runs through the beam's modes: the double lead on the
/// beam in 3 modes is analysed (unstable, critical gain near 0.067 1/s, a Bode diagram), not
/// refused.
#[tokio::test]
async fn design_analyses_tip_feedback_through_the_beams_modes() {
    let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples"));
    let text = std::fs::read_to_string(dir.join("beam-fig11-double-lead.toml"))
        .unwrap()
        .replace("modes = 1", "modes = 3");
    // Seconds in the test build on a loaded machine (the abuse test runs beside it): the
    // time limit is not what this test is about.
    let generous = Limits {
        timeout: Duration::from_secs(300),
        ..Limits::default()
    };
    let (status, v) = call(app(generous), "/api/design", None, &text).await;
    assert_eq!(status, StatusCode::OK, "{v}");
    assert_eq!(v["analysis"]["modes"], 3, "{}", v["analysis_note"]);
    assert_eq!(v["analysis"]["verdict"], "unstable");
    let g = v["analysis"]["critical_gain_per_s"].as_f64().unwrap();
    assert!((g - 0.0672).abs() < 1e-3, "{g}");
    assert!(v["figures"]["bode_svg"].is_string());
}

/// Issue 15: the root locus is on the page for tip feedback (with the scenario's G marked and
/// the library's imaginary-axis crossings labelled) and for the servo loop; it moves with G.
#[tokio::test]
async fn design_draws_the_root_locus_with_g_and_the_crossings() {
    // Fig. 10's unity tip feedback: one crossing, at the critical gain (about 1.6 1/s).
    let text = "[command]\nprofile = \"ramp\"\nduration_s = 1.5\n[feedback]\nscheme = \"none\"\n";
    let (status, v) = post("/api/design", None, text).await;
    assert_eq!(status, StatusCode::OK, "{v}");
    let svg = v["figures"]["root_locus_svg"].as_str().unwrap();
    assert!(v["root_locus_note"].is_null());
    assert!(svg.starts_with("<svg") && svg.contains("Root locus against G"));
    assert!(svg.contains("G = 3.4 1/s"), "the design gain is marked");
    let s = Scenario::from_toml_str(text, "t.toml").unwrap();
    let ol = flexarm::run::open_loop(&s).unwrap();
    let rl = flexarm::freq::root_locus(&ol.per_unit_gain().unwrap(), ol.gain_per_s);
    assert!(!rl.crossings.is_empty());
    for c in &rl.crossings {
        let w = c.omega_rad_s.unwrap();
        let label = format!("G = {:.4} 1/s, ±{w:.3}j", c.gain_per_s);
        assert!(svg.contains(&label), "{label}");
    }
    // Another G: another mark, the same crossings.
    let (_, v2) = post(
        "/api/design",
        None,
        &format!("[servo]\ngain_per_s = 1.2\n{text}"),
    )
    .await;
    let svg2 = v2["figures"]["root_locus_svg"].as_str().unwrap();
    assert!(svg2.contains("G = 1.2 1/s") && !svg2.contains("G = 3.4 1/s"));
    // The servo loop (no [feedback]) has its locus too.
    let (_, v3) = post("/api/design", None, "").await;
    let svg3 = v3["figures"]["root_locus_svg"].as_str().unwrap();
    assert!(svg3.contains("servo position loop") && svg3.contains("G = 3.4 1/s"));
}

/// Issue 23 §3: every error is the documented JSON `{error, key, line, column}` — a wrong
/// method (405) and an unknown path (404) too.
#[tokio::test]
async fn a_wrong_method_is_a_json_405() {
    let res = app(Limits::default())
        .oneshot(Request::get("/api/simulate").body(Body::empty()).unwrap())
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::METHOD_NOT_ALLOWED);
    assert!(res.headers().contains_key(header::ALLOW));
    let bytes = res.into_body().collect().await.unwrap().to_bytes();
    let v: Value = serde_json::from_slice(&bytes).unwrap();
    assert!(
        v["error"].as_str().unwrap().contains("GET /api/simulate"),
        "{v}"
    );
    for k in ["key", "line", "column"] {
        assert!(v.as_object().unwrap().contains_key(k), "{v}");
    }
    let (status, v) = post("/api/limits", None, "").await;
    assert_eq!(status, StatusCode::METHOD_NOT_ALLOWED, "{v}");
    assert!(v["error"].is_string());
}

/// A JSON body with a key given twice is refused like TOML's, named and located (JSON
/// alone keeps the last value silently).
#[tokio::test]
async fn a_json_key_given_twice_is_refused_like_toml() {
    let json = "{\"arm\": {\"mass_kg\": 0.5,\n \"mass_kg\": 0.7}}";
    let (status, v) = post("/api/simulate", Some("application/json"), json).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{v}");
    assert_eq!(v["key"], "arm.mass_kg");
    assert!(v["error"].as_str().unwrap().contains("twice"), "{v}");
    assert_eq!(v["line"], 2);
    assert!(v["column"].as_u64().unwrap() >= 1);
    let toml = "[arm]\nmass_kg = 0.5\nmass_kg = 0.7\n";
    let (status, v) = post("/api/simulate", Some("application/toml"), toml).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{v}");
    // Nested in an array too.
    let json = r#"{"command": {"table": [{"a": 1, "a": 2}]}}"#;
    let (status, v) = post("/api/simulate", Some("application/json"), json).await;
    assert_eq!(
        (status, &v["key"]),
        (StatusCode::BAD_REQUEST, &Value::from("command.table[0].a")),
        "{v}"
    );
}

/// Columns are 1-based everywhere: a JSON body that ends at the start of a line is column 1
/// there (serde_json says 0).
#[tokio::test]
async fn json_columns_are_one_based() {
    let (status, v) = post("/api/simulate", Some("application/json"), "{\"arm\": 1,\n").await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{v}");
    assert_eq!(
        (v["line"].as_u64(), v["column"].as_u64()),
        (Some(2), Some(1)),
        "{v}"
    );
}

/// An answer over the server's cap is refused at the run's length, not sent.
#[tokio::test]
async fn an_answer_over_the_cap_is_refused_at_its_key() {
    let limits = Limits {
        max_response_bytes: 100_000,
        ..Limits::default()
    };
    let (status, v) = call(app(limits), "/api/simulate", None, "").await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{v}");
    assert_eq!(v["key"], "simulation.duration_s");
    assert!(
        v["error"].as_str().unwrap().contains("at most 100000"),
        "{v}"
    );
}
