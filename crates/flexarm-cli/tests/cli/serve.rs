//! Issue 15: `flexarm serve` starts the designer on a scenario, on loopback, on the port asked
//! for (0: a free one, printed), and refuses a bad scenario before it listens.

use super::{example, flexarm, stderr};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};

/// One HTTP/1.1 request with `Connection: close`; the whole answer as text.
fn http(addr: &str, request: &str) -> String {
    let mut s = TcpStream::connect(addr).expect("connect to the server");
    s.write_all(request.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out
}

#[test]
fn issue15_serve_answers_on_the_printed_loopback_address() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(["serve", &example("fig13-pd-forward.toml"), "--port", "0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut line = String::new();
    BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let result = std::panic::catch_unwind(|| {
        let addr = line
            .split("http://")
            .nth(1)
            .and_then(|r| r.split('/').next())
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .to_string();
        assert!(addr.starts_with("127.0.0.1:"), "{addr}");
        let page = http(
            &addr,
            "GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
        );
        assert!(page.starts_with("HTTP/1.1 200"), "{page}");
        assert!(page.contains("flexarm designer"));
        let initial = http(
            &addr,
            "GET /api/initial HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
        );
        assert!(initial.contains("pd_forward"), "{initial}");
        let body = "[arm]\nmass_kg = -0.6\n";
        let bad = http(
            &addr,
            &format!(
                "POST /api/simulate HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\
                 Content-Type: application/toml\r\nContent-Length: {}\r\n\r\n{body}",
                body.len()
            ),
        );
        assert!(bad.starts_with("HTTP/1.1 400"), "{bad}");
        assert!(
            bad.contains(r#""key":"arm.mass_kg","line":2,"column":11"#),
            "{bad}"
        );
    });
    let _ = child.kill();
    let _ = child.wait();
    result.unwrap();
}

#[test]
fn issue15_serve_refuses_a_bad_scenario_before_listening() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "[arm]\nmass_kg = -0.6\n").unwrap();
    let o = flexarm(&["serve", bad.to_str().unwrap(), "--port", "0"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("bad.toml:2:11"), "{e}");
}
