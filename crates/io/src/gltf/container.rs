//! The two glTF containers (JSON text, binary `.glb`) and buffer loading.
//!
//! Both are parsed here rather than through `gltf::Gltf::from_slice` and `gltf::import_buffers`
//! because those can panic on hostile input: the `.glb` header length is subtracted without a check
//! (a length below 12 underflows), and a relative buffer URI whose percent-decoding is not UTF-8
//! hits an `unwrap`. Everything here checks lengths before slicing.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use crate::IoError;

/// Splits a file into its JSON text and, for `.glb`, the optional binary chunk.
pub(crate) fn split<'a>(
    bytes: &'a [u8],
    file: &Path,
) -> Result<(&'a [u8], Option<&'a [u8]>), IoError> {
    if !bytes.starts_with(b"glTF") {
        return Ok((bytes, None));
    }
    let glb = |reason: String| IoError::Glb {
        file: file.to_path_buf(),
        reason,
    };
    let header = read_u32s::<3>(bytes, 0).ok_or_else(|| {
        glb(format!(
            "the 12-byte header is cut short: the file has {} bytes",
            bytes.len()
        ))
    })?;
    let [_, version, length] = header;
    if version != 2 {
        return Err(IoError::NotGltf {
            file: file.to_path_buf(),
            reason: format!("binary glTF version {version}, only version 2 is supported"),
        });
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(glb(format!(
            "the header declares {length} bytes, the file has {}",
            bytes.len()
        )));
    }
    if length < 20 {
        return Err(glb(format!(
            "the header declares {length} bytes, too short for a JSON chunk"
        )));
    }
    let data = &bytes[..length];

    let [json_len, json_type] =
        read_u32s::<2>(data, 12).ok_or_else(|| glb("no JSON chunk header".into()))?;
    if json_type != u32::from_le_bytes(*b"JSON") {
        return Err(glb(format!(
            "the first chunk has type {json_type:#010x}, expected JSON"
        )));
    }
    let json = chunk(data, 20, json_len).ok_or_else(|| {
        glb(format!(
            "the JSON chunk declares {json_len} bytes, only {} remain",
            length - 20
        ))
    })?;

    // The binary chunk, if any, follows the (4-byte aligned) JSON chunk. Unknown chunk types are
    // skipped, as the specification asks.
    let mut at = 20 + json.len();
    let mut bin = None;
    while at < length {
        let [len, ty] = read_u32s::<2>(data, at)
            .ok_or_else(|| glb(format!("a chunk header at byte {at} is cut short")))?;
        let body = chunk(data, at + 8, len).ok_or_else(|| {
            glb(format!(
                "the chunk at byte {at} declares {len} bytes, only {} remain",
                length - at - 8
            ))
        })?;
        if ty == u32::from_le_bytes(*b"BIN\0") && bin.is_none() {
            bin = Some(body);
        }
        at = at + 8 + body.len();
    }
    Ok((json, bin))
}

fn read_u32s<const N: usize>(data: &[u8], at: usize) -> Option<[u32; N]> {
    let bytes = data.get(at..at.checked_add(4 * N)?)?;
    let mut out = [0u32; N];
    for (o, c) in out.iter_mut().zip(bytes.chunks_exact(4)) {
        *o = u32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    }
    Some(out)
}

fn chunk(data: &[u8], at: usize, len: u32) -> Option<&[u8]> {
    data.get(at..at.checked_add(len as usize)?)
}

/// Loads every buffer of the document: the `.glb` binary chunk, base64 `data:` URIs, or files
/// relative to `base_dir`. Other URI schemes (including `file:` and `http:`) are refused, so a
/// file cannot make the loader read an arbitrary absolute path. Each buffer is cut to its declared
/// `byteLength` and must be at least that long.
pub(crate) fn load_buffers<'a>(
    doc: &::gltf::Document,
    base_dir: Option<&Path>,
    bin: Option<&'a [u8]>,
    file: &Path,
) -> Result<Vec<Cow<'a, [u8]>>, IoError> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let index = buffer.index();
        let err = |reason: String| IoError::Buffer {
            file: file.to_path_buf(),
            buffer: index,
            reason,
        };
        let data: Cow<'a, [u8]> = match buffer.source() {
            ::gltf::buffer::Source::Bin => {
                Cow::Borrowed(bin.ok_or_else(|| {
                    err("refers to the .glb binary chunk, which is missing".into())
                })?)
            }
            ::gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, payload) = rest
                        .split_once(";base64,")
                        .ok_or_else(|| err("data URI is not base64 (no ';base64,')".into()))?;
                    Cow::Owned(decode_base64(payload).map_err(err)?)
                } else if uri.contains(':') {
                    return Err(err(format!(
                        "URI scheme of {:?} is not supported (only data: URIs and relative paths)",
                        truncate(uri)
                    )));
                } else {
                    let rel = percent_decode(uri).ok_or_else(|| {
                        err(format!("bad percent-encoding in {:?}", truncate(uri)))
                    })?;
                    let base = base_dir.ok_or_else(|| {
                        err(format!(
                            "refers to external file {rel:?}, but no base directory was given"
                        ))
                    })?;
                    let path: PathBuf = base.join(&rel);
                    // Only the declared bytes are read: a file may be longer.
                    Cow::Owned(
                        crate::read_file(&path, buffer.length() as u64)
                            .map_err(|e| err(format!("cannot read {}: {e}", path.display())))?,
                    )
                }
            }
        };
        let declared = buffer.length();
        if data.len() < declared {
            return Err(err(format!(
                "declares {declared} bytes, but its data has only {}",
                data.len()
            )));
        }
        out.push(match data {
            Cow::Borrowed(b) => Cow::Borrowed(&b[..declared]),
            Cow::Owned(mut v) => {
                v.truncate(declared);
                Cow::Owned(v)
            }
        });
    }
    Ok(out)
}

fn truncate(s: &str) -> String {
    s.chars().take(60).collect()
}

/// Decodes `%XX` escapes; `None` when an escape is malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let hi = (hex[0] as char).to_digit(16)?;
            let lo = (hex[1] as char).to_digit(16)?;
            out.push((hi * 16 + lo) as u8);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Standard base64 (RFC 4648 alphabet), padding optional, no whitespace.
fn decode_base64(s: &str) -> Result<Vec<u8>, String> {
    let s = s.trim_end_matches('=');
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let mut acc = 0u32;
    let mut bits = 0u32;
    for (i, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => {
                return Err(format!(
                    "invalid base64 character {:?} at offset {i}",
                    c as char
                ));
            }
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("base64 data has a dangling character".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_values() {
        assert_eq!(decode_base64("TWFu").unwrap(), b"Man");
        assert_eq!(decode_base64("TWE=").unwrap(), b"Ma");
        assert_eq!(decode_base64("TQ==").unwrap(), b"M");
        assert_eq!(decode_base64("").unwrap(), b"");
        assert!(decode_base64("T").is_err());
        assert!(decode_base64("TW!u").is_err());
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b.bin").unwrap(), "a b.bin");
        assert!(percent_decode("%FF").is_none());
        assert!(percent_decode("%2").is_none());
    }

    #[test]
    fn glb_header_shorter_than_itself_is_an_error() {
        let mut b = b"glTF".to_vec();
        b.extend_from_slice(&2u32.to_le_bytes());
        b.extend_from_slice(&4u32.to_le_bytes());
        assert!(matches!(
            split(&b, Path::new("x.glb")),
            Err(IoError::Glb { .. })
        ));
    }
}
