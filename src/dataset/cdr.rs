//! OMG CDR (little-endian, XCDR1 with the 4-byte encapsulation header `00 01 00 00`), the
//! serialisation of ROS 2 messages in MCAP files. Primitives are aligned to their size relative
//! to the end of the encapsulation header; strings are a `u32` length (including the NUL) and
//! the bytes with a NUL; sequences a `u32` count and the elements.

use super::DatasetError;

/// Builds one CDR message.
#[derive(Debug, Clone)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// A message with the little-endian encapsulation header.
    pub fn new() -> Self {
        Self {
            buf: vec![0x00, 0x01, 0x00, 0x00],
        }
    }

    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }

    /// `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `string`.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// `string[]`.
    pub fn strings(&mut self, v: &[String]) {
        self.u32(v.len() as u32);
        for s in v {
            self.string(s);
        }
    }

    /// `float64[]`.
    pub fn f64s(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        if !v.is_empty() {
            self.align(8);
        }
        for &x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// `uint8` (and `bool`, as 0 or 1).
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// `uint8[]`.
    pub fn bytes(&mut self, v: &[u8]) {
        self.u32(v.len() as u32);
        self.buf.extend_from_slice(v);
    }

    /// `float64[N]`, a fixed-size array: no count, the elements only.
    pub fn f64_array(&mut self, v: &[f64]) {
        if !v.is_empty() {
            self.align(8);
        }
        for &x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// The bytes.
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads one CDR message, every read bounds-checked.
#[derive(Debug, Clone)]
pub struct CdrReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header (only little-endian CDR is accepted).
    pub fn new(buf: &'a [u8]) -> Result<Self, DatasetError> {
        match buf.get(..4) {
            Some([0x00, 0x01, _, _]) => Ok(Self { buf, pos: 4 }),
            Some(h) => Err(DatasetError::Decode {
                what: format!(
                    "CDR encapsulation {h:02x?} (only little-endian CDR, 00 01, is read)"
                ),
            }),
            None => Err(DatasetError::Decode {
                what: "message shorter than the CDR header".into(),
            }),
        }
    }

    fn align(&mut self, n: usize) {
        let rel = self.pos - 4;
        self.pos += (n - rel % n) % n;
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], DatasetError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(e) => {
                let s = &self.buf[self.pos..e];
                self.pos = e;
                Ok(s)
            }
            None => Err(DatasetError::Decode {
                what: format!(
                    "{what}: needs {n} bytes at offset {}, message has {}",
                    self.pos,
                    self.buf.len()
                ),
            }),
        }
    }

    /// `int32`.
    pub fn i32(&mut self) -> Result<i32, DatasetError> {
        self.align(4);
        let b = self.take(4, "int32")?;
        Ok(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// `uint32`.
    pub fn u32(&mut self) -> Result<u32, DatasetError> {
        self.align(4);
        let b = self.take(4, "uint32")?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// `float64`.
    pub fn f64(&mut self) -> Result<f64, DatasetError> {
        self.align(8);
        let b = self.take(8, "float64")?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_le_bytes(a))
    }

    /// A sequence length, checked against the bytes left (each element needs `min_size`).
    fn count(&mut self, min_size: usize, what: &str) -> Result<usize, DatasetError> {
        let n = self.u32()? as usize;
        let left = self.buf.len().saturating_sub(self.pos);
        if n.saturating_mul(min_size) > left {
            return Err(DatasetError::Decode {
                what: format!("{what}: declares {n} elements, only {left} bytes left"),
            });
        }
        Ok(n)
    }

    /// `string`.
    pub fn string(&mut self) -> Result<String, DatasetError> {
        let n = self.count(1, "string")?;
        let b = self.take(n, "string")?;
        let body = b.strip_suffix(&[0]).unwrap_or(b);
        String::from_utf8(body.to_vec()).map_err(|_| DatasetError::Decode {
            what: "string is not UTF-8".into(),
        })
    }

    /// `string[]`.
    pub fn strings(&mut self) -> Result<Vec<String>, DatasetError> {
        let n = self.count(5, "string[]")?;
        (0..n).map(|_| self.string()).collect()
    }

    /// `float64[]`.
    pub fn f64s(&mut self) -> Result<Vec<f64>, DatasetError> {
        let n = self.count(8, "float64[]")?;
        if n > 0 {
            self.align(8);
        }
        (0..n).map(|_| self.f64()).collect()
    }

    /// `uint8` (and `bool`).
    pub fn u8(&mut self) -> Result<u8, DatasetError> {
        Ok(self.take(1, "uint8")?[0])
    }

    /// `uint8[]`.
    pub fn bytes(&mut self) -> Result<&'a [u8], DatasetError> {
        let n = self.count(1, "uint8[]")?;
        self.take(n, "uint8[]")
    }

    /// `float64[N]`.
    pub fn f64_array(&mut self, n: usize) -> Result<Vec<f64>, DatasetError> {
        (0..n).map(|_| self.f64()).collect()
    }
}
