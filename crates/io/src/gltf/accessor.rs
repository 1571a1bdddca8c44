//! Accessor decoding with every bound checked before a byte is read.
//!
//! gltf's own `Reader` trusts the document: it `debug_assert`s that the accessor's element size
//! matches the Rust type it is read as, hits `unreachable!` for unexpected component types, and
//! computes `count - 1` unchecked. So this module decodes accessors itself: it gathers the
//! accessor's elements (sparse substitution applied) into a tightly packed byte vector, checking
//! `offset + stride·(count − 1) + element size ≤ view length` and `view offset + length ≤ buffer
//! length` first, then decodes components from that vector.

use std::borrow::Cow;
use std::path::Path;

use ::gltf::Accessor;
use ::gltf::accessor::{DataType, Dimensions};

use crate::IoError;

/// The most elements one accessor may have (guards allocations for sparse accessors without a
/// buffer view, whose count is not bounded by any data).
pub(crate) const MAX_ELEMENTS: usize = 1 << 26;

/// What the decoder needs: the file name for errors and the loaded buffers.
pub(crate) struct Ctx<'a> {
    pub file: &'a Path,
    pub buffers: &'a [Cow<'a, [u8]>],
}

fn component_size(dt: DataType) -> usize {
    match dt {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

fn describe(a: &Accessor) -> String {
    format!(
        "{:?} of {:?}{}",
        a.dimensions(),
        a.data_type(),
        if a.normalized() { " (normalized)" } else { "" }
    )
}

impl Ctx<'_> {
    fn view_bytes(&self, accessor: usize, view: &::gltf::buffer::View) -> Result<&[u8], IoError> {
        let buffer = self
            .buffers
            .get(view.buffer().index())
            .ok_or_else(|| IoError::Buffer {
                file: self.file.to_path_buf(),
                buffer: view.buffer().index(),
                reason: "was not loaded".into(),
            })?;
        let start = view.offset() as u64;
        let end = start.saturating_add(view.length() as u64);
        if end > buffer.len() as u64 {
            return Err(IoError::AccessorBounds {
                file: self.file.to_path_buf(),
                accessor,
                what: "buffer (through its buffer view)",
                needed: end,
                available: buffer.len() as u64,
            });
        }
        Ok(&buffer[start as usize..end as usize])
    }

    fn bounds(
        &self,
        accessor: usize,
        what: &'static str,
        needed: u64,
        available: usize,
    ) -> Result<(), IoError> {
        if needed > available as u64 {
            Err(IoError::AccessorBounds {
                file: self.file.to_path_buf(),
                accessor,
                what,
                needed,
                available: available as u64,
            })
        } else {
            Ok(())
        }
    }

    /// The accessor's elements, tightly packed (`count · element size` bytes), with sparse
    /// substitution applied. Elements without a buffer view start as zeros (glTF's rule).
    fn gather(&self, a: &Accessor) -> Result<Vec<u8>, IoError> {
        let idx = a.index();
        let elem = a.size();
        let count = a.count();
        if count > MAX_ELEMENTS {
            return Err(IoError::TooLarge {
                file: self.file.to_path_buf(),
                what: format!("accessor {idx} has {count} elements (limit {MAX_ELEMENTS})"),
            });
        }
        let mut out = vec![0u8; count * elem];
        if count == 0 {
            return Ok(out);
        }
        if let Some(view) = a.view() {
            let bytes = self.view_bytes(idx, &view)?;
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(IoError::AccessorType {
                    file: self.file.to_path_buf(),
                    accessor: idx,
                    semantic: "data",
                    found: format!("byteStride {stride} with {elem}-byte elements"),
                    expected: "a stride of at least the element size",
                });
            }
            let offset = a.offset() as u64;
            let needed = (stride as u64)
                .saturating_mul(count as u64 - 1)
                .saturating_add(offset)
                .saturating_add(elem as u64);
            self.bounds(idx, "buffer view", needed, bytes.len())?;
            for (i, dst) in out.chunks_exact_mut(elem).enumerate() {
                let at = offset as usize + i * stride;
                dst.copy_from_slice(&bytes[at..at + elem]);
            }
        }
        if let Some(sparse) = a.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(IoError::IndexOutOfRange {
                    file: self.file.to_path_buf(),
                    context: format!("accessor {idx} sparse count"),
                    index: n as u64,
                    count: count as u64,
                });
            }
            let indices = sparse.indices();
            let ibytes = self.view_bytes(idx, &indices.view())?;
            let isize = indices.index_type().size();
            let ioff = indices.offset() as u64;
            self.bounds(
                idx,
                "sparse indices",
                ioff.saturating_add((n * isize) as u64),
                ibytes.len(),
            )?;
            let values = sparse.values();
            let vbytes = self.view_bytes(idx, &values.view())?;
            let voff = values.offset() as u64;
            self.bounds(
                idx,
                "sparse values",
                voff.saturating_add((n * elem) as u64),
                vbytes.len(),
            )?;
            let ibytes = &ibytes[ioff as usize..ioff as usize + n * isize];
            let vbytes = &vbytes[voff as usize..voff as usize + n * elem];
            for (raw, value) in ibytes.chunks_exact(isize).zip(vbytes.chunks_exact(elem)) {
                let target = match *raw {
                    [b] => u64::from(b),
                    [b0, b1] => u64::from(u16::from_le_bytes([b0, b1])),
                    [b0, b1, b2, b3] => u64::from(u32::from_le_bytes([b0, b1, b2, b3])),
                    _ => u64::MAX,
                };
                if target >= count as u64 {
                    return Err(IoError::IndexOutOfRange {
                        file: self.file.to_path_buf(),
                        context: format!("accessor {idx} sparse indices"),
                        index: target,
                        count: count as u64,
                    });
                }
                let at = target as usize * elem;
                out[at..at + elem].copy_from_slice(value);
            }
        }
        Ok(out)
    }

    /// Reads a float attribute with one of the allowed `dims`; returns the flat components and
    /// the number of components per element. Integer components are converted (normalised ones
    /// to [0, 1] or [−1, 1] as glTF defines), so quantised attributes decode too.
    pub(crate) fn read_floats(
        &self,
        a: &Accessor,
        semantic: &'static str,
        dims: &[Dimensions],
        expected: &'static str,
    ) -> Result<(Vec<f32>, usize), IoError> {
        if !dims.contains(&a.dimensions()) {
            return Err(IoError::AccessorType {
                file: self.file.to_path_buf(),
                accessor: a.index(),
                semantic,
                found: describe(a),
                expected,
            });
        }
        let n = a.dimensions().multiplicity();
        let dt = a.data_type();
        let norm = a.normalized();
        let packed = self.gather(a)?;
        let values = packed
            .chunks_exact(component_size(dt))
            .map(|c| decode_float(dt, norm, c))
            .collect();
        Ok((values, n))
    }

    /// Reads an index accessor (SCALAR of unsigned byte, short or int).
    pub(crate) fn read_indices(&self, a: &Accessor) -> Result<Vec<u32>, IoError> {
        let dt = a.data_type();
        if a.dimensions() != Dimensions::Scalar
            || !matches!(dt, DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(IoError::AccessorType {
                file: self.file.to_path_buf(),
                accessor: a.index(),
                semantic: "indices",
                found: describe(a),
                expected: "SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
            });
        }
        let packed = self.gather(a)?;
        Ok(packed
            .chunks_exact(component_size(dt))
            .map(|c| match *c {
                [b] => u32::from(b),
                [b0, b1] => u32::from(u16::from_le_bytes([b0, b1])),
                [b0, b1, b2, b3] => u32::from_le_bytes([b0, b1, b2, b3]),
                _ => u32::MAX,
            })
            .collect())
    }
}

fn decode_float(dt: DataType, normalized: bool, c: &[u8]) -> f32 {
    match (dt, c) {
        (DataType::F32, &[b0, b1, b2, b3]) => f32::from_le_bytes([b0, b1, b2, b3]),
        (DataType::U32, &[b0, b1, b2, b3]) => u32::from_le_bytes([b0, b1, b2, b3]) as f32,
        (DataType::U8, &[b]) if normalized => f32::from(b) / 255.0,
        (DataType::U8, &[b]) => f32::from(b),
        (DataType::I8, &[b]) if normalized => (f32::from(b as i8) / 127.0).max(-1.0),
        (DataType::I8, &[b]) => f32::from(b as i8),
        (DataType::U16, &[b0, b1]) if normalized => {
            f32::from(u16::from_le_bytes([b0, b1])) / 65535.0
        }
        (DataType::U16, &[b0, b1]) => f32::from(u16::from_le_bytes([b0, b1])),
        (DataType::I16, &[b0, b1]) if normalized => {
            (f32::from(i16::from_le_bytes([b0, b1])) / 32767.0).max(-1.0)
        }
        (DataType::I16, &[b0, b1]) => f32::from(i16::from_le_bytes([b0, b1])),
        // Unreachable: chunks always have the component's size.
        _ => 0.0,
    }
}
