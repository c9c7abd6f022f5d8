//! `flexarm serve`: the designer in the browser. An [axum] router over the library's run layer
//! (`flexarm::run`) and one embedded page (HTML, JS and CSS written by hand, no framework, no
//! CDN: the binary works offline).
//!
//! ```text
//!  browser ──POST /api/design (JSON scenario)──▶ decode ─▶ Scenario::from_toml_str ─▶ caps
//!     ▲                                                                           │
//!     │            { stability, metrics, analysis, figures (SVG) }                ▼
//!     └────────────────────────────── spawn_blocking (semaphore, timeout) ◀─ flexarm::run
//! ```
//!
//! Every scenario — TOML (`Content-Type: application/toml`) or JSON (the same schema) — goes
//! through the one parser, `flexarm::scenario::Scenario::from_toml_str`: JSON is written as
//! TOML text first, so the errors (key, message) are the CLI's. Bad input is HTTP 400 with
//! `{"error", "key", "line", "column"}`; a body over [`Limits::max_body_bytes`] is 413; a run
//! longer than [`Limits::max_intervals`] steps is 400 at `simulation.duration_s`; a run that
//! does not finish within [`Limits::timeout`] (or cannot start within it, every worker being
//! busy) is 503. At most [`Limits::max_concurrent_runs`] runs compute at once, so the blocking
//! pool cannot be exhausted and the server always answers.
//!
//! Endpoints (all answers JSON unless noted; units SI with degrees and Hz at the edge, the unit
//! in every key's name):
//!
//! | method, path | body | answer |
//! |---|---|---|
//! | `GET /` | – | the page (HTML); `/app.js`, `/teach.js`, `/arm.js`, `/style.css` its assets |
//! | `GET /api/initial` | – | `{toml, document}`: the scenario the server was started with |
//! | `GET /api/limits` | – | every slider key's `[min, max]` from `flexarm::limits` |
//! | `POST /api/simulate` | scenario | `{t_s, command_deg, corrected_command_deg, servo_deg, arm_deg, metrics}` |
//! | `POST /api/analyze` | scenario | the `analyze --json` object; without `[feedback]`: `{params, stability, loop_analysis: null, note}` |
//! | `POST /api/design` | scenario | everything one slider move needs: `stability`, `metrics`, `analysis`, `figures` (SVG) |
//! | `POST /api/toml` | scenario | the scenario as TOML text (`application/toml`), validated |
//! | `POST /api/parse` | scenario | `{document}`: the scenario as a JSON tree (validated) |
//! | `GET /api/examples` | – | `[{id, title, toml}]`: the built-in examples (`design::EXAMPLES`) |

pub mod api;
pub mod design;
pub mod figures;
pub mod input;
pub mod page;

use axum::routing::{get, post};
use axum::Router;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::Semaphore;

/// What one request may cost.
#[derive(Clone, Debug)]
pub struct Limits {
    /// The largest request body (bytes); more is HTTP 413.
    pub max_body_bytes: usize,
    /// The most simulation steps (`duration_s/step_s`) or controller ticks one run may take;
    /// more is HTTP 400 at `simulation.duration_s`.
    pub max_intervals: usize,
    /// The most plant substeps of a sampled-data run (ticks × substeps per tick).
    pub max_substeps: usize,
    /// How long a request may wait for a worker and compute; past it, HTTP 503.
    pub timeout: Duration,
    /// The most runs computing at once (each on a blocking thread).
    pub max_concurrent_runs: usize,
}

impl Default for Limits {
    /// 1 MB bodies, 200 000 steps (200 s at the default 1 ms step), 2·10⁷ substeps, 10 s, and
    /// twice the available cores' runs at once.
    fn default() -> Self {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        Self {
            max_body_bytes: 1 << 20,
            max_intervals: 200_000,
            max_substeps: 20_000_000,
            timeout: Duration::from_secs(10),
            max_concurrent_runs: 2 * cores,
        }
    }
}

/// The server's shared state: its limits, the worker permits and the scenario it started with.
#[derive(Clone, Debug)]
pub struct AppState {
    limits: Limits,
    permits: Arc<Semaphore>,
    initial_toml: Arc<str>,
}

impl AppState {
    /// The state for `limits`, starting the page on the scenario text `initial_toml` (TOML; an
    /// empty text is the paper's default, Fig. 4).
    pub fn new(limits: Limits, initial_toml: impl Into<Arc<str>>) -> Self {
        let permits = Arc::new(Semaphore::new(limits.max_concurrent_runs.max(1)));
        Self {
            limits,
            permits,
            initial_toml: initial_toml.into(),
        }
    }

    /// The limits in force.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }
}

/// The router: the page, its assets and the API (module docs), with the body cap applied.
pub fn router(state: AppState) -> Router {
    let body_cap = state.limits.max_body_bytes;
    Router::new()
        .route("/", get(api::index))
        .route("/app.js", get(api::app_js))
        .route("/style.css", get(api::style_css))
        .route("/teach.js", get(page::teach_js))
        .route("/arm.js", get(page::arm_js))
        .route("/favicon.ico", get(api::favicon))
        .route("/api/initial", get(api::initial))
        .route("/api/limits", get(api::limits))
        .route("/api/simulate", post(api::simulate))
        .route("/api/analyze", post(api::analyze))
        .route("/api/design", post(api::design))
        .route("/api/toml", post(api::toml))
        .route("/api/parse", post(api::parse))
        .route("/api/examples", get(design::examples_json))
        .fallback(api::not_found)
        .layer(axum::extract::DefaultBodyLimit::max(body_cap))
        .with_state(state)
}

/// A multi-threaded tokio runtime whose blocking pool is large enough for every permit (so a
/// run never waits on the pool, only on the semaphore).
///
/// # Errors
/// The operating system refused the threads.
pub fn runtime(limits: &Limits) -> std::io::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .max_blocking_threads(limits.max_concurrent_runs.max(1) + 4)
        .build()
}

/// Binds `addr` and serves `state` until the process is stopped (or, for tests, until
/// `shutdown` resolves). `on_bound` is told the bound address (port 0 picks a free one).
///
/// # Errors
/// The address cannot be bound, or the server failed.
pub async fn serve(
    addr: SocketAddr,
    state: AppState,
    on_bound: impl FnOnce(SocketAddr),
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let listener = tokio::net::TcpListener::bind(addr).await?;
    on_bound(listener.local_addr()?);
    axum::serve(listener, router(state))
        .with_graceful_shutdown(shutdown)
        .await
}
