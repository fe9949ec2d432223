//! PCD files (PCL's Point Cloud Data format, v0.5-0.7) as PCL writes them: `DATA ascii`,
//! `binary` (points one after another) and `binary_compressed` (a u32 compressed size, a u32
//! uncompressed size, then LZF-compressed fields one after another). The reader keeps x, y, z
//! (NaN for invalid points) and colour from an `rgb` or `rgba` field (0x00RRGGBB in 4 bytes);
//! the writer writes the same fields, for exporting measured clouds.

use std::path::Path;

use super::VisionError;

/// A cloud read from a PCD file.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    /// Width: points per row of an organised cloud, or all points.
    pub width: usize,
    /// Height: rows of an organised cloud, 1 when unorganised.
    pub height: usize,
    /// x, y, z (m); NaN marks invalid points of an organised cloud.
    pub points: Vec<[f32; 3]>,
    /// Colour per point, when the file has an `rgb` or `rgba` field.
    pub colours: Option<Vec<[u8; 3]>>,
}

/// The `DATA` kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PcdData {
    /// Text.
    Ascii,
    /// Little-endian records.
    Binary,
    /// LZF-compressed fields.
    BinaryCompressed,
}

#[derive(Debug, Clone)]
struct Field {
    name: String,
    size: usize,
    kind: u8,
    count: usize,
}

#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    width: usize,
    height: usize,
    points: usize,
    data: PcdData,
    data_offset: usize,
}

fn error(path: &Path, reason: impl Into<String>) -> VisionError {
    VisionError::Format {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, VisionError> {
    let mut offset = 0;
    let mut names: Vec<String> = Vec::new();
    let mut sizes: Vec<usize> = Vec::new();
    let mut kinds: Vec<u8> = Vec::new();
    let mut counts: Option<Vec<usize>> = None;
    let (mut width, mut height, mut points) = (None, None, None);
    loop {
        let rest = &bytes[offset..];
        let Some(end) = rest.iter().position(|&b| b == b'\n') else {
            return Err(error(path, "the header ends before a DATA line"));
        };
        let line = std::str::from_utf8(&rest[..end])
            .map_err(|_| error(path, "the header is not text"))?
            .trim();
        offset += end + 1;
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut words = line.split_whitespace();
        let key = words.next().unwrap_or_default().to_ascii_uppercase();
        let values: Vec<&str> = words.collect();
        let numbers = |what: &str| -> Result<Vec<usize>, VisionError> {
            values
                .iter()
                .map(|v| {
                    v.parse::<usize>()
                        .map_err(|_| error(path, format!("{what}: {v:?} is not a count")))
                })
                .collect()
        };
        let one = |what: &str| -> Result<usize, VisionError> {
            match numbers(what)?.as_slice() {
                [n] => Ok(*n),
                _ => Err(error(path, format!("{what} needs one number: {line:?}"))),
            }
        };
        match key.as_str() {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" | "COLUMNS" => names = values.iter().map(|s| s.to_string()).collect(),
            "SIZE" => sizes = numbers("SIZE")?,
            "TYPE" => {
                kinds = values
                    .iter()
                    .map(|v| match *v {
                        "F" | "U" | "I" => Ok(v.as_bytes()[0]),
                        other => Err(error(path, format!("TYPE {other:?} is not F, U or I"))),
                    })
                    .collect::<Result<_, _>>()?
            }
            "COUNT" => counts = Some(numbers("COUNT")?),
            "WIDTH" => width = Some(one("WIDTH")?),
            "HEIGHT" => height = Some(one("HEIGHT")?),
            "POINTS" => points = Some(one("POINTS")?),
            "DATA" => {
                let data = match values.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                    Some("ascii") => PcdData::Ascii,
                    Some("binary") => PcdData::Binary,
                    Some("binary_compressed") => PcdData::BinaryCompressed,
                    other => {
                        return Err(error(
                            path,
                            format!("DATA {other:?} is not ascii, binary or binary_compressed"),
                        ))
                    }
                };
                let counts = counts.unwrap_or_else(|| vec![1; names.len()]);
                if names.is_empty() || sizes.len() != names.len() || kinds.len() != names.len() {
                    return Err(error(
                        path,
                        format!(
                            "FIELDS ({}), SIZE ({}) and TYPE ({}) must list the same number of fields",
                            names.len(),
                            sizes.len(),
                            kinds.len()
                        ),
                    ));
                }
                if counts.len() != names.len() {
                    return Err(error(path, "COUNT must list one number per field"));
                }
                let fields: Vec<Field> = names
                    .iter()
                    .zip(&sizes)
                    .zip(&kinds)
                    .zip(&counts)
                    .map(|(((name, &size), &kind), &count)| Field {
                        name: name.clone(),
                        size,
                        kind,
                        count,
                    })
                    .collect();
                for f in &fields {
                    let ok = match f.kind {
                        b'F' => matches!(f.size, 4 | 8),
                        _ => matches!(f.size, 1 | 2 | 4 | 8),
                    };
                    if !ok || f.count == 0 {
                        return Err(error(
                            path,
                            format!(
                                "field {:?}: SIZE {} TYPE {} COUNT {} is not a PCD type",
                                f.name, f.size, f.kind as char, f.count
                            ),
                        ));
                    }
                }
                let width = width.ok_or_else(|| error(path, "no WIDTH line"))?;
                let height = height.unwrap_or(1);
                let points = points.unwrap_or(width * height);
                if width.checked_mul(height) != Some(points) {
                    return Err(error(
                        path,
                        format!("POINTS {points} is not WIDTH {width} × HEIGHT {height}"),
                    ));
                }
                return Ok(Header {
                    fields,
                    width,
                    height,
                    points,
                    data,
                    data_offset: offset,
                });
            }
            other => return Err(error(path, format!("unknown header line {other:?}"))),
        }
    }
}

/// Where the fields we read sit in a point record.
struct Layout {
    xyz: [(usize, usize, u8); 3],
    colour: Option<usize>,
}

fn layout(path: &Path, fields: &[Field]) -> Result<(Layout, usize), VisionError> {
    let mut offset = 0;
    let mut found: [Option<(usize, usize, u8)>; 3] = [None; 3];
    let mut colour = None;
    for f in fields {
        match f.name.as_str() {
            "x" => found[0] = Some((offset, f.size, f.kind)),
            "y" => found[1] = Some((offset, f.size, f.kind)),
            "z" => found[2] = Some((offset, f.size, f.kind)),
            "rgb" | "rgba" if f.size == 4 => colour = Some(offset),
            _ => {}
        }
        offset += f.size * f.count;
    }
    let missing: Vec<&str> = ["x", "y", "z"]
        .iter()
        .zip(&found)
        .filter(|(_, f)| f.is_none())
        .map(|(n, _)| *n)
        .collect();
    if !missing.is_empty() {
        return Err(error(
            path,
            format!("the cloud has no {} field", missing.join(", ")),
        ));
    }
    let xyz = [
        found[0].unwrap_or_default(),
        found[1].unwrap_or_default(),
        found[2].unwrap_or_default(),
    ];
    Ok((Layout { xyz, colour }, offset))
}

fn value(bytes: &[u8], size: usize, kind: u8) -> f64 {
    let mut b = [0u8; 8];
    b[..size].copy_from_slice(&bytes[..size]);
    match (kind, size) {
        (b'F', 4) => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        (b'F', _) => f64::from_le_bytes(b),
        (b'U', 1) => f64::from(b[0]),
        (b'U', 2) => f64::from(u16::from_le_bytes([b[0], b[1]])),
        (b'U', 4) => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        (b'U', _) => u64::from_le_bytes(b) as f64,
        (_, 1) => f64::from(b[0] as i8),
        (_, 2) => f64::from(i16::from_le_bytes([b[0], b[1]])),
        (_, 4) => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        _ => i64::from_le_bytes(b) as f64,
    }
}

fn unpack_colour(bits: u32) -> [u8; 3] {
    [(bits >> 16) as u8, (bits >> 8) as u8, bits as u8]
}

impl PointCloud {
    /// Reads a PCD file.
    pub fn read_pcd(path: &Path) -> Result<Self, VisionError> {
        let bytes =
            crate::io::read_bounded(path, crate::io::MAX_LARGE_INPUT_BYTES).map_err(|e| {
                VisionError::Io {
                    path: path.to_path_buf(),
                    source: e,
                }
            })?;
        Self::from_pcd_bytes(path, &bytes)
    }

    /// Parses PCD bytes; `path` names the source in errors.
    pub fn from_pcd_bytes(path: &Path, bytes: &[u8]) -> Result<Self, VisionError> {
        let header = parse_header(path, bytes)?;
        let (layout, record) = layout(path, &header.fields)?;
        let n = header.points;
        let body = &bytes[header.data_offset..];
        // capacity from what the data can hold, not what the header declares (a header may
        // declare more points than the file has: the readers then fail on the data, in memory
        // bounded by the file's size)
        let capacity = n.min(body.len().saturating_mul(LZF_MAX_RATIO) / record.max(1));
        let mut points = Vec::with_capacity(capacity);
        let mut colours = layout.colour.map(|_| Vec::with_capacity(capacity));
        match header.data {
            PcdData::Ascii => read_ascii(path, &header, body, &mut points, &mut colours)?,
            PcdData::Binary => {
                let need = record
                    .checked_mul(n)
                    .ok_or_else(|| error(path, "POINTS is too large"))?;
                if body.len() < need {
                    return Err(error(
                        path,
                        format!(
                            "binary data holds {} bytes but {n} points of {record} bytes need {need}",
                            body.len()
                        ),
                    ));
                }
                for p in body[..need].chunks_exact(record) {
                    let [x, y, z] = layout
                        .xyz
                        .map(|(o, size, kind)| value(&p[o..], size, kind) as f32);
                    points.push([x, y, z]);
                    if let (Some(c), Some(o)) = (colours.as_mut(), layout.colour) {
                        c.push(unpack_colour(u32::from_le_bytes([
                            p[o],
                            p[o + 1],
                            p[o + 2],
                            p[o + 3],
                        ])));
                    }
                }
            }
            PcdData::BinaryCompressed => {
                let data = decompress(path, body, record, n)?;
                // Fields one after another: field at record offset o starts at o·n.
                for i in 0..n {
                    let [x, y, z] = layout
                        .xyz
                        .map(|(o, size, kind)| value(&data[o * n + i * size..], size, kind) as f32);
                    points.push([x, y, z]);
                    if let (Some(c), Some(o)) = (colours.as_mut(), layout.colour) {
                        let at = o * n + i * 4;
                        c.push(unpack_colour(u32::from_le_bytes([
                            data[at],
                            data[at + 1],
                            data[at + 2],
                            data[at + 3],
                        ])));
                    }
                }
            }
        }
        Ok(Self {
            width: header.width,
            height: header.height,
            points,
            colours,
        })
    }

    /// Points with finite coordinates.
    pub fn valid_points(&self) -> usize {
        self.points
            .iter()
            .filter(|p| p.iter().all(|c| c.is_finite()))
            .count()
    }

    /// Writes the cloud as PCD v0.7 (fields x y z, and rgb when there is colour), atomically.
    pub fn write_pcd(&self, path: &Path, data: PcdData) -> Result<(), VisionError> {
        let n = self.points.len();
        if self.width * self.height != n {
            return Err(VisionError::Mismatch(format!(
                "{} points are not {} × {}",
                n, self.width, self.height
            )));
        }
        if self.colours.as_ref().is_some_and(|c| c.len() != n) {
            return Err(VisionError::Mismatch(
                "one colour per point is needed".into(),
            ));
        }
        let colour_bits = |i: usize| -> Option<u32> {
            self.colours.as_ref().map(|c| {
                let [r, g, b] = c[i];
                (u32::from(r) << 16) | (u32::from(g) << 8) | u32::from(b)
            })
        };
        let with_colour = self.colours.is_some();
        let mut out = Vec::new();
        let (fields, sizes, types, counts) = if with_colour {
            ("x y z rgb", "4 4 4 4", "F F F U", "1 1 1 1")
        } else {
            ("x y z", "4 4 4", "F F F", "1 1 1")
        };
        let kind = match data {
            PcdData::Ascii => "ascii",
            PcdData::Binary => "binary",
            PcdData::BinaryCompressed => "binary_compressed",
        };
        out.extend_from_slice(
            format!(
                "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {sizes}\nTYPE {types}\nCOUNT {counts}\nWIDTH {}\nHEIGHT {}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {kind}\n",
                self.width, self.height
            )
            .as_bytes(),
        );
        match data {
            PcdData::Ascii => {
                for (i, p) in self.points.iter().enumerate() {
                    let mut line = format!("{} {} {}", p[0], p[1], p[2]);
                    if let Some(bits) = colour_bits(i) {
                        line.push_str(&format!(" {bits}"));
                    }
                    line.push('\n');
                    out.extend_from_slice(line.to_ascii_lowercase().as_bytes());
                }
            }
            PcdData::Binary => {
                for (i, p) in self.points.iter().enumerate() {
                    for c in p {
                        out.extend_from_slice(&c.to_le_bytes());
                    }
                    if let Some(bits) = colour_bits(i) {
                        out.extend_from_slice(&bits.to_le_bytes());
                    }
                }
            }
            PcdData::BinaryCompressed => {
                let mut raw = Vec::with_capacity(n * 16);
                for k in 0..3 {
                    for p in &self.points {
                        raw.extend_from_slice(&p[k].to_le_bytes());
                    }
                }
                if with_colour {
                    for i in 0..n {
                        raw.extend_from_slice(&colour_bits(i).unwrap_or(0).to_le_bytes());
                    }
                }
                let compressed = lzf::compress(&raw).map_err(|e| {
                    VisionError::Mismatch(format!(
                        "the cloud does not LZF-compress ({e:?}); write it as binary"
                    ))
                })?;
                out.extend_from_slice(&(compressed.len() as u32).to_le_bytes());
                out.extend_from_slice(&(raw.len() as u32).to_le_bytes());
                out.extend_from_slice(&compressed);
            }
        }
        crate::io::write_atomic(path, &out)?;
        Ok(())
    }
}

fn read_ascii(
    path: &Path,
    header: &Header,
    body: &[u8],
    points: &mut Vec<[f32; 3]>,
    colours: &mut Option<Vec<[u8; 3]>>,
) -> Result<(), VisionError> {
    let text = std::str::from_utf8(body).map_err(|_| error(path, "ascii data is not text"))?;
    // Column of each field's first value.
    let mut column = Vec::with_capacity(header.fields.len());
    let mut at = 0;
    for f in &header.fields {
        column.push(at);
        at += f.count;
    }
    let columns = at;
    let find = |name: &str| header.fields.iter().position(|f| f.name == name);
    let xyz = [find("x"), find("y"), find("z")].map(|i| i.map(|i| column[i]).unwrap_or(0));
    let colour = header
        .fields
        .iter()
        .position(|f| (f.name == "rgb" || f.name == "rgba") && f.size == 4)
        .map(|i| (column[i], header.fields[i].kind));
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    for i in 0..header.points {
        let line = lines.next().ok_or_else(|| {
            error(
                path,
                format!("ascii data ends after {i} of {} points", header.points),
            )
        })?;
        let words: Vec<&str> = line.split_whitespace().collect();
        if words.len() != columns {
            return Err(error(
                path,
                format!(
                    "ascii point {i} has {} values, the header says {columns}",
                    words.len()
                ),
            ));
        }
        let number = |c: usize| -> Result<f64, VisionError> {
            words[c].parse::<f64>().map_err(|_| {
                error(
                    path,
                    format!("ascii point {i}: {:?} is not a number", words[c]),
                )
            })
        };
        points.push([
            number(xyz[0])? as f32,
            number(xyz[1])? as f32,
            number(xyz[2])? as f32,
        ]);
        if let (Some(c), Some((col, kind))) = (colours.as_mut(), colour) {
            let v = number(col)?;
            // PCL writes a float-typed rgb as the float whose bits are the packed colour.
            let bits = if kind == b'F' {
                (v as f32).to_bits()
            } else {
                v as u32
            };
            c.push(unpack_colour(bits));
        }
    }
    Ok(())
}

/// The most bytes LZF unpacks from one: a 3-byte back-reference copies at most 264 bytes.
const LZF_MAX_RATIO: usize = 90;

fn decompress(path: &Path, body: &[u8], record: usize, n: usize) -> Result<Vec<u8>, VisionError> {
    if body.len() < 8 {
        return Err(error(path, "binary_compressed data has no size words"));
    }
    let compressed = u32::from_le_bytes([body[0], body[1], body[2], body[3]]) as usize;
    let uncompressed = u32::from_le_bytes([body[4], body[5], body[6], body[7]]) as usize;
    let need = record
        .checked_mul(n)
        .ok_or_else(|| error(path, "POINTS is too large"))?;
    if uncompressed != need {
        return Err(error(
            path,
            format!(
                "binary_compressed data unpacks to {uncompressed} bytes but {n} points of {record} bytes need {need}"
            ),
        ));
    }
    if uncompressed > compressed.saturating_mul(LZF_MAX_RATIO).saturating_add(64) {
        return Err(error(
            path,
            format!(
                "binary_compressed data declares {uncompressed} bytes from {compressed}, more than LZF can unpack"
            ),
        ));
    }
    if body.len() - 8 < compressed {
        return Err(error(
            path,
            format!(
                "binary_compressed data is truncated: {} of {compressed} bytes",
                body.len() - 8
            ),
        ));
    }
    if need == 0 {
        return Ok(Vec::new());
    }
    let data = lzf::decompress(&body[8..8 + compressed], uncompressed)
        .map_err(|e| error(path, format!("LZF data is corrupt: {e:?}")))?;
    if data.len() != uncompressed {
        return Err(error(
            path,
            format!(
                "LZF data unpacked to {} bytes, not {uncompressed}",
                data.len()
            ),
        ));
    }
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud() -> PointCloud {
        PointCloud {
            width: 3,
            height: 2,
            points: vec![
                [0.1, 0.2, 1.0],
                [f32::NAN, f32::NAN, f32::NAN],
                [-0.5, 0.25, 2.5],
                [0.0, 0.0, 0.75],
                [1.0, -1.0, 3.0],
                [0.125, 0.5, 1.25],
            ],
            colours: Some(vec![
                [255, 0, 0],
                [0, 0, 0],
                [0, 255, 0],
                [1, 2, 3],
                [9, 8, 7],
                [200, 30, 20],
            ]),
        }
    }

    fn same(a: &PointCloud, b: &PointCloud) -> bool {
        a.width == b.width
            && a.height == b.height
            && a.colours == b.colours
            && a.points.iter().zip(&b.points).all(|(p, q)| {
                p.iter()
                    .zip(q)
                    .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
            })
    }

    #[test]
    fn every_data_kind_round_trips() {
        let dir = tempfile::tempdir().expect("temp dir");
        for data in [PcdData::Ascii, PcdData::Binary, PcdData::BinaryCompressed] {
            let path = dir.path().join(format!("{data:?}.pcd"));
            let mut c = cloud();
            if data == PcdData::BinaryCompressed {
                // Large enough to compress.
                c.points = c.points.repeat(100);
                c.colours = c.colours.map(|v| v.repeat(100));
                c.width = 30;
                c.height = 20;
            }
            c.write_pcd(&path, data).expect("write");
            let back = PointCloud::read_pcd(&path).expect("read");
            assert!(same(&c, &back), "{data:?}");
            assert_eq!(back.valid_points(), c.valid_points());
        }
    }

    #[test]
    fn a_float_rgb_ascii_file_as_pcl_writes_it() {
        let packed = f32::from_bits(0x0034_5678);
        let text = format!("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0.5 0.25 1 {packed:e}\nnan nan nan 0\n");
        let c = PointCloud::from_pcd_bytes(Path::new("t.pcd"), text.as_bytes()).expect("read");
        assert_eq!(c.points[0], [0.5, 0.25, 1.0]);
        assert!(c.points[1][0].is_nan());
        // The colour is the float whose bits are 0x00345678 (PCL's packed rgb).
        assert_eq!(c.colours.expect("rgb")[0], [0x34, 0x56, 0x78]);
    }

    #[test]
    fn bad_files_name_what_is_wrong() {
        let p = Path::new("bad.pcd");
        let cases: [(&str, &str); 6] = [
            (
                "FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n",
                "no z field",
            ),
            (
                "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
                "same number",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n",
                "ends after 1",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n",
                "not WIDTH",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA binary\n\0\0\0\0",
                "need 24",
            ),
            (
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA weird\n",
                "not ascii, binary",
            ),
        ];
        for (text, expected) in cases {
            let err = PointCloud::from_pcd_bytes(p, text.as_bytes()).expect_err(expected);
            assert!(err.to_string().contains(expected), "{expected:?}: {err}");
        }
        let mut compressed =
            b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA binary_compressed\n"
                .to_vec();
        compressed.extend_from_slice(&50u32.to_le_bytes());
        compressed.extend_from_slice(&12u32.to_le_bytes());
        compressed.extend_from_slice(&[1, 2, 3]);
        let err = PointCloud::from_pcd_bytes(p, &compressed).expect_err("truncated");
        assert!(err.to_string().contains("truncated"), "{err}");
    }
}
