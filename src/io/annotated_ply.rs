//! The annotated PLY (SPEC "Outputs"): the view's points with per-vertex hole
//! id, label and irregularity, the kept triangles, and one `hole` record per
//! hole with its measures and contour.
//!
//! Written by hand rather than through ply-rs: its writer goes through the
//! generic `DefaultElement` (a map per record), far slower than encoding the
//! few fixed properties directly (see docs/FORMATS.md).
//!
//! ```text
//! element vertex N:  double x, y, z; int hole; uchar label; float irregularity
//! element face F:    list uchar int vertex_indices
//! element hole H:    int id; uchar label; float score, irregularity,
//!                    torsion_entropy, tangent_entropy, shape_index, perimeter,
//!                    area; int contour_points; uchar class_source;
//!                    float surface_seen, seen_through, unobserved
//! element contour C: int hole; int vertex      (every contour, in hole order)
//! ```
//! With `--fill-mesh` ([`crate::fill::mesh`]) the points added inside artifact
//! holes follow the view's points (their hole's id, label and irregularity) and
//! the new faces follow the kept ones; nothing before them changes.
//! Labels: 0 surface, 1 border, 2 opening, 3 artifact, 4 unclassified.
//! `class_source`: 1 the single-view model, 2 cross-view evidence (`--poses`);
//! the evidence shares are NaN without evidence. Undefined
//! hole measures are NaN in the `hole` element (`nan` in ascii, which C's
//! `strtof`, numpy and Rust parse); the vertex irregularity is never NaN: 0 off
//! contours and for holes without one.
//!
//! The contours are their own element rather than a list property of `hole`:
//! MeshLab's PLY reader (vcglib, checked with PyMeshLab 2025.7) crashes while
//! skipping an unknown binary element whose list count is not `uchar`, and a
//! `uchar` count cannot hold contours longer than 255 points. An element of
//! scalars loads everywhere.

use std::fmt::Write as _;
use std::io::Write as _;

use crate::outcome::ViewOutcome;

/// Label of a surface vertex.
pub const LABEL_SURFACE: u8 = 0;
/// Label of a border vertex.
pub const LABEL_BORDER: u8 = 1;

/// Per-vertex annotations derived from the outcome.
struct VertexMarks {
    hole: Vec<i32>,
    label: Vec<u8>,
    irregularity: Vec<f32>,
}

fn marks(o: &ViewOutcome) -> VertexMarks {
    let n = o.view.points.len();
    let mut m = VertexMarks {
        hole: vec![-1; n],
        label: vec![LABEL_SURFACE; n],
        irregularity: vec![0.0; n],
    };
    for h in &o.holes {
        let irr = h.classification.irregularity.unwrap_or(0.0) as f32;
        for l in std::iter::once(&h.hole.contour).chain(&h.hole.islands) {
            for &v in l {
                let v = v as usize;
                if m.hole[v] == -1 {
                    m.hole[v] = h.hole.id as i32;
                    m.label[v] = h.label_code();
                    m.irregularity[v] = irr;
                }
            }
        }
    }
    for b in &o.detection.borders {
        for &v in &b.vertices {
            if m.label[v as usize] == LABEL_SURFACE {
                m.label[v as usize] = LABEL_BORDER;
            }
        }
    }
    m
}

/// What `--fill-mesh` added (nothing without it).
fn added(o: &ViewOutcome) -> std::borrow::Cow<'_, crate::outcome::MeshFill> {
    match &o.mesh_fill {
        Some(m) => std::borrow::Cow::Borrowed(m),
        None => std::borrow::Cow::Owned(Default::default()),
    }
}

/// `(hole, label, irregularity)` of each point `--fill-mesh` added.
fn added_marks(o: &ViewOutcome) -> Vec<(i32, u8, f32)> {
    let Some(m) = &o.mesh_fill else {
        return Vec::new();
    };
    m.point_hole
        .iter()
        .map(|&id| {
            let h = o.holes.iter().find(|h| h.hole.id == id);
            (
                id as i32,
                h.map_or(LABEL_SURFACE, |h| h.label_code()),
                h.and_then(|h| h.classification.irregularity).unwrap_or(0.0) as f32,
            )
        })
        .collect()
}

fn opt32(v: Option<f64>) -> f32 {
    v.map_or(f32::NAN, |x| x as f32)
}

/// The `hole` element's float fields, in header order.
fn hole_floats(h: &crate::outcome::HoleOutcome) -> [f32; 7] {
    let c = &h.classification;
    [
        opt32(c.score),
        opt32(c.irregularity),
        opt32(h.torsion_entropy),
        opt32(h.tangent_entropy),
        opt32(h.shape_index),
        h.hole.perimeter as f32,
        h.hole.area as f32,
    ]
}

/// The `hole` element's `class_source` code and evidence shares.
fn hole_evidence(h: &crate::outcome::HoleOutcome) -> (u8, [f32; 3]) {
    let code = match h.class_source {
        crate::outcome::ClassSource::Model => 1,
        crate::outcome::ClassSource::Evidence => 2,
    };
    let shares = h.evidence.as_ref().map_or([f32::NAN; 3], |e| {
        [
            e.surface_seen as f32,
            e.seen_through as f32,
            e.unobserved as f32,
        ]
    });
    (code, shares)
}

/// How the annotated PLY is written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlyOptions {
    /// ascii instead of binary little endian.
    pub ascii: bool,
    /// Name the vertex annotations `scalar_hole`, `scalar_label`,
    /// `scalar_irregularity`: CloudCompare's command line (and its default
    /// import) turns only `scalar_*` properties into scalar fields.
    pub scalar_prefix: bool,
}

fn header(o: &ViewOutcome, opt: &PlyOptions) -> String {
    let added = added(o);
    let mut s = String::new();
    let format = if opt.ascii {
        "ascii"
    } else {
        "binary_little_endian"
    };
    let p = if opt.scalar_prefix { "scalar_" } else { "" };
    let _ = write!(
        s,
        "ply\nformat {format} 1.0\ncomment generated by lacuna {}\n\
         comment label: 0 surface, 1 border, 2 opening, 3 artifact, 4 unclassified\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         property int {p}hole\nproperty uchar {p}label\nproperty float {p}irregularity\n\
         element face {}\nproperty list uchar int vertex_indices\n\
         element hole {}\nproperty int id\nproperty uchar label\nproperty float score\n\
         property float irregularity\nproperty float torsion_entropy\n\
         property float tangent_entropy\nproperty float shape_index\n\
         property float perimeter\nproperty float area\nproperty int contour_points\n\
         property uchar class_source\nproperty float surface_seen\n\
         property float seen_through\nproperty float unobserved\n\
         element contour {}\nproperty int hole\nproperty int vertex\nend_header\n",
        env!("CARGO_PKG_VERSION"),
        o.view.points.len() + added.points.len(),
        o.detection.faces.len() + added.faces.len(),
        o.holes.len(),
        o.holes.iter().map(|h| h.hole.contour.len()).sum::<usize>()
    );
    s
}

/// Encodes the annotated PLY of one view (binary little endian, or ascii), with
/// the SPEC's property names.
pub fn encode(o: &ViewOutcome, ascii: bool) -> Vec<u8> {
    encode_with(
        o,
        &PlyOptions {
            ascii,
            scalar_prefix: false,
        },
    )
}

/// Encodes the annotated PLY of one view with the given options.
pub fn encode_with(o: &ViewOutcome, opt: &PlyOptions) -> Vec<u8> {
    let mut out = Vec::new();
    // Writing into a Vec cannot fail.
    let _ = write_to(o, opt, &mut out);
    out
}

/// Bytes gathered before each `write_all`: large enough that the writer's calls
/// cost nothing, small enough that a view's PLY is never held whole in memory.
const CHUNK: usize = 1 << 16;

/// Streams the annotated PLY of one view into `w` (the same bytes as
/// [`encode_with`]), in chunks of about 64 KiB.
pub fn write_to(
    o: &ViewOutcome,
    opt: &PlyOptions,
    w: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let m = marks(o);
    let added = added(o);
    let added_marks = added_marks(o);
    w.write_all(header(o, opt).as_bytes())?;
    // Records are gathered in `buf` and handed to `w` every CHUNK bytes.
    let mut buf: Vec<u8> = Vec::with_capacity(CHUNK + 256);
    let flush = |buf: &mut Vec<u8>, w: &mut dyn std::io::Write, force: bool| {
        if force || buf.len() >= CHUNK {
            let r = w.write_all(buf);
            buf.clear();
            r
        } else {
            Ok(())
        }
    };
    if opt.ascii {
        // `write!` into a Vec cannot fail.
        for (i, p) in o.view.points.iter().enumerate() {
            let _ = writeln!(
                buf,
                "{} {} {} {} {} {}",
                p[0], p[1], p[2], m.hole[i], m.label[i], m.irregularity[i]
            );
            flush(&mut buf, w, false)?;
        }
        for (p, (hole, label, irr)) in added.points.iter().zip(&added_marks) {
            let _ = writeln!(buf, "{} {} {} {hole} {label} {irr}", p[0], p[1], p[2]);
            flush(&mut buf, w, false)?;
        }
        for f in o.detection.faces.iter().chain(&added.faces) {
            let _ = writeln!(buf, "3 {} {} {}", f[0], f[1], f[2]);
            flush(&mut buf, w, false)?;
        }
        for h in &o.holes {
            let _ = write!(buf, "{} {}", h.hole.id, h.label_code());
            for v in hole_floats(h) {
                if v.is_nan() {
                    buf.extend_from_slice(b" nan");
                } else {
                    let _ = write!(buf, " {v}");
                }
            }
            let (code, shares) = hole_evidence(h);
            let _ = write!(buf, " {} {code}", h.hole.contour.len());
            for v in shares {
                if v.is_nan() {
                    buf.extend_from_slice(b" nan");
                } else {
                    let _ = write!(buf, " {v}");
                }
            }
            buf.push(b'\n');
            flush(&mut buf, w, false)?;
        }
        for h in &o.holes {
            for v in &h.hole.contour {
                let _ = writeln!(buf, "{} {v}", h.hole.id);
                flush(&mut buf, w, false)?;
            }
        }
        return flush(&mut buf, w, true);
    }
    for (i, p) in o.view.points.iter().enumerate() {
        for c in p {
            buf.extend_from_slice(&c.to_le_bytes());
        }
        buf.extend_from_slice(&m.hole[i].to_le_bytes());
        buf.push(m.label[i]);
        buf.extend_from_slice(&m.irregularity[i].to_le_bytes());
        flush(&mut buf, w, false)?;
    }
    for (p, (hole, label, irr)) in added.points.iter().zip(&added_marks) {
        for c in p {
            buf.extend_from_slice(&c.to_le_bytes());
        }
        buf.extend_from_slice(&hole.to_le_bytes());
        buf.push(*label);
        buf.extend_from_slice(&irr.to_le_bytes());
        flush(&mut buf, w, false)?;
    }
    for f in o.detection.faces.iter().chain(&added.faces) {
        buf.push(3);
        for v in f {
            buf.extend_from_slice(&(*v as i32).to_le_bytes());
        }
        flush(&mut buf, w, false)?;
    }
    for h in &o.holes {
        buf.extend_from_slice(&(h.hole.id as i32).to_le_bytes());
        buf.push(h.label_code());
        for v in hole_floats(h) {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        buf.extend_from_slice(&(h.hole.contour.len() as i32).to_le_bytes());
        let (code, shares) = hole_evidence(h);
        buf.push(code);
        for v in shares {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        flush(&mut buf, w, false)?;
    }
    for h in &o.holes {
        for v in &h.hole.contour {
            buf.extend_from_slice(&(h.hole.id as i32).to_le_bytes());
            buf.extend_from_slice(&(*v as i32).to_le_bytes());
            flush(&mut buf, w, false)?;
        }
    }
    flush(&mut buf, w, true)
}
