//! Latency and load against a running `flexarm serve` (loopback only; `bench/serve/run.sh`
//! starts the server and runs this).
//!
//! ```sh
//! cargo run --release -p flexarm-serve --example loadtest -- http://127.0.0.1:8080 [MOVES] [REQUESTS] [CLIENTS]
//! ```
//!
//! 1. *Slider moves*: `MOVES` (500) sequential `POST /api/design` on one keep-alive connection,
//!    each a design a drag makes (the gain stepped by 0.1 %), for the paper's scenario (Fig. 4,
//!    no feedback: simulation, metrics, stability, response and pole figures) and for Fig. 13's
//!    P-D forward loop (also the loop analysis and the Bode figure). Prints the latency
//!    distribution as seen by the client (request written → whole answer read).
//! 2. *Load*: `REQUESTS` (10 000) `POST /api/design` of the paper's scenario, from `CLIENTS` (8)
//!    concurrent keep-alive connections; every answer must be 200. Prints the distribution and
//!    the throughput; exits non-zero on any error.
//!
//! The client is a minimal HTTP/1.1 client over tokio's `TcpStream` (Content-Length bodies,
//! which is what the server sends), so the measurement carries no client library's overhead.

use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

const FIG13: &str = include_str!("../../../examples/fig13-pd-forward.toml");

struct Conn {
    stream: TcpStream,
    host: String,
    buf: Vec<u8>,
}

impl Conn {
    async fn open(host: &str) -> std::io::Result<Self> {
        let stream = TcpStream::connect(host).await?;
        stream.set_nodelay(true)?;
        Ok(Self {
            stream,
            host: host.to_string(),
            buf: Vec::with_capacity(1 << 20),
        })
    }

    /// POSTs `body` and reads the whole answer: (status, body length).
    async fn post(&mut self, path: &str, ct: &str, body: &str) -> std::io::Result<(u16, usize)> {
        let head = format!(
            "POST {path} HTTP/1.1\r\nHost: {}\r\nContent-Type: {ct}\r\nContent-Length: {}\r\n\r\n",
            self.host,
            body.len()
        );
        self.stream.write_all(head.as_bytes()).await?;
        self.stream.write_all(body.as_bytes()).await?;
        self.buf.clear();
        let mut chunk = [0u8; 65536];
        let header_end = loop {
            let n = self.stream.read(&mut chunk).await?;
            if n == 0 {
                return Err(std::io::Error::other("connection closed"));
            }
            self.buf.extend_from_slice(&chunk[..n]);
            if let Some(i) = self.buf.windows(4).position(|w| w == b"\r\n\r\n") {
                break i + 4;
            }
        };
        let head = String::from_utf8_lossy(&self.buf[..header_end]).to_ascii_lowercase();
        let status: u16 = head
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| std::io::Error::other("no status"))?;
        let len: usize = head
            .lines()
            .find_map(|l| l.strip_prefix("content-length:"))
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| std::io::Error::other("no content-length"))?;
        while self.buf.len() < header_end + len {
            let n = self.stream.read(&mut chunk).await?;
            if n == 0 {
                return Err(std::io::Error::other("connection closed in the body"));
            }
            self.buf.extend_from_slice(&chunk[..n]);
        }
        Ok((status, len))
    }
}

/// The server's CPU time so far (user + system, s), if `FLEXARM_SERVE_PID` names it (Linux
/// `/proc/PID/stat`, clock ticks of 1/100 s): the work a request costs, which the machine's
/// load does not inflate as it does the latency.
fn server_cpu_s() -> Option<f64> {
    let pid = std::env::var("FLEXARM_SERVE_PID").ok()?;
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The fields after the command name (in parentheses, which may hold spaces).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn cpu_line(what: &str, before: Option<f64>, n: usize) {
    if let (Some(a), Some(b)) = (before, server_cpu_s()) {
        println!(
            "{what}: server CPU {:.2} ms per request (user + system, all threads)",
            (b - a) * 1e3 / n as f64
        );
    }
}

fn percentile(sorted: &[Duration], p: f64) -> f64 {
    let i = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[i].as_secs_f64() * 1e3
}

fn report(what: &str, mut v: Vec<Duration>) {
    v.sort();
    let mean = v.iter().map(Duration::as_secs_f64).sum::<f64>() / v.len() as f64 * 1e3;
    println!(
        "{what}: n = {}, mean {mean:.2} ms, p50 {:.2}, p90 {:.2}, p95 {:.2}, p99 {:.2}, max {:.2} ms",
        v.len(),
        percentile(&v, 50.0),
        percentile(&v, 90.0),
        percentile(&v, 95.0),
        percentile(&v, 99.0),
        percentile(&v, 100.0),
    );
}

/// A drag's designs: the scenario with `[servo] gain_per_s` stepped.
fn moves(base: &str, n: usize) -> Vec<String> {
    (0..n)
        .map(|i| {
            let g = 3.4 * (1.0 + 1e-3 * (i % 50) as f64);
            format!("{base}\n[servo]\ngain_per_s = {g}\n")
        })
        .collect()
}

async fn sequential(host: &str, what: &str, bodies: &[String]) -> std::io::Result<()> {
    let mut c = Conn::open(host).await?;
    // Warm-up (the first answers fault the allocator's pages in).
    for b in bodies.iter().take(10) {
        c.post("/api/design", "application/toml", b).await?;
    }
    let mut lat = Vec::with_capacity(bodies.len());
    let mut bytes = 0;
    let cpu = server_cpu_s();
    for b in bodies {
        let t = Instant::now();
        let (status, len) = c.post("/api/design", "application/toml", b).await?;
        lat.push(t.elapsed());
        if status != 200 {
            return Err(std::io::Error::other(format!("{what}: HTTP {status}")));
        }
        bytes = len;
    }
    cpu_line(&format!("slider move, {what}"), cpu, lat.len());
    report(&format!("slider move, {what} ({bytes} B answer)"), lat);
    Ok(())
}

#[tokio::main]
async fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let url = args.get(1).map_or("http://127.0.0.1:8080", String::as_str);
    let host = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string();
    let n_moves: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(500);
    let n_requests: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let clients: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(8);
    if !(host.starts_with("127.") || host.starts_with("localhost") || host.starts_with("[::1]")) {
        return Err(std::io::Error::other(
            "loopback only: give http://127.0.0.1:PORT",
        ));
    }

    // Neither scenario has a [servo] table: the moves append theirs.
    sequential(&host, "paper scenario (Fig. 4)", &moves("", n_moves)).await?;
    sequential(&host, "Fig. 13 P-D forward loop", &moves(FIG13, n_moves)).await?;

    let per = n_requests.div_ceil(clients);
    let cpu = server_cpu_s();
    let start = Instant::now();
    let tasks: Vec<_> = (0..clients)
        .map(|k| {
            let host = host.clone();
            let bodies = moves("", per);
            tokio::spawn(async move {
                let mut c = Conn::open(&host).await?;
                let mut lat = Vec::with_capacity(per);
                let mut errors = 0usize;
                for b in bodies
                    .iter()
                    .take(per.min(n_requests.saturating_sub(k * per)))
                {
                    let t = Instant::now();
                    match c.post("/api/design", "application/toml", b).await {
                        Ok((200, _)) => {}
                        Ok(_) | Err(_) => errors += 1,
                    }
                    lat.push(t.elapsed());
                }
                Ok::<_, std::io::Error>((lat, errors))
            })
        })
        .collect();
    let mut all = Vec::with_capacity(n_requests);
    let mut errors = 0;
    for t in tasks {
        let (lat, e) = t.await.map_err(std::io::Error::other)??;
        all.extend(lat);
        errors += e;
    }
    let wall = start.elapsed().as_secs_f64();
    let n = all.len();
    cpu_line("load", cpu, n);
    report(
        &format!("load, {clients} concurrent clients, paper scenario"),
        all,
    );
    println!(
        "load: {n} requests in {wall:.1} s ({:.0} requests/s), {errors} errors",
        n as f64 / wall
    );
    if errors > 0 {
        return Err(std::io::Error::other(format!("{errors} requests failed")));
    }
    Ok(())
}
