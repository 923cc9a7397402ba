//! A ZeroMQ REQ client (ZMTP 3.0, NULL security, RFC 23/ZMTP) speaking MeshCat's
//! three-part commands.

use super::msgpack::Mp;
use anyhow::{bail, Context, Result};
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

/// A ZeroMQ REQ connection (ZMTP 3.0, NULL mechanism) to `meshcat-server`.
#[derive(Debug)]
pub struct Client {
    pub(crate) stream: TcpStream,
}

pub(crate) fn frame(out: &mut Vec<u8>, flags: u8, body: &[u8]) {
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

    pub(crate) fn read_frame(&mut self) -> Result<(u8, Vec<u8>)> {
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
