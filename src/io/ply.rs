//! PLY reader (crate `ply-rs-bw`, typed elements through its `PropertyAccess`).
//!
//! * ascii, `binary_little_endian` and `binary_big_endian`; `x y z` of any scalar
//!   type (float and double in practice); other vertex properties are ignored.
//! * No `face` element: scattered points ([`InputKind::PlyPoints`]).
//! * `element face` with `vertex_indices` (or `vertex_index`), a list of any
//!   integer type: a range mesh ([`InputKind::PlyMesh`]).
//! * Stanford `element range_grid` (a list of 0 or 1 vertex index per cell, cells in
//!   row-major order, `obj_info num_cols` / `obj_info num_rows`): an organized view
//!   ([`InputKind::PlyGrid`]). In the Stanford scans row 0 is the *bottom* scanline:
//!   `y` grows with the row index (see `docs/INPUTS.md`).
//!
//! The header is cleaned before the crate sees it (the Stanford scans carry
//! non-standard `bye` lines), and every element's announced count is checked
//! against the bytes that remain before any record is read, so a hostile header
//! cannot make us allocate. Records are then read one at a time with the crate's
//! per-element API, so that errors name the element and the record.

use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    ElementDef, Encoding, Header, PropertyAccess, PropertyAccessResult, PropertyType, ScalarType,
};

use super::{ReadError, ReadParams, one_line};
use crate::geom::{cross, norm, sub};
use crate::view::{InputKind, P3, RangeView, ViewBuilder};

/// How far away the assumed viewpoint of a range grid is, in bounding-box
/// diagonals from the centroid.
const ASSUMED_VIEWPOINT_DIAGONALS: f64 = 10.0;

/// Reads one PLY file (already in memory) into its view.
pub(super) fn read(name: &str, bytes: &[u8], params: &ReadParams) -> Result<RangeView, ReadError> {
    let err = |element: Option<&str>, index: Option<u64>, message: String| ReadError::Ply {
        path: name.to_string(),
        element: element.map(str::to_string),
        index,
        message,
    };
    let split = split_header(bytes).map_err(|m| err(None, None, m))?;
    let header = Parser::<Skip>::new()
        .read_header(&mut Reader::new(split.header.as_bytes()))
        .map_err(|e| err(None, None, format!("bad header: {}", one_line(e))))?;
    check_sizes(&header, split.payload.len() as u64)
        .map_err(|e| err(Some(&e.element), None, e.message))?;
    let data =
        read_body(&header, split.payload).map_err(|e| err(Some(&e.element), e.index, e.message))?;
    let vp = params.viewpoint;
    let result = if let Some(faces) = &data.faces {
        build_mesh(&data.vertices, faces, vp)
    } else if let Some(cells) = &data.grid {
        let size = grid_size(&header, cells.len()).map_err(|m| err(Some("range_grid"), None, m))?;
        build_grid(&data.vertices, cells, size, vp)
    } else {
        Ok(ViewBuilder::from_points(
            InputKind::PlyPoints,
            vp.unwrap_or([0.0; 3]),
            data.vertices,
        ))
    };
    let builder = result.map_err(|e| err(Some(&e.element), e.index, e.message))?;
    builder.finish().map_err(|source| ReadError::View {
        path: name.to_string(),
        source,
    })
}

/// A problem located at an element (and maybe a record) of the file.
#[derive(Debug)]
struct Located {
    element: String,
    index: Option<u64>,
    message: String,
}

impl Located {
    fn new(element: &str, index: Option<u64>, message: impl Into<String>) -> Located {
        Located {
            element: element.to_string(),
            index,
            message: message.into(),
        }
    }
}

/// The cleaned header text and the bytes after `end_header`.
#[derive(Debug)]
struct Split<'a> {
    header: String,
    payload: &'a [u8],
}

/// Cuts the header off and cleans it: drops blank lines and the non-standard
/// `bye` lines of the Stanford scans, normalises line ends, and rejects element
/// names declared twice (the crate would silently merge them).
fn split_header(bytes: &[u8]) -> Result<Split<'_>, String> {
    let mut header = String::new();
    let mut names: Vec<&str> = Vec::new();
    let mut pos = 0;
    while pos < bytes.len() {
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i + 1);
        let raw = std::str::from_utf8(&bytes[pos..end])
            .map_err(|_| "header line is not text".to_string())?;
        pos = end;
        let line = raw.trim();
        if line.is_empty() || line == "bye" {
            continue;
        }
        if let Some(rest) = line.strip_prefix("element ") {
            let element = rest.split_whitespace().next().unwrap_or("");
            if names.contains(&element) {
                return Err(format!("element {element} is declared twice"));
            }
            names.push(element);
        }
        header.push_str(line);
        header.push('\n');
        if line == "end_header" {
            return Ok(Split {
                header,
                payload: &bytes[pos..],
            });
        }
    }
    Err("header has no end_header line".to_string())
}

fn scalar_size(t: &ScalarType) -> u64 {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// The fewest bytes one record of `def` can take: binary, the scalars plus the
/// list counts (empty lists); ascii, one digit and one separator per property.
fn min_record_bytes(def: &ElementDef, encoding: Encoding) -> u64 {
    let n = match encoding {
        Encoding::Ascii => 2 * def.properties.len() as u64,
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => def
            .properties
            .values()
            .map(|p| match &p.data_type {
                PropertyType::Scalar(t) | PropertyType::List(t, _) => scalar_size(t),
            })
            .sum(),
    };
    n.max(1)
}

/// Checks every element's announced count against the bytes that remain, in
/// file order, before anything is read or allocated.
fn check_sizes(header: &Header, payload_len: u64) -> Result<(), Located> {
    // The last ascii token needs no separator after it.
    let mut left = payload_len + u64::from(header.encoding == Encoding::Ascii);
    for (name, def) in &header.elements {
        let min = min_record_bytes(def, header.encoding);
        let count = def.count as u64;
        let need = count.saturating_mul(min);
        if need > left {
            return Err(Located::new(
                name,
                None,
                format!(
                    "element {name} announces {count} records but the file holds at most {}",
                    left / min
                ),
            ));
        }
        left -= need;
    }
    Ok(())
}

/// The payload, read one record at a time.
struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    encoding: Encoding,
}

/// Parses an ascii record of scalar properties with Rust's number syntax, which
/// accepts `nan`, `inf` and `-inf`. `None` when the record has lists, the wrong
/// number of tokens, or a token that is not a number.
fn ascii_non_finite<E: PropertyAccess>(line: &str, def: &ElementDef) -> Option<E> {
    let tokens: Vec<&str> = line.split_whitespace().collect();
    if tokens.len() != def.properties.len()
        || !tokens
            .iter()
            .any(|t| t.bytes().any(|b| b.is_ascii_alphabetic()))
    {
        return None;
    }
    let mut e = E::new();
    for ((name, prop), tok) in def.properties.iter().zip(tokens) {
        let PropertyType::Scalar(t) = &prop.data_type else {
            return None;
        };
        let name = name.as_str();
        let result = match t {
            ScalarType::Float => e.set_float(name, tok.parse().ok()?),
            ScalarType::Double => e.set_double(name, tok.parse().ok()?),
            ScalarType::Char => e.set_char(name, tok.parse().ok()?),
            ScalarType::UChar => e.set_uchar(name, tok.parse().ok()?),
            ScalarType::Short => e.set_short(name, tok.parse().ok()?),
            ScalarType::UShort => e.set_ushort(name, tok.parse().ok()?),
            ScalarType::Int => e.set_int(name, tok.parse().ok()?),
            ScalarType::UInt => e.set_uint(name, tok.parse().ok()?),
        };
        if result == PropertyAccessResult::UnsupportedType {
            return None;
        }
    }
    Some(e)
}

impl Body<'_> {
    fn next<E: PropertyAccess>(
        &mut self,
        parser: &Parser<E>,
        def: &ElementDef,
    ) -> Result<E, String> {
        let rest = &self.bytes[self.pos..];
        match self.encoding {
            Encoding::Ascii => {
                // Skip blank lines between records.
                let skip = rest.iter().take_while(|b| b.is_ascii_whitespace()).count();
                let rest = &rest[skip..];
                if rest.is_empty() {
                    return Err("unexpected end of file".to_string());
                }
                let len = rest
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(rest.len(), |i| i + 1);
                self.pos += skip + len;
                let line = std::str::from_utf8(&rest[..len])
                    .map_err(|_| "record is not text".to_string())?;
                parser.read_ascii_element(line, def).or_else(|e| {
                    // ply-rs's grammar has no `nan` or `inf`; such records hold
                    // invalid returns, to be dropped and counted, not errors.
                    ascii_non_finite(line, def)
                        .ok_or_else(|| format!("bad record '{}': {}", line.trim(), one_line(e)))
                })
            }
            Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
                let mut cursor = rest;
                let result = if self.encoding == Encoding::BinaryLittleEndian {
                    parser.read_little_endian_element(&mut cursor, def)
                } else {
                    parser.read_big_endian_element(&mut cursor, def)
                };
                self.pos += rest.len() - cursor.len();
                result.map_err(|e| {
                    if e.kind() == std::io::ErrorKind::UnexpectedEof {
                        "unexpected end of file".to_string()
                    } else {
                        one_line(e)
                    }
                })
            }
        }
    }

    /// Reads all `def.count` records of an element, handing each to `each`.
    fn each<E: PropertyAccess>(
        &mut self,
        def: &ElementDef,
        mut each: impl FnMut(u64, E) -> Result<(), String>,
    ) -> Result<(), Located> {
        let parser = Parser::<E>::new();
        for i in 0..def.count as u64 {
            let record = self
                .next(&parser, def)
                .map_err(|m| Located::new(&def.name, Some(i), m))?;
            each(i, record).map_err(|m| Located::new(&def.name, Some(i), m))?;
        }
        Ok(())
    }
}

/// Where `x`, `y`, `z` sit in a binary record of scalars.
#[derive(Debug, Clone)]
struct Field {
    offset: usize,
    kind: ScalarType,
}

/// Decodes one binary scalar as `f64` (as the `Vertex` accessor converts them).
fn decode(kind: ScalarType, b: &[u8], big: bool) -> f64 {
    macro_rules! num {
        ($t:ty, $n:expr) => {{
            let mut a = [0u8; $n];
            a.copy_from_slice(&b[..$n]);
            let v = if big {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            };
            f64::from(v)
        }};
    }
    match kind {
        ScalarType::Char => num!(i8, 1),
        ScalarType::UChar => num!(u8, 1),
        ScalarType::Short => num!(i16, 2),
        ScalarType::UShort => num!(u16, 2),
        ScalarType::Int => num!(i32, 4),
        ScalarType::UInt => num!(u32, 4),
        ScalarType::Float => num!(f32, 4),
        ScalarType::Double => num!(f64, 8),
    }
}

impl Body<'_> {
    /// Binary vertex records of scalars only have a fixed size: decode `x y z`
    /// straight from the bytes, one pass, instead of one crate call per record
    /// (45 times the hand-decoding floor, docs/INPUTS.md). Returns `false` (and
    /// reads nothing) for ascii files or records with a list property, which go
    /// through the crate.
    fn binary_vertices(&mut self, def: &ElementDef, out: &mut Vec<P3>) -> Result<bool, Located> {
        let big = match self.encoding {
            Encoding::BinaryLittleEndian => false,
            Encoding::BinaryBigEndian => true,
            Encoding::Ascii => return Ok(false),
        };
        let mut size = 0usize;
        let mut fields: [Option<Field>; 3] = [None, None, None];
        for (name, prop) in &def.properties {
            let PropertyType::Scalar(kind) = &prop.data_type else {
                return Ok(false);
            };
            if let Some(slot) = ["x", "y", "z"].iter().position(|a| a == name) {
                fields[slot] = Some(Field {
                    offset: size,
                    kind: kind.clone(),
                });
            }
            size += scalar_size(kind) as usize;
        }
        let [Some(fx), Some(fy), Some(fz)] = fields else {
            return Ok(false);
        };
        let rest = &self.bytes[self.pos..];
        let complete = rest.len() / size.max(1);
        if complete < def.count {
            return Err(Located::new(
                &def.name,
                Some(complete as u64),
                "unexpected end of file",
            ));
        }
        let records = rest.chunks_exact(size).take(def.count);
        let all_float = [&fx, &fy, &fz].iter().all(|f| f.kind == ScalarType::Float);
        if all_float && !big {
            // The common case (scanner exports), without a type dispatch per value.
            let f = |r: &[u8], o: usize| {
                f64::from(f32::from_le_bytes([r[o], r[o + 1], r[o + 2], r[o + 3]]))
            };
            out.extend(records.map(|r| [f(r, fx.offset), f(r, fy.offset), f(r, fz.offset)]));
        } else {
            out.extend(records.map(|r| {
                [
                    decode(fx.kind.clone(), &r[fx.offset..], big),
                    decode(fy.kind.clone(), &r[fy.offset..], big),
                    decode(fz.kind.clone(), &r[fz.offset..], big),
                ]
            }));
        }
        self.pos += size * def.count;
        Ok(true)
    }
}

/// A record of an element we do not use.
#[derive(Debug, Default)]
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

/// A vertex record: only `x y z` are kept.
#[derive(Debug, Default)]
struct Vertex {
    p: P3,
}

impl Vertex {
    fn put(&mut self, name: &str, v: impl Into<f64>) -> PropertyAccessResult {
        let v = v.into();
        let slot = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return PropertyAccessResult::Ignored,
        };
        self.p[slot] = v;
        PropertyAccessResult::Set
    }
}

/// The `PropertyAccess` setters of one record type: each hands its value to the
/// record's `$to` method (which takes any value convertible to what it keeps).
macro_rules! setters {
    ($to:ident: $($set:ident $t:ty),* $(,)?) => {
        $(fn $set(&mut self, name: &str, v: $t) -> PropertyAccessResult {
            self.$to(name, v)
        })*
    };
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }
    setters!(put: set_float f32, set_double f64, set_char i8, set_uchar u8,
        set_short i16, set_ushort u16, set_int i32, set_uint u32);
}

/// A record holding a list of vertex indices (`face`, `range_grid`).
#[derive(Debug, Default)]
struct Indices {
    list: Vec<i64>,
}

impl Indices {
    fn take<T: Into<i64>>(&mut self, name: &str, v: Vec<T>) -> PropertyAccessResult {
        if is_index_list(name) {
            self.list.clear();
            self.list.extend(v.into_iter().map(Into::into));
            PropertyAccessResult::Set
        } else {
            PropertyAccessResult::Ignored
        }
    }
}

fn is_index_list(name: &str) -> bool {
    name == "vertex_indices" || name == "vertex_index"
}

impl PropertyAccess for Indices {
    fn new() -> Self {
        Indices::default()
    }
    setters!(take: set_list_char Vec<i8>, set_list_uchar Vec<u8>, set_list_short Vec<i16>,
        set_list_ushort Vec<u16>, set_list_int Vec<i32>, set_list_uint Vec<u32>);
}

/// Checks that `def` has the scalar `x y z` a vertex needs.
fn check_vertex_def(def: &ElementDef) -> Result<(), Located> {
    for axis in ["x", "y", "z"] {
        match def.properties.get(axis).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(_)) => {}
            Some(PropertyType::List(..)) => {
                return Err(Located::new(
                    &def.name,
                    None,
                    format!("property {axis} is a list"),
                ));
            }
            None => {
                return Err(Located::new(
                    &def.name,
                    None,
                    format!("has no property {axis}"),
                ));
            }
        }
    }
    Ok(())
}

/// Checks that `def` has an integer list of vertex indices.
fn check_index_def(def: &ElementDef) -> Result<(), Located> {
    let list = def.properties.values().find(|p| is_index_list(&p.name));
    match list.map(|p| &p.data_type) {
        Some(PropertyType::List(_, ScalarType::Float | ScalarType::Double)) => Err(Located::new(
            &def.name,
            None,
            "vertex indices are floating point; expected an integer list",
        )),
        Some(PropertyType::List(..)) => Ok(()),
        Some(PropertyType::Scalar(_)) => Err(Located::new(
            &def.name,
            None,
            "vertex indices are a scalar; expected a list",
        )),
        None => Err(Located::new(
            &def.name,
            None,
            "has no list property vertex_indices (or vertex_index)",
        )),
    }
}

/// What the payload held.
#[derive(Debug, Default)]
struct Data {
    vertices: Vec<P3>,
    /// Polygons, as flat input vertex indices and their start offsets.
    faces: Option<Polygons>,
    /// Vertex index per grid cell (`None`: empty cell).
    grid: Option<Vec<Option<i64>>>,
}

/// Polygons stored flat.
#[derive(Debug, Default)]
struct Polygons {
    indices: Vec<i64>,
    starts: Vec<usize>,
}

impl Polygons {
    fn get(&self, i: usize) -> &[i64] {
        let end = self
            .starts
            .get(i + 1)
            .copied()
            .unwrap_or(self.indices.len());
        &self.indices[self.starts[i]..end]
    }
}

/// Reads every element in file order. Counts were checked by [`check_sizes`], so
/// reserving for them is bounded by the file size.
fn read_body(header: &Header, payload: &[u8]) -> Result<Data, Located> {
    let mut body = Body {
        bytes: payload,
        pos: 0,
        encoding: header.encoding,
    };
    let mut data = Data::default();
    let mut seen_vertex = false;
    for (name, def) in &header.elements {
        match name.as_str() {
            "vertex" => {
                check_vertex_def(def)?;
                seen_vertex = true;
                data.vertices.reserve(def.count);
                if !body.binary_vertices(def, &mut data.vertices)? {
                    body.each(def, |_, v: Vertex| {
                        data.vertices.push(v.p);
                        Ok(())
                    })?;
                }
            }
            "face" => {
                check_index_def(def)?;
                let mut polys = Polygons::default();
                polys.starts.reserve(def.count);
                body.each(def, |_, f: Indices| {
                    polys.starts.push(polys.indices.len());
                    polys.indices.extend_from_slice(&f.list);
                    Ok(())
                })?;
                data.faces = Some(polys);
            }
            "range_grid" => {
                check_index_def(def)?;
                let mut cells = Vec::with_capacity(def.count);
                body.each(def, |_, c: Indices| match c.list.as_slice() {
                    [] => {
                        cells.push(None);
                        Ok(())
                    }
                    [i] => {
                        cells.push(Some(*i));
                        Ok(())
                    }
                    more => Err(format!(
                        "cell holds {} vertex indices; expected 0 or 1",
                        more.len()
                    )),
                })?;
                data.grid = Some(cells);
            }
            _ => body.each(def, |_, _: Skip| Ok(()))?,
        }
    }
    if !seen_vertex {
        return Err(Located::new(
            "vertex",
            None,
            "the file has no element vertex",
        ));
    }
    Ok(data)
}

/// Adds the vertices and faces of a range mesh. Without `--viewpoint` the
/// origin is only assumed: a mesh records no scanner position (a reconstruction
/// such as bun_zipper has its origin inside the object), so the cues that need
/// the sensor's position are left out or tolerant, as for range grids.
fn build_mesh(
    vertices: &[P3],
    faces: &Polygons,
    viewpoint: Option<P3>,
) -> Result<ViewBuilder, Located> {
    let mut b = ViewBuilder::new(InputKind::PlyMesh, viewpoint.unwrap_or([0.0; 3]));
    if viewpoint.is_none() {
        b.viewpoint_assumed();
    }
    b.track_for_mesh();
    b.reserve(vertices.len());
    for &p in vertices {
        b.push(p);
    }
    for i in 0..faces.starts.len() {
        let polygon = faces.get(i);
        if let Some(&bad) = polygon
            .iter()
            .find(|&&v| v < 0 || v as u64 >= vertices.len() as u64)
        {
            return Err(Located::new(
                "face",
                Some(i as u64),
                format!(
                    "refers to vertex {bad}, but there are only {} vertices",
                    vertices.len()
                ),
            ));
        }
        b.push_face(i, polygon)
            .map_err(|e| Located::new("face", Some(i as u64), e.to_string()))?;
    }
    Ok(b)
}

/// Grid size of a range grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct GridSize {
    cols: u32,
    rows: u32,
}

/// Reads `obj_info num_cols N` / `obj_info num_rows M` and checks them against
/// the number of cells.
fn grid_size(header: &Header, cells: usize) -> Result<GridSize, String> {
    let find = |key: &str| -> Result<u32, String> {
        header
            .obj_infos
            .iter()
            .find_map(|o| {
                let mut it = o.split_whitespace();
                (it.next() == Some(key)).then(|| it.next().and_then(|v| v.parse::<u32>().ok()))
            })
            .ok_or_else(|| format!("header has no obj_info {key}"))?
            .ok_or_else(|| format!("obj_info {key} is not a number"))
    };
    let size = GridSize {
        cols: find("num_cols")?,
        rows: find("num_rows")?,
    };
    if u64::from(size.cols) * u64::from(size.rows) != cells as u64 {
        return Err(format!(
            "{cells} cells, but num_cols {} x num_rows {} = {}",
            size.cols,
            size.rows,
            u64::from(size.cols) * u64::from(size.rows)
        ));
    }
    Ok(size)
}

/// The assumed viewpoint of a range grid: `centroid + 10 x diagonal x n`, where `n`
/// is the mean unit normal `(p[u+1,v] - p[u,v]) x (p[u,v+1] - p[u,v])` over the
/// cells whose right and upper-row neighbours are valid. With row 0 the bottom
/// scanline (Stanford), columns to the viewer's right and rows upwards, this
/// cross product points towards the viewer. `+z` when no cell has neighbours.
/// Cells holding non-finite points count as empty.
fn assumed_grid_viewpoint(cell_points: &[Option<P3>], size: GridSize) -> P3 {
    let (cols, rows) = (size.cols as usize, size.rows as usize);
    let finite = |p: &P3| p.iter().all(|c| c.is_finite());
    let at = |u: usize, v: usize| cell_points[v * cols + u].filter(finite);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut sum = [0.0; 3];
    let mut n = 0usize;
    for p in cell_points.iter().flatten().filter(|p| finite(p)) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
            sum[k] += p[k];
        }
        n += 1;
    }
    if n == 0 {
        return [0.0, 0.0, 1.0];
    }
    let centroid = sum.map(|s| s / n as f64);
    let mut normal = [0.0; 3];
    for v in 0..rows.saturating_sub(1) {
        for u in 0..cols.saturating_sub(1) {
            let (Some(a), Some(b), Some(c)) = (at(u, v), at(u + 1, v), at(u, v + 1)) else {
                continue;
            };
            let nv = cross(sub(b, a), sub(c, a));
            let len = norm(nv);
            if len > 0.0 && len.is_finite() {
                for k in 0..3 {
                    normal[k] += nv[k] / len;
                }
            }
        }
    }
    let len = norm(normal);
    let dir = if len > 0.0 {
        normal.map(|c| c / len)
    } else {
        [0.0, 0.0, 1.0]
    };
    let diag = norm(sub(hi, lo)).max(1.0e-9);
    let d = ASSUMED_VIEWPOINT_DIAGONALS * diag;
    [0, 1, 2].map(|k| centroid[k] + d * dir[k])
}

/// Adds the points of a range grid at their cells. Vertices no cell refers to,
/// and second references to a vertex, are dropped and counted as invalid.
fn build_grid(
    vertices: &[P3],
    cells: &[Option<i64>],
    size: GridSize,
    viewpoint: Option<P3>,
) -> Result<ViewBuilder, Located> {
    let mut used = vec![false; vertices.len()];
    let mut cell_points: Vec<Option<P3>> = Vec::with_capacity(cells.len());
    let mut duplicates = 0usize;
    for (i, cell) in cells.iter().enumerate() {
        let Some(vi) = *cell else {
            cell_points.push(None);
            continue;
        };
        let Some(slot) = usize::try_from(vi).ok().filter(|&v| v < vertices.len()) else {
            return Err(Located::new(
                "range_grid",
                Some(i as u64),
                format!(
                    "refers to vertex {vi}, but there are only {} vertices",
                    vertices.len()
                ),
            ));
        };
        if used[slot] {
            duplicates += 1;
            cell_points.push(None);
            continue;
        }
        used[slot] = true;
        cell_points.push(Some(vertices[slot]));
    }
    let vp = viewpoint.unwrap_or_else(|| assumed_grid_viewpoint(&cell_points, size));
    let mut b = ViewBuilder::new_grid(InputKind::PlyGrid, vp, size.cols, size.rows);
    if viewpoint.is_none() {
        b.viewpoint_assumed();
    }
    b.reserve(vertices.len());
    let cols = size.cols as usize;
    for (i, p) in cell_points.iter().enumerate() {
        if let Some(p) = *p {
            // non-finite points are dropped and counted by the builder
            b.push_pixel(p, (i % cols) as u32, (i / cols) as u32);
        }
    }
    let unreferenced = used.iter().filter(|&&u| !u).count();
    for _ in 0..unreferenced + duplicates {
        b.count_invalid();
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(text: &str) -> Header {
        let split = split_header(text.as_bytes()).unwrap();
        Parser::<Skip>::new()
            .read_header(&mut Reader::new(split.header.as_bytes()))
            .unwrap()
    }

    #[test]
    fn split_header_drops_bye_and_blank_lines() {
        let s = split_header(b"ply\r\nformat ascii 1.0\nbye\n\nbye \nend_header\n1 2 3\n").unwrap();
        assert_eq!(s.header, "ply\nformat ascii 1.0\nend_header\n");
        assert_eq!(s.payload, b"1 2 3\n");
        assert!(split_header(b"ply\nformat ascii 1.0\n").is_err());
    }

    #[test]
    fn minimum_record_sizes() {
        let h = header(
            "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty uchar r\nelement face 1\nproperty list ushort int vertex_indices\nend_header\n",
        );
        let size = |e: &str| min_record_bytes(&h.elements[e], h.encoding);
        assert_eq!(size("vertex"), 9);
        assert_eq!(size("face"), 2);
        assert_eq!(min_record_bytes(&h.elements["face"], Encoding::Ascii), 2);
        // 1 vertex (9) + 1 face (2) = 11 bytes at least
        assert!(check_sizes(&h, 11).is_ok());
        let e = check_sizes(&h, 10).unwrap_err();
        assert_eq!(e.element, "face");
        assert!(e.message.contains("holds at most 0"), "{}", e.message);
    }

    #[test]
    fn assumed_viewpoint_follows_grid_handedness() {
        // columns along +x, rows along +y (row 0 at the bottom): viewer on +z
        let size = GridSize { cols: 3, rows: 3 };
        let cells: Vec<Option<P3>> = (0..9)
            .map(|i| Some([(i % 3) as f64, (i / 3) as f64, 0.0]))
            .collect();
        let vp = assumed_grid_viewpoint(&cells, size);
        let diag = (8.0f64).sqrt();
        assert!((vp[0] - 1.0).abs() < 1e-12 && (vp[1] - 1.0).abs() < 1e-12);
        assert!((vp[2] - 10.0 * diag).abs() < 1e-9, "{vp:?}");
        // rows running the other way mirror the grid: viewer on -z
        let flipped: Vec<Option<P3>> = (0..9)
            .map(|i| Some([(i % 3) as f64, -((i / 3) as f64), 0.0]))
            .collect();
        assert!(assumed_grid_viewpoint(&flipped, size)[2] < 0.0);
    }
}
