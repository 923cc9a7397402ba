//! A small client of the MeshCat viewer (`meshcat-server` from the PyPI `meshcat`
//! package): the flight's vehicle, reference and actual paths, gates, and a recorded
//! animation of the vehicle.
//!
//! Protocol (as meshcat-python 0.3 speaks it): a ZeroMQ REQ socket to the server's
//! `zmq_url` (default `tcp://127.0.0.1:6000`); each command is the three-part message
//! `[command, path, msgpack(payload)]` answered by `ok`. Payloads are three.js JSON
//! objects; float arrays travel as msgpack extension 0x17 (little-endian `f32`s).
//! ZeroMQ is spoken here directly (ZMTP 3.0, NULL security, RFC 23/ZMTP), and msgpack is
//! encoded by [`Mp`]: both are the few lines this needs.
//!
//! What it cannot do: ZMTP heartbeats, CURVE security or any socket type but REQ; the
//! viewer's real-time playback (the flight is sent as one recorded animation).

mod msgpack;
mod scene;
mod zmq;

pub use msgpack::Mp;
pub use scene::{scene, transform};
#[cfg(test)]
use std::io::{Read, Write};
#[cfg(test)]
use zmq::frame;
pub use zmq::Client;

use anyhow::{Context, Result};
use mission::flight::Sample;
use mission::scenario::Gate;

/// The server's default ZeroMQ address.
pub const DEFAULT_URL: &str = "tcp://127.0.0.1:6000";

/// Streams a flight to the server at `url`; returns the viewer's web URL.
///
/// # Errors
/// Connection or protocol errors.
pub fn stream(url: &str, samples: &[Sample], gates: &[Gate], scale: f64) -> Result<String> {
    let mut c = Client::connect(url)?;
    for (cmd, path, payload) in scene(samples, gates, scale) {
        c.command(&cmd, &path, &payload)
            .with_context(|| format!("MeshCat {cmd} {path}"))?;
    }
    c.web_url()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn msgpack_encodings_match_the_specification() {
        // Reference bytes from the msgpack specification's format table.
        assert_eq!(Mp::Nil.to_bytes(), [0xc0]);
        assert_eq!(Mp::Bool(true).to_bytes(), [0xc3]);
        assert_eq!(Mp::Int(5).to_bytes(), [0x05]);
        assert_eq!(Mp::Int(-1).to_bytes(), [0xff]);
        assert_eq!(Mp::Int(-33).to_bytes()[0], 0xd3);
        assert_eq!(
            Mp::F64(1.0).to_bytes(),
            [0xcb, 0x3f, 0xf0, 0, 0, 0, 0, 0, 0]
        );
        assert_eq!(Mp::s("ab").to_bytes(), [0xa2, b'a', b'b']);
        let long = "x".repeat(40);
        assert_eq!(&Mp::s(&long).to_bytes()[..2], &[0xd9, 40]);
        assert_eq!(
            Mp::Arr(vec![Mp::Int(1), Mp::Int(2)]).to_bytes(),
            [0x92, 1, 2]
        );
        assert_eq!(&Mp::Arr(vec![Mp::Nil; 20]).to_bytes()[..3], &[0xdc, 0, 20]);
        assert_eq!(
            Mp::map([("a", Mp::Int(1))]).to_bytes(),
            [0x81, 0xa1, b'a', 1]
        );
        assert_eq!(
            Mp::f32_array(&[1.0]).to_bytes(),
            [0xd6, 0x17, 0, 0, 0x80, 0x3f]
        );
        assert_eq!(&Mp::f32_array(&[0.0; 3]).to_bytes()[..3], &[0xc7, 12, 0x17]);
        assert_eq!(
            &Mp::f32_array(&vec![0.0; 100]).to_bytes()[..4],
            &[0xc8, 1, 144, 0x17]
        );
    }

    #[test]
    fn transforms_are_column_major_rotations() {
        // 90° about z: x → y.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let m = transform([1.0, 2.0, 3.0], [h, 0.0, 0.0, h]);
        assert!((m[0]).abs() < 1e-12 && (m[1] - 1.0).abs() < 1e-12);
        assert!((m[4] + 1.0).abs() < 1e-12);
        assert_eq!(&m[12..16], &[1.0, 2.0, 3.0, 1.0]);
    }

    /// A one-shot ZMTP 3 REP peer on loopback: checks the client's greeting and READY,
    /// then answers each request with `ok` and records its parts.
    fn fake_server() -> (String, std::thread::JoinHandle<Vec<Vec<Vec<u8>>>>) {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let url = format!("tcp://{}", l.local_addr().unwrap());
        let h = std::thread::spawn(move || {
            let (mut s, _) = l.accept().unwrap();
            let mut g = [0u8; 64];
            s.read_exact(&mut g).unwrap();
            assert_eq!((g[0], g[9], g[10]), (0xff, 0x7f, 3));
            assert_eq!(&g[12..16], b"NULL");
            let mut mine = [0u8; 64];
            mine[0] = 0xff;
            mine[9] = 0x7f;
            mine[10] = 3;
            mine[11] = 1;
            mine[12..16].copy_from_slice(b"NULL");
            s.write_all(&mine).unwrap();
            let mut c = Client { stream: s };
            let (f, ready) = c.read_frame().unwrap();
            assert_eq!(f, 0x04);
            assert!(ready.windows(3).any(|w| w == b"REQ"));
            let mut body = vec![5];
            body.extend_from_slice(b"READY");
            let mut out = Vec::new();
            frame(&mut out, 0x04, &body);
            c.stream.write_all(&out).unwrap();
            let mut got = Vec::new();
            loop {
                let mut parts = Vec::new();
                loop {
                    let Ok((f, b)) = c.read_frame() else {
                        return got;
                    };
                    parts.push(b);
                    if f & 1 == 0 {
                        break;
                    }
                }
                assert!(parts[0].is_empty(), "REQ delimiter missing");
                got.push(parts[1..].to_vec());
                let mut out = Vec::new();
                frame(&mut out, 0x01, &[]);
                frame(&mut out, 0, b"ok");
                c.stream.write_all(&out).unwrap();
            }
        });
        (url, h)
    }

    #[test]
    fn the_client_speaks_zmtp_req_and_sends_three_part_commands() {
        let (url, h) = fake_server();
        let mut c = Client::connect(&url).unwrap();
        let big = Mp::f32_array(&[0.5; 200]); // a long frame (> 255 bytes)
        c.command("set_object", "/meshcat/x", &big).unwrap();
        c.command("set_transform", "/meshcat/y", &Mp::Nil).unwrap();
        drop(c);
        let got = h.join().unwrap();
        assert_eq!(got.len(), 2);
        assert_eq!(got[0][0], b"set_object");
        assert_eq!(got[0][1], b"/meshcat/x");
        assert_eq!(got[0][2], big.to_bytes());
        assert_eq!(got[1][2], [0xc0]);
    }

    #[test]
    fn unreachable_servers_and_bad_urls_are_errors() {
        assert!(Client::connect("http://127.0.0.1:6000").is_err());
        // A port nobody listens on (bound, then released).
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let e = Client::connect(&format!("tcp://127.0.0.1:{port}")).unwrap_err();
        assert!(format!("{e:#}").contains("cannot reach meshcat-server"));
    }
}
