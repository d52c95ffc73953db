//! Selective repair of the annotated mesh (`--fill-mesh`): every artifact hole
//! of a view is closed by new triangles and faired new vertices; openings,
//! unclassified holes and borders stay open.
//!
//! Per artifact hole, in the view's 2D domain (the triangulation's projection):
//!
//! 1. the hole's contour and islands are the constraint edges of a constrained
//!    Delaunay triangulation (spade), with Steiner points on the lattice of the
//!    view's median spacing strictly inside the hole, at least
//!    [`EDGE_CLEARANCE`] spacings from every loop (for a depth image: the
//!    centres of the missing pixels);
//! 2. the triangles inside (even-odd over the loops: islands stay out) are the
//!    new faces, counter-clockwise in the domain like the kept ones, so that the
//!    mesh stays consistently oriented and each contour edge is shared by one
//!    kept and one new face;
//! 3. the Steiner points get their 3D positions by umbrella fairing: each is the
//!    mean of its neighbours in the new faces (uniform Laplacian), the contour's
//!    points fixed, solved by successive over-relaxation. The patch is the
//!    membrane spanned by the rim.
//!
//! On a depth image (triangulated in its pixel grid) the patch follows the depth
//! fill ([`super::fill_view`]) instead: a Steiner point at a pixel the depth
//! fill fills takes that depth, unprojected like the image's own pixels (a
//! shadow's far surface, split by the cast shadow's width; a dropout's
//! surface), and only the others are faired; a hole the depth fill withholds as
//! a see-through gap stays open ([`MeshFill::see_through`]).
//!
//! A hole whose loops cross in the domain, whose points do not all project, or
//! whose constraint edges the triangulation had to split is left open and
//! counted ([`MeshFill::skipped`]). The view's own points and faces are never
//! changed: the new points come after them and the new faces after the kept ones.

use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::outcome::{Class, FillMode, ViewOutcome};
use crate::view::P3;

/// Steiner points keep at least this many spacings from every loop edge.
pub const EDGE_CLEARANCE: f64 = 0.3;

/// At most this many Steiner points per hole (a larger hole gets a coarser
/// lattice).
pub const MAX_STEINER: usize = 250_000;

/// The fairing stops when no point moves by more than this share of the
/// hole's extent.
pub const TOLERANCE: f64 = 1e-9;

pub use crate::outcome::{MeshFill, MeshHoleFill};

/// Closes the artifact holes of `o` (module docs).
pub fn fill_mesh(o: &ViewOutcome) -> MeshFill {
    let Ok(projected) = crate::mesh::projection::project(&o.view, o.mesh.projection) else {
        return MeshFill {
            skipped: artifact_ids(o),
            ..MeshFill::default()
        };
    };
    let spacing = if o.mesh.median_spacing.is_finite() && o.mesh.median_spacing > 0.0 {
        o.mesh.median_spacing
    } else {
        1.0
    };
    let guide = DepthGuide::of(o);
    let mut out = MeshFill::default();
    let base = o.view.points.len() as u32;
    for h in o
        .holes
        .iter()
        .filter(|h| h.classification.class == Class::Artifact)
    {
        let mode = guide
            .as_ref()
            .and_then(|g| g.modes.get(&h.hole.id).copied());
        if mode == Some(FillMode::SeeThrough) {
            out.see_through.push(h.hole.id);
            continue;
        }
        let loops: Vec<&Vec<u32>> = std::iter::once(&h.hole.contour)
            .chain(&h.hole.islands)
            .collect();
        let next = base + out.points.len() as u32;
        let hole = Hole {
            positions: &projected.positions,
            loops: &loops,
            spacing,
            next,
            guide: guide.as_ref(),
        };
        match close_hole(o, &hole) {
            Some((points, faces)) => {
                out.holes.push(MeshHoleFill {
                    hole: h.hole.id,
                    points: points.len(),
                    faces: faces.len(),
                    mode,
                });
                out.point_hole
                    .extend(std::iter::repeat_n(h.hole.id, points.len()));
                out.points.extend(points);
                out.faces.extend(faces);
            }
            None => out.skipped.push(h.hole.id),
        }
    }
    out
}

/// The depth fill of a depth image's view ([`super::fill_view`]), which the
/// mesh fill follows: its mode per hole (a see-through gap stays open) and
/// the depth of each pixel it fills, which the new point at that pixel takes
/// (a shadow's far surface, the occluder's side beyond the cast shadow's width,
/// a dropout's surface).
struct DepthGuide<'a> {
    modes: std::collections::HashMap<u32, FillMode>,
    /// `(pixel index, depth)`, in pixel order.
    values: Vec<(u32, f64)>,
    source: &'a crate::io::depth::DepthSource,
    intrinsics: crate::view::Intrinsics,
    width: u32,
    height: u32,
}

impl<'a> DepthGuide<'a> {
    /// `None` unless `o` is a depth image triangulated in its pixel grid.
    fn of(o: &'a ViewOutcome) -> Option<Self> {
        let (source, intrinsics, grid) = (
            o.view.depth.as_deref()?,
            o.view.intrinsics?,
            o.view.grid.as_ref()?,
        );
        if o.mesh.projection != crate::view::Projection::Pixel {
            return None;
        }
        let fill = super::fill_view(o, &super::Params::default())?;
        Some(DepthGuide {
            modes: fill
                .regions
                .iter()
                .filter_map(|r| Some((r.hole?, r.mode)))
                .collect(),
            values: fill.values,
            source,
            intrinsics,
            width: grid.width,
            height: grid.height,
        })
    }

    /// The depth fill's point at domain position `p`, when `p` is the centre
    /// of a pixel the depth fill filled.
    fn point(&self, p: [f64; 2]) -> Option<P3> {
        let (u, v) = (p[0].round(), p[1].round());
        if (p[0] - u).abs() > 1e-9 || (p[1] - v).abs() > 1e-9 || u < 0.0 || v < 0.0 {
            return None;
        }
        if u >= f64::from(self.width) || v >= f64::from(self.height) {
            return None;
        }
        let i = (v as u64 * u64::from(self.width) + u as u64) as u32;
        let k = self.values.binary_search_by_key(&i, |e| e.0).ok()?;
        Some(
            self.source
                .unproject(&self.intrinsics, u, v, self.values[k].1),
        )
    }
}

/// One hole to close: its loops' domain positions, the lattice spacing, the
/// index of its first new point and the depth fill to follow, if any.
struct Hole<'a> {
    positions: &'a [Option<[f64; 2]>],
    loops: &'a [&'a Vec<u32>],
    spacing: f64,
    next: u32,
    guide: Option<&'a DepthGuide<'a>>,
}

fn artifact_ids(o: &ViewOutcome) -> Vec<u32> {
    o.holes
        .iter()
        .filter(|h| h.classification.class == Class::Artifact)
        .map(|h| h.hole.id)
        .collect()
}

/// Whether `p` is inside an odd number of `polys`.
fn inside(polys: &[Vec<[f64; 2]>], p: [f64; 2]) -> bool {
    let mut c = false;
    for poly in polys {
        let n = poly.len();
        for k in 0..n {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            if (a[1] > p[1]) != (b[1] > p[1])
                && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            {
                c = !c;
            }
        }
    }
    c
}

/// Squared distance from `p` to the segment `a b`.
fn segment_dist_sq(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len_sq = dx * dx + dy * dy;
    let t = if len_sq > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len_sq).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (x, y) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
    x * x + y * y
}

/// The new points and faces of one hole (`next`: the index of its first new
/// point), or `None` when it cannot be closed cleanly.
fn close_hole(o: &ViewOutcome, hole: &Hole) -> Option<(Vec<P3>, Vec<[u32; 3]>)> {
    let Hole {
        positions,
        loops,
        spacing,
        next,
        guide,
    } = *hole;
    let mut polys: Vec<Vec<[f64; 2]>> = Vec::with_capacity(loops.len());
    for l in loops {
        let poly: Option<Vec<[f64; 2]>> = l
            .iter()
            .map(|&v| positions.get(v as usize).copied().flatten())
            .collect();
        polys.push(poly?);
    }
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    // vertex handle index -> point index (loop points), or new point k (Steiner)
    let mut of_handle: Vec<Option<Node>> = Vec::new();
    let mut put = |cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
                   p: [f64; 2],
                   node: Node|
     -> Option<spade::handles::FixedVertexHandle> {
        let h = cdt.insert(Point2::new(p[0], p[1])).ok()?;
        if of_handle.len() <= h.index() {
            of_handle.resize(h.index() + 1, None);
        }
        // a repeated position keeps its first point
        of_handle[h.index()].get_or_insert(node);
        Some(h)
    };
    let mut edges = Vec::new();
    for (l, poly) in loops.iter().zip(&polys) {
        let handles: Option<Vec<_>> = l
            .iter()
            .zip(poly)
            .map(|(&v, &p)| put(&mut cdt, p, Node::Point(v)))
            .collect();
        let handles = handles?;
        for k in 0..handles.len() {
            let (a, b) = (handles[k], handles[(k + 1) % handles.len()]);
            if a != b {
                edges.push((a, b));
            }
        }
    }
    for &(a, b) in &edges {
        if !cdt.can_add_constraint(a, b) {
            return None;
        }
        cdt.add_constraint(a, b);
    }
    // Steiner points on the spacing lattice, strictly inside, clear of the loops.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in polys.iter().flatten() {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut step = spacing;
    let cells = |s: f64| ((hi[0] - lo[0]) / s + 1.0) * ((hi[1] - lo[1]) / s + 1.0);
    while cells(step) > MAX_STEINER as f64 {
        step *= 2.0;
    }
    let clearance_sq = (EDGE_CLEARANCE * step).powi(2);
    let mut steiner: Vec<[f64; 2]> = Vec::new();
    let (i0, i1) = ((lo[0] / step).ceil() as i64, (hi[0] / step).floor() as i64);
    let (j0, j1) = ((lo[1] / step).ceil() as i64, (hi[1] / step).floor() as i64);
    for j in j0..=j1 {
        for i in i0..=i1 {
            let p = [i as f64 * step, j as f64 * step];
            if !inside(&polys, p) {
                continue;
            }
            let clear = polys.iter().all(|poly| {
                (0..poly.len())
                    .all(|k| segment_dist_sq(p, poly[k], poly[(k + 1) % poly.len()]) > clearance_sq)
            });
            if clear {
                steiner.push(p);
            }
        }
    }
    for (k, &p) in steiner.iter().enumerate() {
        put(&mut cdt, p, Node::New(k as u32))?;
    }
    // Every loop edge must still be an edge (no constraint was split).
    let index = |n: Node| match n {
        Node::Point(v) => v,
        Node::New(k) => next + k,
    };
    let mut faces = Vec::new();
    for f in cdt.inner_faces() {
        let vs = f.vertices();
        let c = vs.iter().fold([0.0; 2], |acc, v| {
            let p = v.position();
            [acc[0] + p.x / 3.0, acc[1] + p.y / 3.0]
        });
        if !inside(&polys, c) {
            continue;
        }
        let tri: Option<Vec<u32>> = vs
            .iter()
            .map(|v| of_handle.get(v.fix().index()).copied().flatten().map(index))
            .collect();
        let tri = tri?;
        faces.push([tri[0], tri[1], tri[2]]);
    }
    let mut face_edges = std::collections::HashSet::new();
    for f in &faces {
        for k in 0..3 {
            face_edges.insert((f[k], f[(k + 1) % 3]));
        }
    }
    for l in loops {
        for k in 0..l.len() {
            let (a, b) = (l[k], l[(k + 1) % l.len()]);
            if a != b && !face_edges.contains(&(a, b)) && !face_edges.contains(&(b, a)) {
                return None;
            }
        }
    }
    let pinned: Vec<Option<P3>> = steiner
        .iter()
        .map(|&p| guide.and_then(|g| g.point(p)))
        .collect();
    let points = fair(o, &faces, next, &pinned, &polys);
    Some((points, faces))
}

/// A vertex of the hole's triangulation: one of the view's points or a new one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Node {
    Point(u32),
    New(u32),
}

/// Umbrella fairing of the new points (indices `next..next + n`, `n =
/// pinned.len()`) over `faces`, the view's points and the new points `pinned`
/// to a position fixed (module docs).
fn fair(
    o: &ViewOutcome,
    faces: &[[u32; 3]],
    next: u32,
    pinned: &[Option<P3>],
    polys: &[Vec<[f64; 2]>],
) -> Vec<P3> {
    let n = pinned.len();
    if n == 0 {
        return Vec::new();
    }
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n];
    for f in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            for (x, y) in [(a, b), (b, a)] {
                if x >= next {
                    let list = &mut neighbours[(x - next) as usize];
                    if !list.contains(&y) {
                        list.push(y);
                    }
                }
            }
        }
    }
    // Start from the mean of the fixed points around the hole.
    let fixed: Vec<u32> = faces
        .iter()
        .flatten()
        .copied()
        .filter(|&v| v < next)
        .collect();
    let mut mean = [0.0; 3];
    for &v in &fixed {
        let p = o.view.points[v as usize];
        for k in 0..3 {
            mean[k] += p[k] / fixed.len().max(1) as f64;
        }
    }
    let mut extent = 0.0f64;
    for &v in &fixed {
        extent = extent.max(crate::geom::dist(o.view.points[v as usize], mean));
    }
    let mut x: Vec<P3> = pinned.iter().map(|p| p.unwrap_or(mean)).collect();
    if pinned.iter().all(Option::is_some) {
        return x;
    }
    let cells = polys
        .iter()
        .flatten()
        .fold([f64::INFINITY, f64::NEG_INFINITY], |r, p| {
            [r[0].min(p[0]), r[1].max(p[0])]
        });
    let across = (n as f64).sqrt().max(cells[1] - cells[0]).max(2.0);
    let omega = 2.0 / (1.0 + (std::f64::consts::PI / across).sin());
    let limit = TOLERANCE * extent.max(1e-12);
    for _ in 0..(40.0 * across) as usize + 200 {
        let mut moved = 0.0f64;
        for k in 0..n {
            let list = &neighbours[k];
            if list.is_empty() || pinned[k].is_some() {
                continue;
            }
            let mut s = [0.0; 3];
            for &y in list {
                let p = if y >= next {
                    x[(y - next) as usize]
                } else {
                    o.view.points[y as usize]
                };
                for c in 0..3 {
                    s[c] += p[c];
                }
            }
            for c in 0..3 {
                let d = omega * (s[c] / list.len() as f64 - x[k][c]);
                x[k][c] += d;
                moved = moved.max(d.abs());
            }
        }
        if moved < limit {
            break;
        }
    }
    x
}
