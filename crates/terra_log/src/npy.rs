//! `.npy` reading and writing with errors that name the file.
//!
//! Reading first loads the whole file and checks the header's shape against
//! the bytes actually present, so a corrupt header claiming a huge shape is
//! an error, not an attempted huge allocation.

use std::path::Path;

use ndarray::{Array, Array2, ArrayBase, Data, Ix2};
use ndarray_npy::npy::header::Header;
use ndarray_npy::{ReadNpyExt, ReadableElement, WritableElement, WriteNpyExt};

use crate::{LogError, Result};

const MAGIC: &[u8] = b"\x93NUMPY";

/// Element types we read, with their byte size and a name for messages.
pub trait NpyElement: ReadableElement + WritableElement + Clone {
    /// Bytes per element.
    const SIZE: usize;
    /// NumPy dtype string, e.g. `<f8`.
    const DTYPE: &'static str;
}

impl NpyElement for f64 {
    const SIZE: usize = 8;
    const DTYPE: &'static str = "float64";
}

impl NpyElement for f32 {
    const SIZE: usize = 4;
    const DTYPE: &'static str = "float32";
}

impl NpyElement for u8 {
    const SIZE: usize = 1;
    const DTYPE: &'static str = "uint8";
}

/// Read a 2-D array; `columns` = `Some(c)` requires shape `(N, c)`.
pub fn read_array2<A: NpyElement>(path: &Path, columns: Option<usize>) -> Result<Array2<A>> {
    let expected = match columns {
        Some(c) => format!("{} array of shape (N, {c})", A::DTYPE),
        None => format!("2-D {} array", A::DTYPE),
    };
    let expected_shape = columns.map_or("(rows, cols)".to_owned(), |c| format!("(N, {c})"));
    read_checked(
        path,
        &expected,
        "file listed in the manifest",
        |found| found.len() == 2 && columns.is_none_or(|c| found[1] == c),
        &expected_shape,
    )
}

/// Read an array of any rank; `shape[i]` = `Some(n)` requires that axis to
/// be `n` long. Checks rank, shape and byte count before decoding.
pub fn read_array_nd<A, D>(path: &Path, shape: &[Option<usize>]) -> Result<Array<A, D>>
where
    A: NpyElement,
    D: ndarray::Dimension,
{
    let expected_shape = shape
        .iter()
        .map(|d| d.map_or("N".to_owned(), |n| n.to_string()))
        .collect::<Vec<_>>()
        .join(", ");
    let expected = format!("{} array of shape ({expected_shape})", A::DTYPE);
    read_checked(
        path,
        &expected,
        "camera frame file",
        |found| {
            found.len() == shape.len()
                && found
                    .iter()
                    .zip(shape)
                    .all(|(&n, want)| want.is_none_or(|w| w == n))
        },
        &format!("({expected_shape})"),
    )
}

/// Read `path` as an `.npy` array whose header shape passes `shape_ok`,
/// checking magic, header, shape and the exact data byte count before
/// decoding (allocation follows the bytes present, never the header), and
/// normalizing Fortran order to standard layout. `expected` and
/// `expected_shape` word the errors; `missing_what` names the file when it
/// is absent.
fn read_checked<A, D>(
    path: &Path,
    expected: &str,
    missing_what: &str,
    shape_ok: impl FnOnce(&[usize]) -> bool,
    expected_shape: &str,
) -> Result<Array<A, D>>
where
    A: NpyElement,
    D: ndarray::Dimension,
{
    let npy_err = |message: String| LogError::Npy {
        path: path.to_owned(),
        expected: expected.to_owned(),
        message,
    };
    let bytes = crate::read::read_bytes(path, missing_what)?;
    let data_offset = check_preamble(&bytes).map_err(npy_err)?;
    let header = Header::from_reader(&mut &bytes[..]).map_err(|e| npy_err(e.to_string()))?;
    if !shape_ok(&header.shape) {
        return Err(LogError::Shape {
            path: path.to_owned(),
            found: header.shape.clone(),
            expected: expected_shape.to_owned(),
        });
    }
    let data_len = header
        .shape
        .iter()
        .try_fold(A::SIZE, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| npy_err(format!("shape {:?} overflows", header.shape)))?;
    let present = bytes.len() - data_offset;
    if present < data_len {
        return Err(npy_err(format!(
            "truncated: shape {:?} needs {data_len} data bytes, file has {present}",
            header.shape
        )));
    }
    if present > data_len {
        return Err(npy_err(format!(
            "{} extra bytes after the data of shape {:?}",
            present - data_len,
            header.shape
        )));
    }
    let array = Array::<A, D>::read_npy(&bytes[..]).map_err(|e| npy_err(e.to_string()))?;
    // Normalize Fortran-ordered input to standard layout.
    Ok(if array.is_standard_layout() {
        array
    } else {
        array.as_standard_layout().into_owned()
    })
}

/// Write an array of any rank (NumPy format 1.0, little-endian, C order).
pub fn write_array_nd<A, S, D>(path: &Path, array: &ArrayBase<S, D>) -> Result<()>
where
    A: NpyElement,
    S: Data<Elem = A>,
    D: ndarray::Dimension,
{
    let mut buf = Vec::new();
    array.write_npy(&mut buf).map_err(|e| LogError::Npy {
        path: path.to_owned(),
        expected: format!("{} array", A::DTYPE),
        message: format!("cannot encode: {e}"),
    })?;
    std::fs::write(path, buf).map_err(|e| LogError::io(path, e))
}

/// Validate magic, version and header length; returns the offset of the data.
fn check_preamble(bytes: &[u8]) -> std::result::Result<usize, String> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err("not a NumPy .npy file (bad magic string or too short)".to_owned());
    }
    let major = bytes[6];
    let (header_len, prefix) = match major {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err("truncated header".to_owned());
            }
            let n = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (
                usize::try_from(n).map_err(|_| "header too long".to_owned())?,
                12,
            )
        }
        v => return Err(format!("unsupported .npy format version {v}")),
    };
    let offset = prefix + header_len;
    if offset > bytes.len() {
        return Err(format!(
            "truncated header: {header_len} header bytes announced, {} present",
            bytes.len() - prefix
        ));
    }
    check_header_nesting(&bytes[prefix..offset])?;
    Ok(offset)
}

/// Deepest bracket nesting a header may have. A NumPy header is a flat
/// dict; a structured dtype with sub-array shapes nests 4 deep. The Python
/// literal parser `ndarray_npy` uses backtracks exponentially on deep
/// unclosed brackets (24 `[` took over 10 s), so deeper headers are refused
/// before it sees them.
const MAX_HEADER_NESTING: usize = 8;

fn check_header_nesting(header: &[u8]) -> std::result::Result<(), String> {
    let mut depth = 0usize;
    for &b in header {
        match b {
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_HEADER_NESTING {
                    return Err(format!(
                        "header nests brackets more than {MAX_HEADER_NESTING} deep; not a NumPy header"
                    ));
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

/// Read a `.npy` file of any dtype `ndarray_npy` decodes and any rank,
/// after checking that the data its header announces is exactly the data
/// the file holds — so a header claiming 10^11 rows is an error naming the
/// file, not an allocation of 10^11 rows. Use this for every `.npy` read
/// from user input.
///
/// # Errors
/// [`LogError::Npy`] naming the file: bad magic or header, a dtype that is
/// not a plain `<f8`-style descriptor, a shape whose byte count overflows,
/// or more or fewer data bytes than the shape needs; then any decoding
/// error (wrong dtype or rank for `A`, `D`).
///
/// ```
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("huge.npy");
/// let header = b"{'descr': '<f8', 'fortran_order': False, 'shape': (100000000000, 17), }";
/// let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
/// bytes.extend((header.len() as u16 + 1).to_le_bytes());
/// bytes.extend(header);
/// bytes.push(b'\n');
/// bytes.extend([0u8; 64]);
/// std::fs::write(&path, bytes)?;
/// let err = terra_log::io::read_npy_checked::<f64, ndarray::Ix2>(&path).unwrap_err();
/// assert!(err.to_string().contains("huge.npy"), "{err}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn read_npy_checked<A, D>(path: &Path) -> Result<Array<A, D>>
where
    A: ReadableElement,
    D: ndarray::Dimension,
{
    let npy_err = |message: String| LogError::Npy {
        path: path.to_owned(),
        expected: "a NumPy .npy array".to_owned(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|e| LogError::io(path, e))?;
    let data_offset = check_preamble(&bytes).map_err(npy_err)?;
    let header = Header::from_reader(&mut &bytes[..]).map_err(|e| npy_err(e.to_string()))?;
    // The descriptor prints as a Python literal, e.g. '<f8'.
    let descr = header.type_descriptor.to_string();
    let descr = descr.trim_matches(|c| c == '\'' || c == '"');
    let item_size: usize = descr
        .get(2..)
        .and_then(|n| n.parse().ok())
        .filter(|n| *n > 0)
        .ok_or_else(|| npy_err(format!("unsupported dtype {descr:?}")))?;
    let data_len = header
        .shape
        .iter()
        .try_fold(item_size, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| npy_err(format!("shape {:?} overflows", header.shape)))?;
    let present = bytes.len() - data_offset;
    if present != data_len {
        return Err(npy_err(format!(
            "shape {:?} of {descr} needs {data_len} data bytes, the file has {present}",
            header.shape
        )));
    }
    Array::<A, D>::read_npy(&bytes[..]).map_err(|e| npy_err(e.to_string()))
}

/// Write a 2-D array to `path` (NumPy format 1.0, little-endian, C order).
pub fn write_array2<A, S>(path: &Path, array: &ArrayBase<S, Ix2>) -> Result<()>
where
    A: NpyElement,
    S: Data<Elem = A>,
{
    let mut buf = Vec::new();
    array.write_npy(&mut buf).map_err(|e| LogError::Npy {
        path: path.to_owned(),
        expected: format!("2-D {} array", A::DTYPE),
        message: format!("cannot encode: {e}"),
    })?;
    std::fs::write(path, buf).map_err(|e| LogError::io(path, e))
}

/// Rows of `width` f64 values as an `(N, width)` array.
pub fn rows_to_array(rows: impl ExactSizeIterator<Item = Vec<f64>>, width: usize) -> Array2<f64> {
    let n = rows.len();
    let mut flat = Vec::with_capacity(n * width);
    for row in rows {
        debug_assert_eq!(row.len(), width);
        flat.extend(row);
    }
    // Invariant: every row has `width` values, so the length is n * width.
    Array2::from_shape_vec((n, width), flat).expect("row widths checked above")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corruptions() -> Result<()> {
        let dir = tempfile::tempdir().map_err(|e| LogError::io("tmp", e))?;
        let p = dir.path().join("a.npy");
        let a = rows_to_array([vec![1.0, 2.0], vec![3.0, 4.0]].into_iter(), 2);
        write_array2(&p, &a)?;
        assert_eq!(read_array2::<f64>(&p, Some(2))?, a);
        assert!(matches!(
            read_array2::<f64>(&p, Some(3)),
            Err(LogError::Shape { .. })
        ));
        assert!(matches!(
            read_array2::<f32>(&p, Some(2)),
            Err(LogError::Npy { .. })
        ));
        let bytes = std::fs::read(&p).map_err(|e| LogError::io(&p, e))?;
        for cut in [0, 5, 9, 20, bytes.len() - 1] {
            std::fs::write(&p, &bytes[..cut]).map_err(|e| LogError::io(&p, e))?;
            assert!(
                matches!(read_array2::<f64>(&p, Some(2)), Err(LogError::Npy { .. })),
                "cut {cut}"
            );
        }
        // A header claiming an absurd shape must not allocate.
        let huge = replace_in_header(&bytes, b"(2, 2)", b"(999999999999, 2)");
        std::fs::write(&p, huge).map_err(|e| LogError::io(&p, e))?;
        assert!(read_array2::<f64>(&p, Some(2)).is_err());
        Ok(())
    }

    /// Regression (issue 16 fuzzing): 24 unclosed `[` in a header made the
    /// header parser backtrack for more than 10 s.
    #[test]
    fn deeply_nested_header_is_refused_at_once() -> Result<()> {
        let dir = tempfile::tempdir().map_err(|e| LogError::io("tmp", e))?;
        let p = dir.path().join("nested.npy");
        let a = rows_to_array([vec![1.0, 2.0], vec![3.0, 4.0]].into_iter(), 2);
        write_array2(&p, &a)?;
        let mut bytes = std::fs::read(&p).map_err(|e| LogError::io(&p, e))?;
        // Overwrite the start of the dict, as the fuzzer's byte run did.
        bytes[11..35].fill(b'[');
        std::fs::write(&p, &bytes).map_err(|e| LogError::io(&p, e))?;
        for result in [
            read_array2::<f64>(&p, Some(2)).map(drop),
            read_npy_checked::<f64, ndarray::Ix2>(&p).map(drop),
            read_array_nd::<f64, ndarray::Ix2>(&p, &[None, None]).map(drop),
        ] {
            let text = result.err().map(|e| e.to_string()).unwrap_or_default();
            assert!(
                text.contains("nested.npy") && text.contains("nests"),
                "{text}"
            );
        }
        Ok(())
    }

    /// Replace `from` by `to` in the header, keeping the header length by
    /// eating padding spaces.
    pub(crate) fn replace_in_header(bytes: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
        let at = bytes
            .windows(from.len())
            .position(|w| w == from)
            .expect("pattern in header");
        let mut out = bytes[..at].to_vec();
        out.extend_from_slice(to);
        let rest = &bytes[at + from.len()..];
        let grow = to.len() - from.len();
        // Drop `grow` padding spaces just before the header's final newline.
        let newline = rest
            .iter()
            .position(|&b| b == b'\n')
            .expect("header newline");
        assert!(
            rest[newline - grow..newline].iter().all(|&b| b == b' '),
            "not enough padding"
        );
        out.extend_from_slice(&rest[..newline - grow]);
        out.extend_from_slice(&rest[newline..]);
        out
    }
}
