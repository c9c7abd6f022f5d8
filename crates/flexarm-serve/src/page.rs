//! The page's second and third scripts: `teach.js` (names and text alternatives, strict number fields,
//! the design's name, stable gain intervals, the example picker, the pinned design A/B, figure
//! downloads) and `arm.js` (the arm animated), served beside `app.js` (`crate::api`).

use axum::http::header;
use axum::response::{IntoResponse, Response};

const TEACH_JS: &str = include_str!("../assets/teach.js");
const ARM_JS: &str = include_str!("../assets/arm.js");

fn script(body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, "text/javascript; charset=utf-8"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

/// `GET /teach.js`.
pub async fn teach_js() -> Response {
    script(TEACH_JS)
}

/// `GET /arm.js`: the arm's animation.
pub async fn arm_js() -> Response {
    script(ARM_JS)
}
