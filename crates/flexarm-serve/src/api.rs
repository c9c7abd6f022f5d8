//! The HTTP handlers: decode the body ([`crate::input`]), run the computation of
//! [`crate::design`] on a blocking thread under the server's permits and timeout ([`run`]),
//! answer JSON.

use crate::input::{self, ApiError, Parsed};
use crate::{design, AppState};
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::State;
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use flexarm::limits;
use serde_json::{json, Value};
use std::time::Instant;

const INDEX_HTML: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");
const STYLE_CSS: &str = include_str!("../assets/style.css");

fn asset(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

/// `GET /`: the page.
pub async fn index() -> Response {
    asset("text/html; charset=utf-8", INDEX_HTML)
}

/// `GET /app.js`.
pub async fn app_js() -> Response {
    asset("text/javascript; charset=utf-8", APP_JS)
}

/// `GET /style.css`.
pub async fn style_css() -> Response {
    asset("text/css; charset=utf-8", STYLE_CSS)
}

/// `GET /favicon.ico`: none (204, so the browser logs no failed request).
pub async fn favicon() -> StatusCode {
    StatusCode::NO_CONTENT
}

/// Any other path: 404 as JSON.
pub async fn not_found() -> ApiError {
    ApiError::new(StatusCode::NOT_FOUND, "no such endpoint")
}

/// `GET /api/initial`: the scenario the server was started with, as TOML text and as a tree.
pub async fn initial(State(st): State<AppState>) -> Json<Value> {
    Json(json!({
        "toml": &*st.initial_toml,
        "document": input::document_of_toml(&st.initial_toml).unwrap_or_else(|| json!({})),
    }))
}

/// `GET /api/limits`: the range of every key the page has a slider for, from
/// `flexarm::limits`, in the key's unit; and the server's own caps.
pub async fn limits(State(st): State<AppState>) -> Json<Value> {
    // The one table the parser enforces (`flexarm::limits::KEYS`).
    let mut m: serde_json::Map<String, Value> = limits::KEYS
        .iter()
        .map(|&(k, range)| {
            let v = match range {
                limits::KeyRange::Real(x) => json!([x.min, x.max]),
                limits::KeyRange::Integer(lo, hi) => json!([lo, hi]),
            };
            (k.to_string(), v)
        })
        .collect();
    m.insert(
        "server".into(),
        json!({
            "max_body_bytes": st.limits.max_body_bytes,
            "max_intervals": st.limits.max_intervals,
            "timeout_s": st.limits.timeout.as_secs_f64(),
        }),
    );
    Json(Value::Object(m))
}

/// Runs `f` on a blocking thread: waits for one of the server's permits, then computes; the
/// whole, waiting included, within the server's timeout. A run past the timeout is answered
/// 503 at once; its thread finishes in the background still holding its permit (a computation
/// cannot be interrupted), so at most `max_concurrent_runs` threads ever compute and the
/// server goes on answering.
///
/// # Errors
/// HTTP 503 when no permit frees in time or the run does not finish in time; HTTP 500 if the
/// computation panicked (an internal fault); `f`'s own error.
pub async fn run<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    let timeout = st.limits.timeout;
    let start = Instant::now();
    let too_long = || {
        ApiError::unavailable(format!(
            "the run did not finish within this server's {:.3} s: it was cancelled; try a \
             shorter run, or later if the server is busy",
            timeout.as_secs_f64()
        ))
    };
    let permit = tokio::time::timeout(timeout, st.permits.clone().acquire_owned())
        .await
        .map_err(|_| too_long())?
        .map_err(|_| ApiError::internal("the server is shutting down"))?;
    let task = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        f()
    });
    let left = timeout.saturating_sub(start.elapsed());
    match tokio::time::timeout(left, task).await {
        Err(_) => Err(too_long()),
        Ok(Err(join)) => Err(ApiError::internal(format!(
            "internal error: the computation failed ({join}); please report the scenario"
        ))),
        Ok(Ok(r)) => r,
    }
}

/// Decodes the body into a scenario within the limits; the TOML parse itself runs on a
/// blocking thread too (a 1 MB document is milliseconds of work).
async fn parsed(
    st: &AppState,
    headers: &HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Parsed, ApiError> {
    let body = body.map_err(|e| {
        let status = e.status();
        let msg = if status == StatusCode::PAYLOAD_TOO_LARGE {
            format!(
                "the request body is larger than this server's {} bytes",
                st.limits.max_body_bytes
            )
        } else {
            format!("cannot read the request body: {e}")
        };
        ApiError::new(status, msg)
    })?;
    let format = input::format(headers)?;
    let limits = st.limits.clone();
    run(st, move || {
        let p = input::scenario(format, &body)?;
        input::check_run_length(&p.scenario, &limits)?;
        Ok(p)
    })
    .await
}

/// `POST /api/simulate`: the response's columns and metrics ([`design::simulate`]).
pub async fn simulate(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Json<Value>, ApiError> {
    let p = parsed(&st, &headers, body).await?;
    run(&st, move || design::simulate(&p.scenario))
        .await
        .map(Json)
}

/// `POST /api/analyze`: the `analyze --json` object ([`design::analysis`]).
pub async fn analyze(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Json<Value>, ApiError> {
    let p = parsed(&st, &headers, body).await?;
    run(&st, move || design::analysis(&p.scenario))
        .await
        .map(Json)
}

/// `POST /api/design`: everything one slider move needs ([`design::design`]), with the time
/// the server spent (`server_ms`).
pub async fn design(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Json<Value>, ApiError> {
    let start = Instant::now();
    let p = parsed(&st, &headers, body).await?;
    let mut v = run(&st, move || design::design(&p.scenario)).await?;
    v["server_ms"] = json!(start.elapsed().as_secs_f64() * 1e3);
    Ok(Json(v))
}

/// `POST /api/toml`: the scenario as TOML text — validated, so what it answers `flexarm
/// simulate` accepts.
pub async fn toml(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let p = parsed(&st, &headers, body).await?;
    Ok((
        [
            (header::CONTENT_TYPE, "application/toml; charset=utf-8"),
            (
                header::CONTENT_DISPOSITION,
                "attachment; filename=\"scenario.toml\"",
            ),
        ],
        p.toml,
    )
        .into_response())
}

/// `POST /api/parse`: the scenario as a JSON tree (`{document}`), validated; for a scenario
/// file that fails, the located 400 with the tree when the TOML itself is valid.
pub async fn parse(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Json<Value>, ApiError> {
    let p = parsed(&st, &headers, body).await?;
    let doc = input::document_of_toml(&p.toml).unwrap_or_else(|| json!({}));
    Ok(Json(
        json!({ "scenario": p.scenario.name(), "document": doc }),
    ))
}
