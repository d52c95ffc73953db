//! Ray casting of the virtual scanner's scenes: vector helpers, the 2D cutout
//! shapes of plates and shells, the analytic primitives, and triangle meshes with a
//! small bounding-volume hierarchy.
//!
//! Every primitive is placed by a [`Frame`] (origin and rotation, local to world).
//! A ray hit reports its distance, the unit normal (facing the ray origin for
//! analytic shapes; the geometric normal for meshes, with `front` telling which
//! side was hit) and, for plates and shells, the surface coordinates used by
//! cutouts and material patches. Hits inside a cutout are reported as portal
//! crossings (`cutout = Some(k)`), so the sensor knows what a ray sees *through*.

pub use crate::geom::{cross, dot, sub};

/// A 3D vector.
pub type V3 = [f64; 3];

/// `a + b`.
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// `s a`.
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// `a / |a|` (`a` itself when it is zero).
pub fn normalize(a: V3) -> V3 {
    let n = dot(a, a).sqrt();
    if n > 0.0 { scale(a, 1.0 / n) } else { a }
}

/// A rigid placement: `world = origin + rot * local` (`rot` rows are world axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Origin of the local frame, world coordinates.
    pub origin: V3,
    /// Rotation matrix, local to world (`rot[i][j]`: world axis `i`, local axis `j`).
    pub rot: [[f64; 3]; 3],
}

impl Frame {
    /// A frame at `origin` rotated by `yaw` (about y), then `pitch` (about x),
    /// then `roll` (about z), radians.
    pub fn new(origin: V3, yaw: f64, pitch: f64, roll: f64) -> Frame {
        let (sy, cy) = yaw.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let (sr, cr) = roll.sin_cos();
        let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
        let rx = [[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]];
        let rz = [[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]];
        Frame {
            origin,
            rot: matmul(&matmul(&ry, &rx), &rz),
        }
    }
    /// Local direction to world.
    pub fn dir_to_world(&self, d: V3) -> V3 {
        let r = &self.rot;
        [dot(r[0], d), dot(r[1], d), dot(r[2], d)]
    }
    /// World direction to local.
    pub fn dir_to_local(&self, d: V3) -> V3 {
        let r = &self.rot;
        [
            r[0][0] * d[0] + r[1][0] * d[1] + r[2][0] * d[2],
            r[0][1] * d[0] + r[1][1] * d[1] + r[2][1] * d[2],
            r[0][2] * d[0] + r[1][2] * d[1] + r[2][2] * d[2],
        ]
    }
    /// Local point to world.
    pub fn to_world(&self, p: V3) -> V3 {
        add(self.origin, self.dir_to_world(p))
    }
    /// World point to local.
    pub fn to_local(&self, p: V3) -> V3 {
        self.dir_to_local(sub(p, self.origin))
    }
    /// The frame `inner` placed inside this one: `self.to_world(inner.to_world(p))`.
    pub fn then(&self, inner: &Frame) -> Frame {
        Frame {
            origin: self.to_world(inner.origin),
            rot: matmul(&self.rot, &inner.rot),
        }
    }
}

fn matmul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

/// A designed opening in a plate or shell, in its surface coordinates (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cutout {
    /// A disk.
    Circle {
        /// Center.
        c: [f64; 2],
        /// Radius.
        r: f64,
    },
    /// An ellipse with semi-axes `a`, `b`, rotated by `angle`.
    Ellipse {
        /// Center.
        c: [f64; 2],
        /// Semi-axis along the rotated x.
        a: f64,
        /// Semi-axis along the rotated y.
        b: f64,
        /// Rotation, radians.
        angle: f64,
    },
    /// A stadium: points within `r` of a segment of half length `half_len`.
    Slot {
        /// Center.
        c: [f64; 2],
        /// Half length of the core segment.
        half_len: f64,
        /// Radius.
        r: f64,
        /// Rotation, radians.
        angle: f64,
    },
    /// A rectangle with rounded corners (corner radius `r`).
    RoundRect {
        /// Center.
        c: [f64; 2],
        /// Half extents.
        half: [f64; 2],
        /// Corner radius.
        r: f64,
        /// Rotation, radians.
        angle: f64,
    },
}

fn rotate2(p: [f64; 2], c: [f64; 2], angle: f64) -> [f64; 2] {
    let (s, co) = angle.sin_cos();
    let (x, y) = (p[0] - c[0], p[1] - c[1]);
    [co * x + s * y, -s * x + co * y]
}

impl Cutout {
    /// Whether surface point `p` is inside the cutout.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        match *self {
            Cutout::Circle { c, r } => (p[0] - c[0]).hypot(p[1] - c[1]) < r,
            Cutout::Ellipse { c, a, b, angle } => {
                let q = rotate2(p, c, angle);
                (q[0] / a).powi(2) + (q[1] / b).powi(2) < 1.0
            }
            Cutout::Slot {
                c,
                half_len,
                r,
                angle,
            } => {
                let q = rotate2(p, c, angle);
                let x = (q[0].abs() - half_len).max(0.0);
                x.hypot(q[1]) < r
            }
            Cutout::RoundRect { c, half, r, angle } => {
                let q = rotate2(p, c, angle);
                let dx = (q[0].abs() - (half[0] - r)).max(0.0);
                let dy = (q[1].abs() - (half[1] - r)).max(0.0);
                q[0].abs() < half[0] && q[1].abs() < half[1] && dx.hypot(dy) < r
            }
        }
    }
    /// The unit outward normal of the cutout's outline near point `p` (on or
    /// close to the outline), in surface coordinates: the direction in which
    /// `p` leaves the cutout.
    pub fn outward(&self, p: [f64; 2]) -> [f64; 2] {
        let (c, angle) = match *self {
            Cutout::Circle { c, .. } => (c, 0.0),
            Cutout::Ellipse { c, angle, .. }
            | Cutout::Slot { c, angle, .. }
            | Cutout::RoundRect { c, angle, .. } => (c, angle),
        };
        let q = rotate2(p, c, angle);
        let g = match *self {
            Cutout::Circle { .. } => q,
            Cutout::Ellipse { a, b, .. } => [q[0] / (a * a), q[1] / (b * b)],
            Cutout::Slot { half_len, .. } => [q[0] - q[0].clamp(-half_len, half_len), q[1]],
            Cutout::RoundRect { half, r, .. } => {
                let inner = [(half[0] - r).max(0.0), (half[1] - r).max(0.0)];
                let g = [
                    q[0] - q[0].clamp(-inner[0], inner[0]),
                    q[1] - q[1].clamp(-inner[1], inner[1]),
                ];
                if g[0].hypot(g[1]) > 1e-12 {
                    g
                } else if q[0].abs() / half[0] > q[1].abs() / half[1] {
                    [q[0].signum(), 0.0]
                } else {
                    [0.0, q[1].signum()]
                }
            }
        };
        // back from the cutout's rotated frame (rotate2 turns by -angle)
        let (s, co) = angle.sin_cos();
        let w = [co * g[0] - s * g[1], s * g[0] + co * g[1]];
        let n = w[0].hypot(w[1]);
        if n > 0.0 {
            [w[0] / n, w[1] / n]
        } else {
            [1.0, 0.0]
        }
    }
    /// Area of the cutout, square metres.
    pub fn area(&self) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Cutout::Circle { r, .. } => PI * r * r,
            Cutout::Ellipse { a, b, .. } => PI * a * b,
            Cutout::Slot { half_len, r, .. } => PI * r * r + 4.0 * half_len * r,
            Cutout::RoundRect { half, r, .. } => 4.0 * half[0] * half[1] - (4.0 - PI) * r * r,
        }
    }
    /// Name of the shape (`circle`, `ellipse`, `slot`, `round_rect`).
    pub fn kind(&self) -> &'static str {
        match self {
            Cutout::Circle { .. } => "circle",
            Cutout::Ellipse { .. } => "ellipse",
            Cutout::Slot { .. } => "slot",
            Cutout::RoundRect { .. } => "round_rect",
        }
    }
}

/// A ray-traceable shape in its local frame.
#[derive(Debug, Clone)]
pub enum Shape {
    /// A flat rectangle in the local `z = 0` plane, `|x| <= half[0]`, `|y| <= half[1]`,
    /// with cutouts in `(x, y)`.
    Plate {
        /// Half extents.
        half: [f64; 2],
        /// Designed openings.
        cutouts: Vec<Cutout>,
    },
    /// A plate with a thickness: the solid `|x| <= half[0]`, `|y| <= half[1]`,
    /// `z[0] <= z <= z[1]`, with cutouts in `(x, y)` going through it. A ray
    /// entering a cutout crosses it as a portal (the face's `cutout = Some(k)`)
    /// and then either leaves through the other face (a second portal) or meets
    /// the cutout's inner wall, a solid surface whose normal lies in the plate's
    /// plane; a ray entering beside the plate may meet its side faces.
    Slab {
        /// Half extents.
        half: [f64; 2],
        /// Designed openings, through the whole thickness.
        cutouts: Vec<Cutout>,
        /// The local z range of the solid, `z[0] < z[1]`.
        z: [f64; 2],
    },
    /// A cylindrical shell section around the local y axis: points
    /// `(R sin phi, y, -R cos phi)`, `|phi| <= half_angle`, `|y| <= half_height`;
    /// surface coordinates `(R phi, y)` for the cutouts.
    Shell {
        /// Radius.
        radius: f64,
        /// Half opening angle, radians.
        half_angle: f64,
        /// Half height.
        half_height: f64,
        /// Designed openings.
        cutouts: Vec<Cutout>,
    },
    /// A sphere centred on the origin.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// An axis-aligned box centred on the origin.
    Cuboid {
        /// Half extents.
        half: V3,
    },
    /// A closed (capped) cylinder around the local y axis.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half height.
        half_height: f64,
    },
    /// A triangle mesh (local coordinates) with its hierarchy.
    Mesh(Box<TriMeshShape>),
}

/// A ray hit in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray.
    pub t: f64,
    /// Unit normal, world frame (analytic shapes: facing the ray origin).
    pub normal: V3,
    /// Whether the outside (front) of a closed shape or mesh was hit.
    pub front: bool,
    /// Surface coordinates (plates and shells) or the local point's `(x, y)`.
    pub uv: [f64; 2],
    /// Index of the cutout the ray crosses here (a portal, not a surface).
    pub cutout: Option<usize>,
}

const EPS: f64 = 1e-9;

fn cutout_of(cutouts: &[Cutout], uv: [f64; 2]) -> Option<usize> {
    cutouts.iter().position(|c| c.contains(uv))
}

impl Shape {
    /// Hits of a local ray `o + t d` (`d` unit), nearest first, portals included;
    /// at most the two nearest crossings of each surface.
    fn hits_local(&self, o: V3, d: V3, out: &mut Vec<Hit>) {
        match self {
            Shape::Plate { half, cutouts } => {
                if d[2].abs() < EPS {
                    return;
                }
                let t = -o[2] / d[2];
                if t <= EPS {
                    return;
                }
                let p = add(o, scale(d, t));
                if p[0].abs() > half[0] || p[1].abs() > half[1] {
                    return;
                }
                let uv = [p[0], p[1]];
                let n = if d[2] < 0.0 {
                    [0.0, 0.0, 1.0]
                } else {
                    [0.0, 0.0, -1.0]
                };
                out.push(Hit {
                    t,
                    normal: n,
                    front: d[2] < 0.0,
                    uv,
                    cutout: cutout_of(cutouts, uv),
                });
            }
            Shape::Slab { half, cutouts, z } => thick_plate_hits(o, d, *half, cutouts, *z, out),
            Shape::Shell {
                radius,
                half_angle,
                half_height,
                cutouts,
            } => {
                for (t, p) in cylinder_side(o, d, *radius) {
                    let phi = p[0].atan2(-p[2]);
                    if phi.abs() > *half_angle || p[1].abs() > *half_height {
                        continue;
                    }
                    let outward = normalize([p[0], 0.0, p[2]]);
                    let front = dot(outward, d) < 0.0;
                    let uv = [radius * phi, p[1]];
                    out.push(Hit {
                        t,
                        normal: if front { outward } else { scale(outward, -1.0) },
                        front,
                        uv,
                        cutout: cutout_of(cutouts, uv),
                    });
                }
            }
            Shape::Sphere { radius } => {
                let b = dot(o, d);
                let c = dot(o, o) - radius * radius;
                let disc = b * b - c;
                if disc < 0.0 {
                    return;
                }
                let s = disc.sqrt();
                for t in [-b - s, -b + s] {
                    if t > EPS {
                        let p = add(o, scale(d, t));
                        let outward = scale(p, 1.0 / radius);
                        let front = dot(outward, d) < 0.0;
                        out.push(Hit {
                            t,
                            normal: if front { outward } else { scale(outward, -1.0) },
                            front,
                            uv: [p[0], p[1]],
                            cutout: None,
                        });
                        return;
                    }
                }
            }
            Shape::Cuboid { half } => {
                if let Some((t, axis, sign)) = slab_entry(o, d, [scale(*half, -1.0), *half]) {
                    let mut n = [0.0; 3];
                    n[axis] = sign;
                    let p = add(o, scale(d, t));
                    out.push(Hit {
                        t,
                        normal: n,
                        front: true,
                        uv: [p[0], p[1]],
                        cutout: None,
                    });
                }
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                let mut best: Option<(f64, V3)> = None;
                for (t, p) in cylinder_side(o, d, *radius) {
                    if p[1].abs() <= *half_height {
                        best = Some((t, normalize([p[0], 0.0, p[2]])));
                        break;
                    }
                }
                if d[1].abs() > EPS {
                    for cap in [-half_height, *half_height] {
                        let t = (cap - o[1]) / d[1];
                        let p = add(o, scale(d, t));
                        if t > EPS
                            && p[0].hypot(p[2]) <= *radius
                            && best.is_none_or(|(bt, _)| t < bt)
                        {
                            best = Some((t, [0.0, cap.signum(), 0.0]));
                        }
                    }
                }
                if let Some((t, n)) = best {
                    let front = dot(n, d) < 0.0;
                    let p = add(o, scale(d, t));
                    out.push(Hit {
                        t,
                        normal: if front { n } else { scale(n, -1.0) },
                        front,
                        uv: [p[0], p[1]],
                        cutout: None,
                    });
                }
            }
            Shape::Mesh(m) => {
                if let Some(h) = m.intersect(o, d) {
                    out.push(h);
                }
            }
        }
    }
}

/// The hits of a local ray on a [`Shape::Slab`]: the entry face (a surface, or
/// a portal when the entry point lies in a cutout), then for a portal the exit
/// portal or the cutout's inner wall; a ray entering beside the plate's outline
/// and reaching the solid meets a side face.
fn thick_plate_hits(
    o: V3,
    d: V3,
    half: [f64; 2],
    cutouts: &[Cutout],
    z: [f64; 2],
    out: &mut Vec<Hit>,
) {
    if d[2].abs() < EPS {
        return;
    }
    let (ta, tb) = ((z[0] - o[2]) / d[2], (z[1] - o[2]) / d[2]);
    let (t0, t1) = (ta.min(tb), ta.max(tb));
    if t0 <= EPS {
        return;
    }
    let at = |t: f64| {
        let p = add(o, scale(d, t));
        [p[0], p[1]]
    };
    let in_rect = |q: [f64; 2]| q[0].abs() <= half[0] && q[1].abs() <= half[1];
    // the first parameter in (lo, hi] where `inside` turns from true to false
    let leave = |mut lo: f64, mut hi: f64, inside: &dyn Fn([f64; 2]) -> bool| {
        for _ in 0..48 {
            let m = 0.5 * (lo + hi);
            if inside(at(m)) { lo = m } else { hi = m }
        }
        hi
    };
    let face = if d[2] < 0.0 {
        [0.0, 0.0, 1.0]
    } else {
        [0.0, 0.0, -1.0]
    };
    let (p0, p1) = (at(t0), at(t1));
    if in_rect(p0) {
        let Some(k) = cutout_of(cutouts, p0) else {
            out.push(Hit {
                t: t0,
                normal: face,
                front: true,
                uv: p0,
                cutout: None,
            });
            return;
        };
        out.push(Hit {
            t: t0,
            normal: face,
            front: true,
            uv: p0,
            cutout: Some(k),
        });
        let hole = &cutouts[k];
        if hole.contains(p1) {
            out.push(Hit {
                t: t1,
                normal: scale(face, -1.0),
                front: false,
                uv: p1,
                cutout: Some(k),
            });
            return;
        }
        // cutouts are convex and lie inside the outline with a margin: the ray
        // leaves this one into the solid, through its inner wall
        let t = leave(t0, t1, &|q| hole.contains(q));
        let q = at(t);
        let g = hole.outward(q);
        out.push(Hit {
            t,
            normal: [-g[0], -g[1], 0.0],
            front: true,
            uv: q,
            cutout: None,
        });
    } else if in_rect(p1) && cutout_of(cutouts, p1).is_none() {
        // through a side face: where the track enters the outline
        let t = leave(t0, t1, &|q| !in_rect(q));
        let q = at(t);
        let normal = if q[0].abs() - half[0] > q[1].abs() - half[1] {
            [q[0].signum(), 0.0, 0.0]
        } else {
            [0.0, q[1].signum(), 0.0]
        };
        out.push(Hit {
            t,
            normal,
            front: true,
            uv: q,
            cutout: None,
        });
    }
}

/// Crossings of the infinite cylinder `x^2 + z^2 = r^2` (axis y), nearest first.
fn cylinder_side(o: V3, d: V3, r: f64) -> Vec<(f64, V3)> {
    let a = d[0] * d[0] + d[2] * d[2];
    if a < EPS {
        return Vec::new();
    }
    let b = o[0] * d[0] + o[2] * d[2];
    let c = o[0] * o[0] + o[2] * o[2] - r * r;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let s = disc.sqrt();
    [(-b - s) / a, (-b + s) / a]
        .into_iter()
        .filter(|&t| t > EPS)
        .map(|t| (t, add(o, scale(d, t))))
        .collect()
}

/// Entry of a ray into a box: distance, axis and the sign of the entry face's
/// normal; `None` when it misses or starts inside.
fn slab_entry(o: V3, d: V3, b: [V3; 2]) -> Option<(f64, usize, f64)> {
    let (mut tmin, mut tmax) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut axis, mut sign) = (0, 1.0);
    for i in 0..3 {
        if d[i].abs() < EPS {
            if o[i] < b[0][i] || o[i] > b[1][i] {
                return None;
            }
            continue;
        }
        let t1 = (b[0][i] - o[i]) / d[i];
        let t2 = (b[1][i] - o[i]) / d[i];
        let (near, far) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
        if near > tmin {
            tmin = near;
            axis = i;
            sign = if d[i] > 0.0 { -1.0 } else { 1.0 };
        }
        tmax = tmax.min(far);
    }
    (tmin <= tmax && tmin > EPS).then_some((tmin, axis, sign))
}

/// Whether a ray hits a box at a distance below `limit`.
fn slab_hits(o: V3, inv: V3, b: &[V3; 2], limit: f64) -> bool {
    let (mut tmin, mut tmax) = (0.0_f64, limit);
    for i in 0..3 {
        let t1 = (b[0][i] - o[i]) * inv[i];
        let t2 = (b[1][i] - o[i]) * inv[i];
        tmin = tmin.max(t1.min(t2));
        tmax = tmax.min(t1.max(t2));
    }
    tmin <= tmax
}

/// A triangle mesh with a median-split bounding-volume hierarchy.
#[derive(Debug, Clone)]
pub struct TriMeshShape {
    /// Vertices.
    pub vertices: Vec<V3>,
    /// Triangles (counter-clockwise seen from outside).
    pub triangles: Vec<[usize; 3]>,
    nodes: Vec<Node>,
    order: Vec<usize>,
}

#[derive(Debug, Clone)]
struct Node {
    bounds: [V3; 2],
    /// Leaf: range into `order`; inner: children.
    start: usize,
    end: usize,
    children: Option<[usize; 2]>,
}

const LEAF: usize = 4;

impl TriMeshShape {
    /// Builds the hierarchy.
    pub fn new(vertices: Vec<V3>, triangles: Vec<[usize; 3]>) -> TriMeshShape {
        let mut m = TriMeshShape {
            order: (0..triangles.len()).collect(),
            vertices,
            triangles,
            nodes: Vec::new(),
        };
        if !m.triangles.is_empty() {
            m.build(0, m.triangles.len());
        }
        m
    }

    fn centroid(&self, t: usize) -> V3 {
        let [a, b, c] = self.triangles[t];
        scale(
            add(add(self.vertices[a], self.vertices[b]), self.vertices[c]),
            1.0 / 3.0,
        )
    }

    fn build(&mut self, start: usize, end: usize) -> usize {
        let mut bounds = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
        for &t in &self.order[start..end] {
            for &v in &self.triangles[t] {
                let p = self.vertices[v];
                bounds[0] = std::array::from_fn(|i| bounds[0][i].min(p[i]));
                bounds[1] = std::array::from_fn(|i| bounds[1][i].max(p[i]));
            }
        }
        let id = self.nodes.len();
        self.nodes.push(Node {
            bounds,
            start,
            end,
            children: None,
        });
        if end - start > LEAF {
            let ext = sub(bounds[1], bounds[0]);
            let axis = (0..3)
                .max_by(|&a, &b| ext[a].total_cmp(&ext[b]))
                .unwrap_or(0);
            let mut slice: Vec<usize> = self.order[start..end].to_vec();
            slice.sort_by(|&a, &b| self.centroid(a)[axis].total_cmp(&self.centroid(b)[axis]));
            self.order[start..end].copy_from_slice(&slice);
            let mid = start + (end - start) / 2;
            let l = self.build(start, mid);
            let r = self.build(mid, end);
            self.nodes[id].children = Some([l, r]);
        }
        id
    }

    /// Nearest hit of a local ray.
    fn intersect(&self, o: V3, d: V3) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = d.map(|x| if x.abs() < 1e-300 { 1e300 } else { 1.0 / x });
        let mut best: Option<(f64, usize)> = None;
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            let limit = best.map_or(f64::INFINITY, |b| b.0);
            if !slab_hits(o, inv, &node.bounds, limit) {
                continue;
            }
            match node.children {
                Some([l, r]) => stack.extend([l, r]),
                None => {
                    for &t in &self.order[node.start..node.end] {
                        if let Some(dist) = self.triangle(t, o, d)
                            && best.is_none_or(|b| dist < b.0)
                        {
                            best = Some((dist, t));
                        }
                    }
                }
            }
        }
        let (t, tri) = best?;
        let [a, b, c] = self.triangles[tri].map(|i| self.vertices[i]);
        let n = normalize(cross(sub(b, a), sub(c, a)));
        let front = dot(n, d) < 0.0;
        let p = add(o, scale(d, t));
        Some(Hit {
            t,
            normal: if front { n } else { scale(n, -1.0) },
            front,
            uv: [p[0], p[1]],
            cutout: None,
        })
    }

    /// Moller-Trumbore.
    fn triangle(&self, t: usize, o: V3, d: V3) -> Option<f64> {
        let [a, b, c] = self.triangles[t].map(|i| self.vertices[i]);
        let e1 = sub(b, a);
        let e2 = sub(c, a);
        let p = cross(d, e2);
        let det = dot(e1, p);
        if det.abs() < 1e-14 {
            return None;
        }
        let inv = 1.0 / det;
        let s = sub(o, a);
        let u = dot(s, p) * inv;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let q = cross(s, e1);
        let v = dot(d, q) * inv;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let dist = dot(e2, q) * inv;
        (dist > EPS).then_some(dist)
    }
}

/// A shape placed in the world.
#[derive(Debug, Clone)]
pub struct Placed {
    /// The shape.
    pub shape: Shape,
    /// Its placement.
    pub frame: Frame,
}

impl Placed {
    /// Hits of the world ray `o + t d` (`d` unit), nearest first, in world terms.
    pub fn hits(&self, o: V3, d: V3) -> Vec<Hit> {
        let lo = self.frame.to_local(o);
        let ld = self.frame.dir_to_local(d);
        let mut out = Vec::new();
        self.shape.hits_local(lo, ld, &mut out);
        for h in &mut out {
            h.normal = self.frame.dir_to_world(h.normal);
        }
        out.sort_by(|a, b| a.t.total_cmp(&b.t));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One cutout of each kind, centred on (1, 1).
    fn one_of_each_cutout() -> [Cutout; 4] {
        [
            Cutout::Circle {
                c: [1.0, 1.0],
                r: 0.5,
            },
            Cutout::Ellipse {
                c: [1.0, 1.0],
                a: 0.5,
                b: 0.2,
                angle: 0.3,
            },
            Cutout::Slot {
                c: [1.0, 1.0],
                half_len: 0.4,
                r: 0.1,
                angle: 1.0,
            },
            Cutout::RoundRect {
                c: [1.0, 1.0],
                half: [0.4, 0.2],
                r: 0.05,
                angle: 0.2,
            },
        ]
    }

    #[test]
    fn cutouts_contain_their_centers_and_not_far_points() {
        let shapes = one_of_each_cutout();
        for s in shapes {
            assert!(s.contains([1.0, 1.0]), "{s:?}");
            assert!(!s.contains([2.0, 2.0]), "{s:?}");
            assert!(s.area() > 0.0);
        }
    }

    #[test]
    fn a_slab_opening_is_a_portal_with_an_inner_wall() {
        // a 4 cm thick plate at 2 m, a circular opening of radius 10 cm
        let slab = Placed {
            shape: Shape::Slab {
                half: [0.5, 0.5],
                cutouts: vec![Cutout::Circle {
                    c: [0.0, 0.0],
                    r: 0.1,
                }],
                z: [0.0, 0.04],
            },
            frame: Frame::new([0.0, 0.0, 2.0], 0.0, 0.0, 0.0),
        };
        // straight through the centre: entry and exit portals, no surface
        let h = slab.hits([0.0; 3], [0.0, 0.0, 1.0]);
        assert_eq!(h.len(), 2, "{h:?}");
        assert!(h.iter().all(|h| h.cutout == Some(0)));
        assert!((h[0].t - 2.0).abs() < 1e-9 && (h[1].t - 2.04).abs() < 1e-9);
        // on the material: the face, facing the camera
        let h = slab.hits([0.0; 3], normalize([0.2, 0.0, 2.0]));
        assert_eq!(h.len(), 1);
        assert_eq!(h[0].cutout, None);
        assert!(h[0].normal[2] < -0.99);
        // entering the opening 1 cm inside its rim, aimed outwards: the inner wall,
        // between the two faces, its normal in the plate's plane facing the axis
        let o = [-0.5, 0.0, 0.0];
        let d = normalize(sub([0.09, 0.0, 2.0], o));
        let h = slab.hits(o, d);
        assert_eq!(h[0].cutout, Some(0), "{h:?}");
        let wall = h
            .iter()
            .find(|h| h.cutout.is_none())
            .expect("an inner wall");
        let p = add(o, scale(d, wall.t));
        assert!(p[2] > 2.0 && p[2] < 2.04, "{p:?}");
        assert!((p[0].hypot(p[1]) - 0.1).abs() < 1e-6, "{p:?}");
        assert!(
            wall.normal[0] < -0.99 && wall.normal[2].abs() < 1e-9,
            "{:?}",
            wall.normal
        );
        // the zero-thickness plate lets the same ray through
        let plate = Placed {
            shape: Shape::Plate {
                half: [0.5, 0.5],
                cutouts: vec![Cutout::Circle {
                    c: [0.0, 0.0],
                    r: 0.1,
                }],
            },
            frame: slab.frame,
        };
        assert!(plate.hits(o, d).iter().all(|h| h.cutout.is_some()));
        // entering beside the outline, aimed inwards: the side face at x = 0.5
        let o = [1.0, 0.0, 0.0];
        let d = normalize(sub([0.502, 0.0, 2.0], o));
        let h = slab.hits(o, d);
        assert_eq!(h.len(), 1, "{h:?}");
        let p = add(o, scale(d, h[0].t));
        assert!(
            (p[0] - 0.5).abs() < 1e-6 && p[2] > 2.0 && p[2] < 2.04,
            "{p:?}"
        );
        assert_eq!(h[0].normal, [1.0, 0.0, 0.0]);
        // beside it and aimed away: nothing
        assert!(slab.hits([0.0; 3], normalize([0.51, 0.0, 2.0])).is_empty());
    }

    #[test]
    fn cutout_normals_point_out_of_the_cutout() {
        let shapes = one_of_each_cutout();
        for s in shapes {
            // walk out from the centre in 16 directions to the outline
            for k in 0..16 {
                let a = k as f64 * std::f64::consts::PI / 8.0;
                let dir = [a.cos(), a.sin()];
                let (mut lo, mut hi) = (0.0, 2.0);
                for _ in 0..60 {
                    let m = 0.5 * (lo + hi);
                    if s.contains([1.0 + m * dir[0], 1.0 + m * dir[1]]) {
                        lo = m;
                    } else {
                        hi = m;
                    }
                }
                let q = [1.0 + hi * dir[0], 1.0 + hi * dir[1]];
                let n = s.outward(q);
                assert!((n[0].hypot(n[1]) - 1.0).abs() < 1e-9);
                // a step along the normal leaves the cutout, a step against it enters
                let e = 1e-4;
                assert!(!s.contains([q[0] + e * n[0], q[1] + e * n[1]]), "{s:?} {k}");
                assert!(s.contains([q[0] - e * n[0], q[1] - e * n[1]]), "{s:?} {k}");
            }
        }
    }

    #[test]
    fn every_primitive_is_hit_head_on() {
        let f = Frame::new([0.0, 0.0, 3.0], 0.0, 0.0, 0.0);
        let tri = TriMeshShape::new(
            vec![[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 2, 1]],
        );
        let shapes = [
            Shape::Plate {
                half: [1.0, 1.0],
                cutouts: vec![],
            },
            Shape::Sphere { radius: 1.0 },
            Shape::Cuboid { half: [1.0; 3] },
            Shape::Cylinder {
                radius: 1.0,
                half_height: 1.0,
            },
            Shape::Shell {
                radius: 1.0,
                half_angle: 1.0,
                half_height: 1.0,
                cutouts: vec![],
            },
            Shape::Mesh(Box::new(tri)),
        ];
        for shape in shapes {
            let p = Placed { shape, frame: f };
            let h = p.hits([0.0; 3], [0.0, 0.0, 1.0]);
            assert!(!h.is_empty(), "{:?}", p.shape);
            assert!(h[0].t >= 1.99 && h[0].t <= 3.01, "{:?} {}", p.shape, h[0].t);
            assert!(h[0].normal[2] < -0.99, "{:?}", h[0].normal);
        }
    }
}
