//! The page in a real browser: Debian's Chromium driven over WebDriver (chromedriver, through
//! fantoccini). It loads the page on Fig. 11's scenario, moves the gain and lead sliders with
//! the keyboard, and checks that the verdict and the metrics the page shows are what the API
//! answers for the very design the page holds; drops a bad scenario file and finds the
//! located error beside its control; takes the scenario TOML the download button saves and
//! parses and simulates it as `flexarm simulate` does; takes a screenshot.
//!
//! Without `/usr/bin/chromium` and `/usr/bin/chromedriver` (or `FLEXARM_CHROMIUM`,
//! `FLEXARM_CHROMEDRIVER`) the test is skipped with a loud message — unless
//! `FLEXARM_REQUIRE_BROWSER=1` (CI sets it), then it fails. `FLEXARM_SCREENSHOT=PATH` saves
//! the screenshot there (docs/serve/screenshot.png is made so).

use axum::body::Body;
use axum::http::{header, Request, StatusCode};
use fantoccini::key::Key;
use fantoccini::{Client, ClientBuilder, Locator};
use flexarm_serve::{AppState, Limits};
use http_body_util::BodyExt;
use serde_json::{json, Value};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tower::ServiceExt;

const FIG11: &str = include_str!("../../../../examples/fig11-double-lead.toml");

fn tool(env: &str, default: &str) -> Option<PathBuf> {
    let p = std::env::var_os(env).map_or_else(|| PathBuf::from(default), PathBuf::from);
    p.is_file().then_some(p)
}

/// chromedriver, stopped when dropped (it stops its Chromium with the session).
struct Driver(Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// The API's answer to `body` (JSON), through a router with the server's own state.
pub(crate) async fn api(state: &AppState, path: &str, body: &Value) -> (StatusCode, Value) {
    let res = flexarm_serve::router(state.clone())
        .oneshot(
            Request::post(path)
                .header(header::CONTENT_TYPE, "application/json")
                .body(Body::from(body.to_string()))
                .unwrap(),
        )
        .await
        .unwrap();
    let status = res.status();
    let bytes = res.into_body().collect().await.unwrap().to_bytes();
    (status, serde_json::from_slice(&bytes).unwrap())
}

/// `a == b` with every number compared as an `f64` (JavaScript writes `45.0` as `45`).
pub(crate) fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same(x, y))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

pub(crate) async fn wait_idle(c: &Client) {
    let start = Instant::now();
    loop {
        let idle = c
            .execute("return window.flexarm && window.flexarm.idle();", vec![])
            .await
            .unwrap();
        if idle == json!(true) {
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the page did not settle in 60 s"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

pub(crate) async fn page_doc(c: &Client) -> Value {
    c.execute("return window.flexarm.document();", vec![])
        .await
        .unwrap()
}

pub(crate) async fn text(c: &Client, css: &str) -> String {
    c.find(Locator::Css(css))
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// Checks that what the page shows is the API's answer for the design the page holds.
async fn page_matches_api(c: &Client, state: &AppState) -> Value {
    let doc = page_doc(c).await;
    let (status, want) = api(state, "/api/design", &doc).await;
    assert_eq!(status, StatusCode::OK, "{want}");
    let verdict = c
        .find(Locator::Id("verdict"))
        .await
        .unwrap()
        .attr("data-verdict")
        .await
        .unwrap();
    assert_eq!(verdict.as_deref(), want["stability"]["verdict"].as_str());
    let shown = c
        .execute("return window.flexarm.state.last.answer;", vec![])
        .await
        .unwrap();
    assert!(
        same(&shown["metrics"], &want["metrics"]),
        "page and API differ for {doc}: {} vs {}",
        shown["metrics"],
        want["metrics"]
    );
    assert!(same(&shown["stability"], &want["stability"]));
    // The figures the page drew are the API's for the same design (the response, the root
    // locus), and they are in the document.
    for f in ["response_svg", "root_locus_svg"] {
        assert_eq!(
            shown["figures"][f], want["figures"][f],
            "{f} differs for {doc}"
        );
    }
    if let Some(title) = want["scenario"].as_str() {
        let drawn = c
            .find(Locator::Css("#fig-response svg"))
            .await
            .unwrap()
            .html(false)
            .await
            .unwrap();
        assert!(
            drawn.contains(&escape(title)),
            "no response figure of {title}"
        );
    }
    if let Some(v) = want["metrics"]["overshoot_deg"].as_f64() {
        let cell = text(c, "#metrics tr[data-key=overshoot_deg] td.v").await;
        assert_eq!(cell, format!("{v:.4} deg"));
    }
    if let Some(pm) = want["analysis"]["phase_margins_deg"][0].as_f64() {
        let cell = text(c, "#margins tr[data-key=phase_margins_deg] td.v").await;
        assert!(cell.starts_with(&format!("{pm:.2}")), "{cell} vs {pm}");
    }
    let banner = text(c, "#verdict").await;
    assert!(banner.starts_with(
        &want["stability"]["verdict"]
            .as_str()
            .unwrap()
            .to_uppercase()
    ));
    want
}

/// `text` as it appears in SVG text (`&`, `<`, `>` escaped).
pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The root-locus view's SVG as the page shows it.
async fn root_locus_view(c: &Client) -> Result<String, String> {
    c.find(Locator::Css("#fig-rootlocus svg"))
        .await
        .map_err(|e| format!("no root-locus view: {e}"))?
        .html(false)
        .await
        .map_err(|e| e.to_string())
}

pub(crate) async fn slider(c: &Client, key: &str) -> fantoccini::elements::Element {
    c.find(Locator::Css(&format!(
        ".ctl[data-key=\"{key}\"] input[type=range]"
    )))
    .await
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_designer_in_chromium() {
    let required = std::env::var("FLEXARM_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    let (Some(chromium), Some(chromedriver)) = (
        tool("FLEXARM_CHROMIUM", "/usr/bin/chromium"),
        tool("FLEXARM_CHROMEDRIVER", "/usr/bin/chromedriver"),
    ) else {
        assert!(
            !required,
            "FLEXARM_REQUIRE_BROWSER=1 but Chromium or chromedriver is missing \
             (apt-get install -y chromium chromium-driver)"
        );
        eprintln!(
            "\n!!!!!!!! SKIPPED the browser test: /usr/bin/chromium or /usr/bin/chromedriver \
             is missing (apt-get install -y chromium chromium-driver; CI sets \
             FLEXARM_REQUIRE_BROWSER=1 to make this a failure) !!!!!!!!\n"
        );
        return;
    };

    // The server, on a free loopback port.
    let state = AppState::new(Limits::default(), FIG11);
    let (tx, rx) = tokio::sync::oneshot::channel();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(flexarm_serve::serve(
        "127.0.0.1:0".parse().unwrap(),
        state.clone(),
        move |a| {
            let _ = tx.send(a);
        },
        async move {
            let _ = stop_rx.await;
        },
    ));
    let addr = rx.await.expect("the server binds");

    // chromedriver and a session with a fresh profile.
    let port = free_port();
    let _driver = Driver(
        Command::new(&chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver"),
    );
    let profile =
        std::env::temp_dir().join(format!("flexarm-serve-chromium-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&profile);
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": chromium,
            "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--disable-dev-shm-usage", "--window-size=1400,2300",
                format!("--user-data-dir={}", profile.display()),
            ],
        }),
    );
    let connector = hyper_util::client::legacy::connect::HttpConnector::new();
    let start = Instant::now();
    let c = loop {
        match ClientBuilder::new(connector.clone())
            .capabilities(caps.clone())
            .connect(&format!("http://127.0.0.1:{port}"))
            .await
        {
            Ok(c) => break c,
            Err(e) => {
                assert!(
                    start.elapsed() < Duration::from_secs(30),
                    "no WebDriver session: {e}"
                );
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
        }
    };

    let result = drive(&c, &state, &format!("http://{addr}/")).await;
    let _ = c.close().await;
    let _ = stop_tx.send(());
    let _ = server.await;
    let _ = std::fs::remove_dir_all(&profile);
    result.unwrap();
}

async fn drive(c: &Client, state: &AppState, url: &str) -> Result<(), String> {
    c.goto(url).await.map_err(|e| e.to_string())?;
    wait_idle(c).await;
    let first = page_matches_api(c, state).await;
    assert_eq!(first["stability"]["verdict"], "stable");
    assert_eq!(
        text(c, "#scenario-name").await,
        "Tip feedback, double lead a = 0.2 s (Fig. 11)"
    );

    // The root-locus view: Fig. 11's locus with its G marked.
    let locus = root_locus_view(c).await?;
    assert!(
        locus.contains("Root locus against G") && locus.contains("G = 3.4 1/s"),
        "the root locus does not mark G = 3.4 1/s"
    );

    // The gain slider: ten steps right (each key press is one input event: a drag's worth of
    // requests, coalesced).
    let g = slider(c, "servo.gain_per_s").await;
    g.click().await.map_err(|e| e.to_string())?;
    let right: String = std::iter::repeat_n(char::from(Key::Right), 40).collect();
    g.send_keys(&right).await.map_err(|e| e.to_string())?;
    wait_idle(c).await;
    let doc = page_doc(c).await;
    let gain = doc["servo"]["gain_per_s"]
        .as_f64()
        .expect("the slider set G");
    assert!(gain > 3.4, "G = {gain}");
    let moved = page_matches_api(c, state).await;
    assert!(
        !same(&moved["metrics"], &first["metrics"]),
        "the response did not change"
    );
    let sent = c
        .execute("return window.flexarm.state.seq;", vec![])
        .await
        .unwrap();
    eprintln!("40 slider steps sent {sent} requests");
    // The root locus moved its mark to the new G (and page_matches_api checked it is the API's).
    let locus = root_locus_view(c).await?;
    assert!(
        locus.contains(&format!("G = {gain} 1/s")) && !locus.contains("G = 3.4 1/s"),
        "the root locus does not mark G = {gain} 1/s"
    );

    // The lead slider to 0: unity tip feedback at G > 1.6 1/s is unstable.
    let a = slider(c, "feedback.lead_s").await;
    a.click().await.map_err(|e| e.to_string())?;
    a.send_keys(&char::from(Key::Home).to_string())
        .await
        .map_err(|e| e.to_string())?;
    wait_idle(c).await;
    assert_eq!(page_doc(c).await["feedback"]["lead_s"].as_f64(), Some(0.0));
    let unstable = page_matches_api(c, state).await;
    assert_eq!(unstable["stability"]["verdict"], "unstable");
    let cls = c
        .find(Locator::Id("verdict"))
        .await
        .unwrap()
        .attr("class")
        .await
        .unwrap()
        .unwrap_or_default();
    assert!(cls.contains("unstable"), "{cls}");
    let svg = c
        .find(Locator::Css("#fig-response svg"))
        .await
        .map_err(|e| format!("no response figure for the unstable design: {e}"))?;
    // Simulated for a bounded time and drawn diverging, flagged in its title.
    assert!(svg
        .html(false)
        .await
        .unwrap()
        .contains("UNSTABLE, diverging: simulated for"));
    // Back up to a stable lead.
    a.send_keys(&std::iter::repeat_n(char::from(Key::Right), 300).collect::<String>())
        .await
        .map_err(|e| e.to_string())?;
    wait_idle(c).await;
    let unshaped = page_matches_api(c, state).await;
    assert_eq!(unshaped["stability"]["verdict"], "stable");

    // A ZVD shaper: the response changes, to the API's for the same design.
    let sel = c
        .find(Locator::Css("select[name=\"shaper.type\"]"))
        .await
        .map_err(|e| e.to_string())?;
    sel.select_by_value("zvd")
        .await
        .map_err(|e| e.to_string())?;
    wait_idle(c).await;
    assert_eq!(page_doc(c).await["shaper"], json!({"type": "zvd"}));
    let shaped = page_matches_api(c, state).await;
    assert!(!same(&shaped["metrics"], &unshaped["metrics"]));
    assert_ne!(
        shaped["figures"]["response_svg"],
        unshaped["figures"]["response_svg"]
    );
    // Designed on a given frequency: the f control appears and edits `shaper.frequency_hz`.
    c.find(Locator::Css("select[name=\"shaper.point\"]"))
        .await
        .map_err(|e| e.to_string())?
        .select_by_value("given")
        .await
        .map_err(|e| e.to_string())?;
    wait_idle(c).await;
    let f = c
        .find(Locator::Css(
            ".ctl[data-key=\"shaper.frequency_hz\"] input[type=text]",
        ))
        .await
        .map_err(|e| format!("no shaper frequency control: {e}"))?;
    f.clear().await.map_err(|e| e.to_string())?;
    f.send_keys(&format!("0.95{}", char::from(Key::Enter)))
        .await
        .map_err(|e| e.to_string())?;
    c.execute(
        "document.querySelector('.ctl[data-key=\"shaper.frequency_hz\"] input[type=text]').dispatchEvent(new Event('change'));",
        vec![],
    )
    .await
    .map_err(|e| e.to_string())?;
    wait_idle(c).await;
    assert_eq!(
        page_doc(c).await["shaper"],
        json!({"type": "zvd", "frequency_hz": 0.95})
    );
    let back = page_matches_api(c, state).await;
    assert!(!same(&back["metrics"], &shaped["metrics"]));

    // The TOML the download button saves: the same function, parsed and simulated as
    // `flexarm simulate` does (load::scenario = Scenario::from_toml_str).
    let toml = c
        .execute_async(
            "const done = arguments[arguments.length - 1];\
             window.flexarm.scenarioToml().then(done, (e) => done({error: e}));",
            vec![],
        )
        .await
        .map_err(|e| e.to_string())?;
    let toml = toml.as_str().ok_or(format!("no TOML: {toml}"))?.to_string();
    let s = flexarm::scenario::Scenario::from_toml_str(&toml, "downloaded.toml")
        .map_err(|e| format!("the downloaded TOML is refused: {e}\n{toml}"))?;
    assert_eq!(s.plant().servo.gain_per_s(), gain);
    assert!(toml.contains("[shaper]"), "{toml}");
    let r = flexarm::run::simulate(&s).map_err(|e| e.to_string())?;
    let m = flexarm::run::metrics(r.response(), &s).unwrap();
    // The same run; numbers equal up to the JSON round trip (serde_json's default float parser
    // can be one unit in the last place off).
    for (k, w) in json!(m).as_object().unwrap() {
        let g = &back["metrics"][k];
        match (g.as_f64(), w.as_f64()) {
            (Some(g), Some(w)) => assert!((g - w).abs() <= 1e-12 * w.abs(), "{k}: {g} vs {w}"),
            _ => assert_eq!(g, w, "{k}"),
        }
    }
    // And the CSV download has one row per sample.
    let csv = c
        .execute_async(
            "const done = arguments[arguments.length - 1];\
             window.flexarm.responseCsv().then(done, (e) => done({error: e}));",
            vec![],
        )
        .await
        .map_err(|e| e.to_string())?;
    let csv = csv.as_str().ok_or("no CSV")?;
    assert!(csv.starts_with("t_s,command_deg,corrected_command_deg,servo_deg,arm_deg\n"));
    assert_eq!(csv.lines().count(), 1 + r.response().len());

    // A screenshot of the design at work.
    let png = c.screenshot().await.map_err(|e| e.to_string())?;
    let out = std::env::var_os("FLEXARM_SCREENSHOT").map_or_else(
        || std::env::temp_dir().join("flexarm-serve-screenshot.png"),
        PathBuf::from,
    );
    std::fs::write(&out, &png).map_err(|e| e.to_string())?;
    eprintln!("screenshot: {}", out.display());

    // Drop a bad file: the located error appears beside the mass control.
    let bad = "name = \"bad\"\n[arm]\nmass_kg = -0.6\n";
    c.execute(
        "const dt = new DataTransfer();\
         dt.items.add(new File([arguments[0]], 'bad.toml', {type: 'text/plain'}));\
         document.body.dispatchEvent(new DragEvent('drop', {dataTransfer: dt, bubbles: true, cancelable: true}));",
        vec![json!(bad)],
    )
    .await
    .map_err(|e| e.to_string())?;
    let loaded = c
        .execute_async(
            "const done = arguments[arguments.length - 1];\
             (window.flexarm.lastLoad || Promise.resolve(null)).then(done);",
            vec![],
        )
        .await
        .map_err(|e| e.to_string())?;
    assert_eq!(loaded["ok"], json!(false), "{loaded}");
    let err = text(c, ".ctl[data-key=\"arm.mass_kg\"] .err").await;
    assert!(
        err.starts_with("bad.toml:3:11: `arm.mass_kg`") && err.contains("positive"),
        "{err}"
    );
    let value = c
        .find(Locator::Css(
            ".ctl[data-key=\"arm.mass_kg\"] input[type=text]",
        ))
        .await
        .unwrap()
        .prop("value")
        .await
        .unwrap();
    assert_eq!(value.as_deref(), Some("-0.6"));

    // A custom shaper whose amplitudes do not sum to 1: the server's located error is shown
    // beside the amplitudes' field.
    c.execute("window.flexarm.loadText('', 'empty.toml');", vec![])
        .await
        .map_err(|e| e.to_string())?;
    wait_idle(c).await;
    c.find(Locator::Css("select[name=\"shaper.type\"]"))
        .await
        .map_err(|e| e.to_string())?
        .select_by_value("custom")
        .await
        .map_err(|e| e.to_string())?;
    wait_idle(c).await;
    let amps = c
        .find(Locator::Css(
            ".ctl[data-key=\"shaper.amplitudes\"] input[type=text]",
        ))
        .await
        .map_err(|e| format!("no amplitudes field: {e}"))?;
    assert_eq!(
        amps.prop("value").await.unwrap().as_deref(),
        Some("0.5, 0.5")
    );
    amps.clear().await.map_err(|e| e.to_string())?;
    amps.send_keys("0.5, 0.6")
        .await
        .map_err(|e| e.to_string())?;
    c.execute(
        "document.querySelector('.ctl[data-key=\"shaper.amplitudes\"] input[type=text]').dispatchEvent(new Event('change'));",
        vec![],
    )
    .await
    .map_err(|e| e.to_string())?;
    wait_idle(c).await;
    let err = text(c, ".ctl[data-key=\"shaper.amplitudes\"] .err").await;
    let (status, want) = api(state, "/api/design", &page_doc(c).await).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert_eq!(want["key"], "shaper.amplitudes");
    assert!(
        err.contains(want["error"].as_str().unwrap()),
        "{err} vs {want}"
    );
    crate::teach::drive(c, state).await
}
