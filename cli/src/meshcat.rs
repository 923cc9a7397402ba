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

use anyhow::{bail, Context, Result};
use mission::flight::Sample;
use mission::scenario::Gate;
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

/// The server's default ZeroMQ address.
pub const DEFAULT_URL: &str = "tcp://127.0.0.1:6000";

/// A msgpack value (the subset MeshCat uses).
#[derive(Clone, Debug, PartialEq)]
pub enum Mp {
    /// nil.
    Nil,
    /// Boolean.
    Bool(bool),
    /// Integer.
    Int(i64),
    /// 64-bit float.
    F64(f64),
    /// UTF-8 string.
    Str(String),
    /// Array.
    Arr(Vec<Mp>),
    /// Map with string keys, in order.
    Map(Vec<(String, Mp)>),
    /// Extension type and its bytes.
    Ext(i8, Vec<u8>),
}

fn len_prefix(out: &mut Vec<u8>, n: usize, small: Option<(u8, usize)>, codes: [u8; 3]) {
    match small {
        Some((base, limit)) if n < limit => out.push(base | n as u8),
        _ if n <= 0xff && codes[0] != 0 => {
            out.push(codes[0]);
            out.push(n as u8);
        }
        _ if n <= 0xffff => {
            out.push(codes[1]);
            out.extend_from_slice(&(n as u16).to_be_bytes());
        }
        _ => {
            out.push(codes[2]);
            out.extend_from_slice(&(n as u32).to_be_bytes());
        }
    }
}

impl Mp {
    /// A string value.
    pub fn s(v: &str) -> Mp {
        Mp::Str(v.to_string())
    }
    /// A map from `(key, value)` pairs.
    pub fn map<const N: usize>(kv: [(&str, Mp); N]) -> Mp {
        Mp::Map(kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
    }
    /// An array of floats.
    pub fn floats(v: &[f64]) -> Mp {
        Mp::Arr(v.iter().map(|&x| Mp::F64(x)).collect())
    }
    /// A `Float32Array` (extension 0x17, little-endian).
    pub fn f32_array(v: &[f32]) -> Mp {
        Mp::Ext(0x17, v.iter().flat_map(|x| x.to_le_bytes()).collect())
    }

    /// Appends the msgpack encoding (msgpack specification, 2013–2017).
    pub fn encode(&self, out: &mut Vec<u8>) {
        match self {
            Mp::Nil => out.push(0xc0),
            Mp::Bool(b) => out.push(if *b { 0xc3 } else { 0xc2 }),
            Mp::Int(v) => {
                let v = *v;
                if (0..128).contains(&v) {
                    out.push(v as u8);
                } else if (-32..0).contains(&v) {
                    out.push(v as i8 as u8);
                } else {
                    out.push(0xd3);
                    out.extend_from_slice(&v.to_be_bytes());
                }
            }
            Mp::F64(v) => {
                out.push(0xcb);
                out.extend_from_slice(&v.to_be_bytes());
            }
            Mp::Str(s) => {
                len_prefix(out, s.len(), Some((0xa0, 32)), [0xd9, 0xda, 0xdb]);
                out.extend_from_slice(s.as_bytes());
            }
            Mp::Arr(a) => {
                len_prefix(out, a.len(), Some((0x90, 16)), [0, 0xdc, 0xdd]);
                a.iter().for_each(|x| x.encode(out));
            }
            Mp::Map(m) => {
                len_prefix(out, m.len(), Some((0x80, 16)), [0, 0xde, 0xdf]);
                for (k, v) in m {
                    Mp::s(k).encode(out);
                    v.encode(out);
                }
            }
            Mp::Ext(t, data) => {
                let fixed = [(1, 0xd4), (2, 0xd5), (4, 0xd6), (8, 0xd7), (16, 0xd8)];
                match fixed.iter().find(|(n, _)| *n == data.len()) {
                    Some((_, code)) => out.push(*code),
                    None => len_prefix(out, data.len(), None, [0xc7, 0xc8, 0xc9]),
                }
                out.push(*t as u8);
                out.extend_from_slice(data);
            }
        }
    }

    /// The encoding as a new buffer.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut v = Vec::new();
        self.encode(&mut v);
        v
    }
}

/// A ZeroMQ REQ connection (ZMTP 3.0, NULL mechanism) to `meshcat-server`.
#[derive(Debug)]
pub struct Client {
    stream: TcpStream,
}

fn frame(out: &mut Vec<u8>, flags: u8, body: &[u8]) {
    if body.len() > 255 {
        out.push(flags | 0x02);
        out.extend_from_slice(&(body.len() as u64).to_be_bytes());
    } else {
        out.push(flags);
        out.push(body.len() as u8);
    }
    out.extend_from_slice(body);
}

impl Client {
    /// Connects to `url` (`tcp://host:port`) and does the ZMTP handshake.
    ///
    /// # Errors
    /// A malformed URL, no server there, or a peer that does not speak ZMTP 3 NULL.
    pub fn connect(url: &str) -> Result<Self> {
        let addr = url
            .strip_prefix("tcp://")
            .with_context(|| format!("MeshCat URL `{url}` must look like tcp://HOST:PORT"))?;
        let sock = addr
            .to_socket_addrs()
            .with_context(|| format!("bad MeshCat address `{addr}`"))?
            .next()
            .with_context(|| format!("MeshCat address `{addr}` resolves to nothing"))?;
        let stream =
            TcpStream::connect_timeout(&sock, Duration::from_secs(3)).with_context(|| {
                format!("cannot reach meshcat-server at {url} (start it with `meshcat-server`)")
            })?;
        stream.set_read_timeout(Some(Duration::from_secs(10)))?;
        stream.set_write_timeout(Some(Duration::from_secs(10)))?;
        stream.set_nodelay(true)?;
        let mut c = Client { stream };
        c.handshake()
            .with_context(|| format!("{url} does not speak ZeroMQ (ZMTP 3)"))?;
        Ok(c)
    }

    fn handshake(&mut self) -> Result<()> {
        let mut g = [0u8; 64];
        g[0] = 0xff;
        g[9] = 0x7f;
        g[10] = 3; // version 3.0
        g[12..16].copy_from_slice(b"NULL");
        self.stream.write_all(&g)?;
        let mut peer = [0u8; 64];
        self.stream.read_exact(&mut peer)?;
        if peer[0] != 0xff || peer[9] != 0x7f || peer[10] < 3 || &peer[12..16] != b"NULL" {
            bail!("unexpected greeting");
        }
        // READY with our socket type.
        let mut body = vec![5];
        body.extend_from_slice(b"READY");
        body.push(11);
        body.extend_from_slice(b"Socket-Type");
        body.extend_from_slice(&3u32.to_be_bytes());
        body.extend_from_slice(b"REQ");
        let mut out = Vec::new();
        frame(&mut out, 0x04, &body);
        self.stream.write_all(&out)?;
        let (flags, cmd) = self.read_frame()?;
        if flags & 0x04 == 0 || cmd.get(1..6) != Some(b"READY".as_slice()) {
            bail!("no READY from the server");
        }
        Ok(())
    }

    fn read_frame(&mut self) -> Result<(u8, Vec<u8>)> {
        let mut f = [0u8; 1];
        self.stream.read_exact(&mut f)?;
        let len = if f[0] & 0x02 != 0 {
            let mut l = [0u8; 8];
            self.stream.read_exact(&mut l)?;
            u64::from_be_bytes(l)
        } else {
            let mut l = [0u8; 1];
            self.stream.read_exact(&mut l)?;
            u64::from(l[0])
        };
        if len > 1 << 24 {
            bail!("frame of {len} bytes");
        }
        let mut body = vec![0u8; len as usize];
        self.stream.read_exact(&mut body)?;
        Ok((f[0], body))
    }

    /// Sends a multipart request and returns the reply's parts (after the delimiter).
    ///
    /// # Errors
    /// I/O errors or a malformed reply.
    pub fn request(&mut self, parts: &[&[u8]]) -> Result<Vec<Vec<u8>>> {
        let mut out = Vec::new();
        frame(&mut out, 0x01, &[]); // REQ's empty delimiter
        for (i, p) in parts.iter().enumerate() {
            frame(&mut out, if i + 1 < parts.len() { 0x01 } else { 0 }, p);
        }
        self.stream.write_all(&out)?;
        let mut reply = Vec::new();
        loop {
            let (flags, body) = self.read_frame()?;
            if flags & 0x04 != 0 {
                continue; // a command (e.g. PING): not a message part
            }
            reply.push(body);
            if flags & 0x01 == 0 {
                break;
            }
        }
        if reply.first().is_some_and(|d| d.is_empty()) {
            reply.remove(0);
        }
        Ok(reply)
    }

    /// Sends one MeshCat command; the server must answer `ok`.
    ///
    /// # Errors
    /// I/O errors or another answer.
    pub fn command(&mut self, cmd: &str, path: &str, payload: &Mp) -> Result<()> {
        let data = payload.to_bytes();
        let r = self.request(&[cmd.as_bytes(), path.as_bytes(), &data])?;
        match r.as_slice() {
            [ok] if ok == b"ok" => Ok(()),
            _ => bail!(
                "meshcat-server answered {:?} to {cmd} {path}",
                r.iter()
                    .map(|p| String::from_utf8_lossy(p).into_owned())
                    .collect::<Vec<_>>()
            ),
        }
    }

    /// The viewer's web address (the server's `url` command).
    ///
    /// # Errors
    /// I/O errors.
    pub fn web_url(&mut self) -> Result<String> {
        let r = self.request(&[b"url"])?;
        Ok(r.first()
            .map(|u| String::from_utf8_lossy(u).into_owned())
            .unwrap_or_default())
    }
}

/// Column-major 4×4 transform from a position and a quaternion (w, x, y, z).
pub fn transform(p: [f64; 3], q: [f64; 4]) -> [f64; 16] {
    let [w, x, y, z] = q;
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let mut m = [0.0; 16];
    for c in 0..3 {
        for rr in 0..3 {
            m[4 * c + rr] = r[rr][c];
        }
    }
    m[12..15].copy_from_slice(&p);
    m[15] = 1.0;
    m
}

/// A three.js object of one geometry and one material, placed by `matrix`.
fn object(n: &mut u32, kind: &str, geometry: Mp, material: Mp, matrix: [f64; 16]) -> Mp {
    *n += 1;
    let (g, m, o) = (
        format!("rfr-g{n}"),
        format!("rfr-m{n}"),
        format!("rfr-o{n}"),
    );
    let with_uuid = |v: Mp, id: &str| match v {
        Mp::Map(mut kv) => {
            kv.insert(0, ("uuid".into(), Mp::s(id)));
            Mp::Map(kv)
        }
        other => other,
    };
    Mp::map([
        (
            "metadata",
            Mp::map([("version", Mp::F64(4.5)), ("type", Mp::s("Object"))]),
        ),
        ("geometries", Mp::Arr(vec![with_uuid(geometry, &g)])),
        ("materials", Mp::Arr(vec![with_uuid(material, &m)])),
        (
            "object",
            Mp::map([
                ("uuid", Mp::s(&o)),
                ("type", Mp::s(kind)),
                ("geometry", Mp::s(&g)),
                ("material", Mp::s(&m)),
                ("matrix", Mp::floats(&matrix)),
            ]),
        ),
    ])
}

fn lambert(color: u32) -> Mp {
    Mp::map([
        ("type", Mp::s("MeshLambertMaterial")),
        ("color", Mp::Int(i64::from(color))),
        ("reflectivity", Mp::F64(0.5)),
        ("side", Mp::Int(2)),
        ("transparent", Mp::Bool(false)),
        ("opacity", Mp::F64(1.0)),
    ])
}

fn boxg(size: [f64; 3]) -> Mp {
    Mp::map([
        ("type", Mp::s("BoxGeometry")),
        ("width", Mp::F64(size[0])),
        ("height", Mp::F64(size[1])),
        ("depth", Mp::F64(size[2])),
    ])
}

fn set_object(path: &str, object: Mp) -> Mp {
    Mp::map([
        ("type", Mp::s("set_object")),
        ("object", object),
        ("path", Mp::s(path)),
    ])
}

/// The commands that draw a flight: `(command, path, payload)`.
pub fn scene(samples: &[Sample], gates: &[Gate], scale: f64) -> Vec<(String, String, Mp)> {
    let mut n = 0;
    let mut cmds = Vec::new();
    let mut push = |cmd: &str, path: &str, payload: Mp| {
        cmds.push((cmd.to_string(), path.to_string(), payload));
    };
    push(
        "delete",
        "/meshcat/rfr",
        Mp::map([("type", Mp::s("delete")), ("path", Mp::s("/meshcat/rfr"))]),
    );
    // The Crazyflie: 92 mm motor to motor; body, four arms, four rotor discs.
    let s = scale;
    let quad = "/meshcat/rfr/quad";
    let body = object(
        &mut n,
        "Mesh",
        boxg([0.035 * s, 0.06 * s, 0.012 * s]),
        lambert(0x30_30_30),
        transform([0.0; 3], [1.0, 0.0, 0.0, 0.0]),
    );
    push(
        "set_object",
        &format!("{quad}/body"),
        set_object(&format!("{quad}/body"), body),
    );
    let arm = 0.0325 * s;
    for (i, (x, y)) in [(arm, -arm), (-arm, -arm), (-arm, arm), (arm, arm)]
        .into_iter()
        .enumerate()
    {
        // three.js cylinders stand on y: turn them onto z (90° about x).
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let disc = object(
            &mut n,
            "Mesh",
            Mp::map([
                ("type", Mp::s("CylinderGeometry")),
                ("radiusTop", Mp::F64(0.023 * s)),
                ("radiusBottom", Mp::F64(0.023 * s)),
                ("height", Mp::F64(0.004 * s)),
                ("radialSegments", Mp::Int(32)),
            ]),
            // M1 and M2 (front-right, back-right) red, the others blue, like the LEDs.
            lambert(if i < 2 { 0xd6_27_28 } else { 0x1f_77_b4 }),
            transform([x, y, 0.012 * s], [h, h, 0.0, 0.0]),
        );
        let p = format!("{quad}/rotor{}", i + 1);
        push("set_object", &p, set_object(&p, disc));
        let yaw = y.atan2(x) / 2.0;
        let arm_obj = object(
            &mut n,
            "Mesh",
            boxg([0.046 * s, 0.006 * s, 0.004 * s]),
            lambert(0x60_60_60),
            transform([x / 2.0, y / 2.0, 0.0], [yaw.cos(), 0.0, 0.0, yaw.sin()]),
        );
        let p = format!("{quad}/arm{}", i + 1);
        push("set_object", &p, set_object(&p, arm_obj));
    }
    // Paths.
    for (name, color, pts) in [
        (
            "reference",
            0x1f_77_b4u32,
            samples.iter().map(|x| x.p_ref).collect::<Vec<_>>(),
        ),
        (
            "actual",
            0xd6_27_28,
            samples.iter().map(|x| x.x.position).collect(),
        ),
    ] {
        let every = (pts.len() / 2000).max(1);
        let flat: Vec<f32> = pts
            .iter()
            .step_by(every)
            .flat_map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
            .collect();
        let line = object(
            &mut n,
            "Line",
            Mp::map([
                ("type", Mp::s("BufferGeometry")),
                (
                    "data",
                    Mp::map([(
                        "attributes",
                        Mp::map([(
                            "position",
                            Mp::map([
                                ("itemSize", Mp::Int(3)),
                                ("type", Mp::s("Float32Array")),
                                ("array", Mp::f32_array(&flat)),
                                ("normalized", Mp::Bool(false)),
                            ]),
                        )]),
                    )]),
                ),
            ]),
            Mp::map([
                ("type", Mp::s("LineBasicMaterial")),
                ("color", Mp::Int(i64::from(color))),
                ("linewidth", Mp::F64(2.0)),
            ]),
            transform([0.0; 3], [1.0, 0.0, 0.0, 0.0]),
        );
        let p = format!("/meshcat/rfr/{name}");
        push("set_object", &p, set_object(&p, line));
    }
    // Gates: a square frame of four bars in the plane normal to the gate's heading.
    for (k, g) in gates.iter().enumerate() {
        let (half, bar) = (g.size / 2.0, 0.03);
        let q = [(g.yaw / 2.0).cos(), 0.0, 0.0, (g.yaw / 2.0).sin()];
        let (sy, cy) = g.yaw.sin_cos();
        for (j, (dy, dz, w, h)) in [
            (0.0, half + bar / 2.0, g.size + 2.0 * bar, bar),
            (0.0, -half - bar / 2.0, g.size + 2.0 * bar, bar),
            (half + bar / 2.0, 0.0, bar, g.size),
            (-half - bar / 2.0, 0.0, bar, g.size),
        ]
        .into_iter()
        .enumerate()
        {
            // Offset dy along the gate's lateral axis (heading rotated by +90°).
            let c = [
                g.center[0] - dy * sy,
                g.center[1] + dy * cy,
                g.center[2] + dz,
            ];
            let o = object(
                &mut n,
                "Mesh",
                boxg([bar, w, h]),
                lambert(0xff_7f_0e),
                transform(c, q),
            );
            let p = format!("/meshcat/rfr/gates/gate{k}/bar{j}");
            push("set_object", &p, set_object(&p, o));
        }
    }
    // Camera: looking from behind-left-above at a distance that fits the paths.
    // MeshCat's camera lives in a y-up frame under /Cameras/default/rotated: world
    // (x, y, z) is (x, z, −y) there.
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for x in samples {
        for p in [x.p_ref, x.x.position] {
            for i in 0..3 {
                if p[i].is_finite() {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
        }
    }
    if lo[0] <= hi[0] {
        let c = [0, 1, 2].map(|i| (lo[i] + hi[i]) / 2.0);
        let r = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max) / 2.0 + 0.3;
        let d = 1.5 * r + 0.5;
        let dir = [-0.35, -0.85, 0.4];
        // The orbit target is the world origin: shift the drawing horizontally so its
        // centre is there (heights stay true above the grid).
        push(
            "set_transform",
            "/meshcat/rfr",
            Mp::map([
                ("type", Mp::s("set_transform")),
                ("path", Mp::s("/meshcat/rfr")),
                (
                    "matrix",
                    Mp::floats(&transform([-c[0], -c[1], 0.0], [1.0, 0.0, 0.0, 0.0])),
                ),
            ]),
        );
        let cam = "/Cameras/default/rotated/<object>";
        push(
            "set_property",
            cam,
            Mp::map([
                ("type", Mp::s("set_property")),
                ("path", Mp::s(cam)),
                ("property", Mp::s("position")),
                (
                    "value",
                    Mp::floats(&[d * dir[0], c[2] + d * dir[2], -d * dir[1]]),
                ),
            ]),
        );
    }
    // The vehicle at its start, then the recorded flight as a 30 fps animation.
    let pose = |x: &Sample| {
        let a = &x.x.attitude;
        (
            [x.x.position[0], x.x.position[1], x.x.position[2]],
            [a.w, a.x, a.y, a.z],
        )
    };
    if let Some(first) = samples.first() {
        let (p, q) = pose(first);
        push(
            "set_transform",
            quad,
            Mp::map([
                ("type", Mp::s("set_transform")),
                ("path", Mp::s(quad)),
                ("matrix", Mp::floats(&transform(p, q))),
            ]),
        );
    }
    let fps = 30.0;
    let mut pos_keys = Vec::new();
    let mut att_keys = Vec::new();
    let mut next = 0.0;
    for x in samples {
        if x.t + 1e-9 < next {
            continue;
        }
        next += 1.0 / fps;
        let (p, q) = pose(x);
        let frame = (x.t * fps).round();
        pos_keys.push(Mp::map([
            ("time", Mp::F64(frame)),
            ("value", Mp::floats(&p)),
        ]));
        // three.js quaternions are (x, y, z, w).
        att_keys.push(Mp::map([
            ("time", Mp::F64(frame)),
            ("value", Mp::floats(&[q[1], q[2], q[3], q[0]])),
        ]));
    }
    push(
        "set_animation",
        "",
        Mp::map([
            ("type", Mp::s("set_animation")),
            (
                "animations",
                Mp::Arr(vec![Mp::map([
                    ("path", Mp::s(quad)),
                    (
                        "clip",
                        Mp::map([
                            ("fps", Mp::F64(fps)),
                            ("name", Mp::s("default")),
                            (
                                "tracks",
                                Mp::Arr(vec![
                                    Mp::map([
                                        ("name", Mp::s(".position")),
                                        ("type", Mp::s("vector3")),
                                        ("keys", Mp::Arr(pos_keys)),
                                    ]),
                                    Mp::map([
                                        ("name", Mp::s(".quaternion")),
                                        ("type", Mp::s("quaternion")),
                                        ("keys", Mp::Arr(att_keys)),
                                    ]),
                                ]),
                            ),
                        ]),
                    ),
                ])]),
            ),
            (
                "options",
                Mp::map([("play", Mp::Bool(true)), ("repetitions", Mp::Int(1))]),
            ),
        ]),
    );
    cmds
}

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
