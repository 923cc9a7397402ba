//! msgpack encoding of the subset MeshCat uses.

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
