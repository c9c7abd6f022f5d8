//! Answers of bounded size, held under the server's budget of bytes pending for clients
//! ([`crate::Limits::max_response_bytes`], [`crate::Limits::max_pending_response_bytes`]).
//!
//! An answer is serialised whole, refused when over the per-answer cap, then sent in 64 KiB
//! frames from a body that holds a share of the budget until the last frame is taken (hyper
//! takes the next frame only when the previous ones are on their way): so what slow or
//! absent readers make the server hold is at most the budget, plus hyper's buffers.

use crate::input::ApiError;
use crate::AppState;
use axum::body::{Body, Bytes};
use axum::http::{header, HeaderValue};
use axum::response::Response;
use http_body::{Frame, SizeHint};
use std::convert::Infallible;
use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::Duration;
use tokio::sync::OwnedSemaphorePermit;

/// The frames an answer is sent in.
const FRAME_BYTES: usize = 64 << 10;
/// How long an answer may wait for room in the budget.
const BUDGET_WAIT: Duration = Duration::from_secs(1);

/// An answer's bytes and its share of the budget, sent frame by frame.
struct Budgeted {
    data: Bytes,
    sent: usize,
    _share: OwnedSemaphorePermit,
}

impl http_body::Body for Budgeted {
    type Data = Bytes;
    type Error = Infallible;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        _: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, Infallible>>> {
        let (start, len) = (self.sent, self.data.len());
        if start >= len {
            return Poll::Ready(None);
        }
        let end = len.min(start + FRAME_BYTES);
        self.sent = end;
        Poll::Ready(Some(Ok(Frame::data(self.data.slice(start..end)))))
    }

    fn is_end_stream(&self) -> bool {
        self.sent >= self.data.len()
    }

    fn size_hint(&self) -> SizeHint {
        SizeHint::with_exact((self.data.len() - self.sent) as u64)
    }
}

/// `data` as an answer of `content_type`, within the caps.
///
/// # Errors
/// HTTP 400 at `simulation.duration_s` over [`crate::Limits::max_response_bytes`]; HTTP 503
/// when the budget has no room within a second.
pub async fn bytes(
    st: &AppState,
    content_type: &'static str,
    data: Vec<u8>,
) -> Result<Response, ApiError> {
    let cap = st.limits.max_response_bytes;
    if data.len() > cap {
        return Err(ApiError::at_key(
            "simulation.duration_s",
            format!(
                "the answer would be {} bytes; this server sends at most {cap} per request: \
                 shorten the run or lengthen the step",
                data.len()
            ),
        ));
    }
    let kib = u32::try_from(data.len().div_ceil(1024).max(1)).unwrap_or(u32::MAX);
    let budget = st.pending_kib.clone();
    let share = tokio::time::timeout(BUDGET_WAIT, budget.acquire_many_owned(kib))
        .await
        .map_err(|_| {
            ApiError::unavailable(
                "this server holds too many answers that their clients have not read yet: \
                 try again in a moment",
            )
        })?
        .map_err(|_| ApiError::internal("the server is shutting down"))?;
    let body = Budgeted {
        data: Bytes::from(data),
        sent: 0,
        _share: share,
    };
    let mut res = Response::new(Body::new(body));
    res.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    Ok(res)
}

/// The content type of a JSON answer.
pub const JSON: &str = "application/json";

/// `v` written as JSON, for [`bytes`]: on the worker thread (a large answer takes a while to
/// write; the server's event loop must not).
///
/// # Errors
/// HTTP 500 if `v` cannot be written (it always can).
pub fn to_vec(v: &serde_json::Value) -> Result<Vec<u8>, ApiError> {
    serde_json::to_vec(v).map_err(|e| ApiError::internal(format!("cannot write the answer: {e}")))
}

/// `v` as a JSON answer (HTTP 200), within the caps ([`bytes`]).
///
/// # Errors
/// As [`bytes`].
pub async fn json(st: &AppState, v: &serde_json::Value) -> Result<Response, ApiError> {
    bytes(st, JSON, to_vec(v)?).await
}
