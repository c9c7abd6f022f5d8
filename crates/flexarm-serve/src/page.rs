//! The page's second script, `teach.js` (names and text alternatives, strict number fields,
//! the design's name, stable gain intervals, the example picker, the pinned design A/B),
//! served beside `app.js` (`crate::api`).

use axum::http::header;
use axum::response::{IntoResponse, Response};

const TEACH_JS: &str = include_str!("../assets/teach.js");

/// `GET /teach.js`.
pub async fn teach_js() -> Response {
    (
        [
            (header::CONTENT_TYPE, "text/javascript; charset=utf-8"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        TEACH_JS,
    )
        .into_response()
}
