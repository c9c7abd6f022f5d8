//! The connections: accepted under a cap, served by hyper's HTTP/1 with a header timeout, over
//! a socket whose writes may not stall for long and which is closed gracefully.
//!
//! - At most [`Limits::max_connections`](crate::Limits::max_connections) are open; one more is
//!   answered a JSON 503 at once and closed (a client is told, not left waiting in the
//!   backlog).
//! - A client must send a request's headers within
//!   [`Limits::header_timeout`](crate::Limits::header_timeout), counted from when the
//!   connection waits for them: a silent socket, a half-sent request and an idle keep-alive
//!   connection are closed after it. The body's own timeout is the handlers'
//!   ([`crate::api`]).
//! - A write that makes no progress for
//!   [`Limits::write_timeout`](crate::Limits::write_timeout) (a client that does not read)
//!   fails, and the connection is dropped with what it held.
//! - Closing is graceful: the server's side is shut down first, then what the client still
//!   sends is read and dropped for a moment ([`LINGER`]), so that a client that writes its
//!   whole body before it reads (Python's `urllib`) reads the answer (a 413) instead of a
//!   connection reset.

use crate::AppState;
use hyper_util::rt::{TokioIo, TokioTimer};
use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{ready, Context, Poll};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncWrite, AsyncWriteExt, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Semaphore;
use tokio::time::{Instant, Sleep};

/// How long a closing connection goes on reading (and dropping) what its client sends.
pub const LINGER: Duration = Duration::from_secs(2);
/// The most bytes a closing connection reads and drops (a client sending more is reset).
pub const LINGER_BYTES: usize = 64 << 20;
/// hyper's read and write buffers per connection (its minimum is 8 KiB).
const BUFFER_BYTES: usize = 64 << 10;

/// Accepts connections on `listener` and serves each on its own task until `shutdown`
/// resolves (module docs).
pub async fn serve_connections(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) {
    let limits = state.limits().clone();
    let open = Arc::new(Semaphore::new(limits.max_connections.max(1)));
    let app = crate::router(state);
    let mut http = hyper::server::conn::http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout)
        .max_buf_size(BUFFER_BYTES)
        .keep_alive(true);
    tokio::pin!(shutdown);
    loop {
        let accepted = tokio::select! {
            a = listener.accept() => a,
            () = &mut shutdown => return,
        };
        let stream = match accepted {
            Ok((stream, _)) => stream,
            // Out of file descriptors (or another transient failure): wait a moment rather
            // than spin; the connections that hold them time out.
            Err(_) => {
                tokio::time::sleep(Duration::from_millis(20)).await;
                continue;
            }
        };
        let _ = stream.set_nodelay(true);
        let Ok(permit) = open.clone().try_acquire_owned() else {
            tokio::spawn(refuse(stream));
            continue;
        };
        let io = TokioIo::new(Guarded::new(stream, limits.write_timeout));
        let service = hyper_util::service::TowerToHyperService::new(app.clone());
        let conn = http.serve_connection(io, service);
        tokio::spawn(async move {
            let _permit = permit;
            // A connection's errors (timeouts, resets) end it; there is no one to tell.
            let _ = conn.await;
        });
    }
}

/// The answer to a connection over the cap: a JSON 503, then closed.
async fn refuse(mut stream: TcpStream) {
    let body = serde_json::json!({
        "error": "this server has too many open connections: try again in a moment",
        "key": null, "line": null, "column": null,
    })
    .to_string();
    let head = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\n\
         content-length: {}\r\nconnection: close\r\nretry-after: 1\r\n\r\n",
        body.len()
    );
    let write = async {
        stream.write_all(head.as_bytes()).await?;
        stream.write_all(body.as_bytes()).await?;
        stream.shutdown().await
    };
    if tokio::time::timeout(Duration::from_secs(1), write)
        .await
        .is_ok()
    {
        let mut g = Guarded::new(stream, Duration::from_secs(1));
        g.linger = Some(Box::pin(tokio::time::sleep(Duration::from_millis(200))));
        let _ = std::future::poll_fn(|cx| g.poll_drain(cx)).await;
    }
}

/// A TCP stream whose writes fail after stalling for `write_timeout`, and whose shutdown
/// lingers (module docs).
struct Guarded {
    io: TcpStream,
    write_timeout: Duration,
    /// Armed while a write is pending: when it fires, the write fails.
    stall: Option<Pin<Box<Sleep>>>,
    /// Armed once the write side is shut down: the end of the linger.
    linger: Option<Pin<Box<Sleep>>>,
    drained: usize,
}

impl Guarded {
    fn new(io: TcpStream, write_timeout: Duration) -> Self {
        Self {
            io,
            write_timeout,
            stall: None,
            linger: None,
            drained: 0,
        }
    }

    /// `r` of a write: progress disarms the stall timer, waiting arms it, and a stall past
    /// the timeout is an error.
    fn guard<T>(&mut self, cx: &mut Context<'_>, r: Poll<io::Result<T>>) -> Poll<io::Result<T>> {
        if r.is_ready() {
            self.stall = None;
            return r;
        }
        let timeout = self.write_timeout;
        let stall = self
            .stall
            .get_or_insert_with(|| Box::pin(tokio::time::sleep(timeout)));
        if stall.as_mut().poll(cx).is_ready() {
            self.stall = None;
            return Poll::Ready(Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "the client read nothing for the write timeout",
            )));
        }
        Poll::Pending
    }

    /// Reads and drops what the client sends until it closes, [`LINGER_BYTES`] or the linger
    /// ends.
    fn poll_drain(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let mut scratch = [0u8; 4096];
        loop {
            if let Some(l) = self.linger.as_mut() {
                if l.as_mut().poll(cx).is_ready() {
                    return Poll::Ready(Ok(()));
                }
            }
            let mut buf = ReadBuf::new(&mut scratch);
            match ready!(Pin::new(&mut self.io).poll_read(cx, &mut buf)) {
                Ok(()) if !buf.filled().is_empty() && self.drained < LINGER_BYTES => {
                    self.drained += buf.filled().len();
                }
                _ => return Poll::Ready(Ok(())),
            }
        }
    }
}

impl AsyncRead for Guarded {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.io).poll_read(cx, buf)
    }
}

impl AsyncWrite for Guarded {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.io).poll_write(cx, buf);
        self.guard(cx, r)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.io).poll_write_vectored(cx, bufs);
        self.guard(cx, r)
    }

    fn is_write_vectored(&self) -> bool {
        self.io.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let r = Pin::new(&mut self.io).poll_flush(cx);
        self.guard(cx, r)
    }

    /// Shuts the write side down, then lingers (module docs).
    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        if self.linger.is_none() {
            let r = Pin::new(&mut self.io).poll_shutdown(cx);
            ready!(self.guard(cx, r))?;
            self.linger = Some(Box::pin(tokio::time::sleep_until(Instant::now() + LINGER)));
        }
        self.poll_drain(cx)
    }
}
