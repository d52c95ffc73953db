//! Hole detection (SPEC "Hole detection" steps 4-6): regions of removed
//! triangles, border versus hole, contour tracing, islands, `min_contour`; and for
//! range meshes, boundary loops with the longest loop of each connected component
//! as the border.
//!
//! [`detect`] is a plain function of the view, its [`TriMesh`] and the triangles
//! the long-edge rule removed; [`check`] verifies the result's invariants and is
//! used by the tests.

pub mod contour;
pub mod hole;
pub mod regions;

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

pub use hole::{Border, Detection, Hole};

use crate::mesh::spacing::{ISOTROPIC_BELOW, Metric, median};
use crate::mesh::{NONE, TriMesh};
use crate::view::RangeView;
use contour::{half_edge, is_boundary, trace_loop};
use hole::{closed_length, signed_area_2d, vector_area};

/// How the outer boundary of a range mesh is found (`--outer`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outer {
    /// The longest boundary loop of each connected component is its border (a
    /// range mesh is disk-like). Default.
    Longest,
    /// Every boundary loop is a hole (complete models).
    None,
}

/// Hole detection parameters. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Regions whose contour has fewer points are noise, only counted (default 12).
    /// On scattered views (PLY points, LAS/LAZ) a region is also a hole when its
    /// contour spans at least this many local sampling spacings where the sampling
    /// is anisotropic, measured in the view's metric ([`crate::mesh::spacing::Metric`]): under sparse scan lines a
    /// small hole's rim crosses few lines, so it has few points but a long rim.
    pub min_contour: usize,
    /// Border rule for range meshes (default `longest`).
    pub outer: Outer,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            min_contour: 12,
            outer: Outer::Longest,
        }
    }
}

/// Detects the holes of one view.
///
/// `removed[t]` says which triangles the long-edge rule removed
/// ([`crate::mesh::long_edges::remove_long_edges`]); range meshes remove none.
/// `metrics` are the per-vertex sampling metrics of a scattered view
/// ([`crate::mesh::long_edges::Removal::metrics`]; empty otherwise): with them, a
/// region is a hole when its contour has `min_contour` points or, where the
/// sampling is anisotropic, spans `min_contour` spacings ([`metric_length`]).
pub fn detect(
    view: &RangeView,
    mesh: &TriMesh,
    removed: &[bool],
    metrics: &[Metric],
    params: &Params,
) -> Detection {
    if mesh.from_mesh {
        detect_mesh(view, mesh, params)
    } else {
        detect_delaunay(view, mesh, removed, metrics, params)
    }
}

/// Whether the sampling around `contour` is anisotropic: the median anisotropy of
/// its vertices' metrics exceeds [`ISOTROPIC_BELOW`] (below it the metric is made
/// isotropic).
fn anisotropic(metrics: &[Metric], contour: &[u32]) -> bool {
    let a: Vec<f64> = contour
        .iter()
        .map(|&v| metrics[v as usize].anisotropy())
        .collect();
    median(&a) > ISOTROPIC_BELOW
}

/// The length of the closed `contour` in local sampling spacings: each edge
/// measured in the metrics of its two ends, the smaller taken (as the long-edge
/// test does, so an edge never counts longer than the gap test saw it).
pub fn metric_length(mesh: &TriMesh, metrics: &[Metric], contour: &[u32]) -> f64 {
    let n = contour.len();
    (0..n)
        .map(|i| {
            let (a, b) = (contour[i] as usize, contour[(i + 1) % n] as usize);
            let (pa, pb) = (mesh.positions[a], mesh.positions[b]);
            let e = [pb[0] - pa[0], pb[1] - pa[1]];
            metrics[a].length(e).min(metrics[b].length(e))
        })
        .sum()
}

fn make_hole(
    view: &RangeView,
    mesh: &TriMesh,
    contour: Vec<u32>,
    islands: Vec<Vec<u32>>,
    removed: usize,
) -> Hole {
    Hole {
        id: 0,
        perimeter: closed_length(&view.points, &contour),
        area: vector_area(&view.points, &contour),
        area_2d: signed_area_2d(&mesh.positions, &contour).abs(),
        contour,
        islands,
        removed_triangles: removed,
    }
}

fn detect_delaunay(
    view: &RangeView,
    mesh: &TriMesh,
    removed: &[bool],
    metrics: &[Metric],
    params: &Params,
) -> Detection {
    // Under isotropic sampling a rim's points are its length in spacings; only
    // under anisotropic sampling (scan lines) do they undercount it.
    let big_enough = |contour: &[u32]| {
        contour.len() >= params.min_contour
            || (metrics.len() == mesh.positions.len()
                && anisotropic(metrics, contour)
                && metric_length(mesh, metrics, contour) >= params.min_contour as f64)
    };
    let regions = regions::find_regions(mesh, removed);
    let mut visited = vec![false; 3 * mesh.triangles.len()];
    let mut holes = Vec::new();
    let mut small_regions = Vec::new();
    for (r, members) in regions.triangles.iter().enumerate() {
        if regions.touches_hull[r] {
            continue;
        }
        let inside = |t: u32| regions.region_of[t as usize] == r as u32;
        let mut loops: Vec<Vec<u32>> = Vec::new();
        for &t in members {
            for e in 0..3 {
                if visited[half_edge(t, e)] || !is_boundary(mesh, &inside, t, e) {
                    continue;
                }
                // A failed trace can only come from a corrupt mesh; its region
                // is then skipped rather than reported with a broken contour.
                if let Ok(l) = trace_loop(mesh, &inside, (t, e), &mut visited) {
                    loops.push(l);
                }
            }
        }
        if loops.is_empty() {
            continue;
        }
        // The enclosing loop has the largest absolute signed area in 2D.
        let outer = (0..loops.len())
            .max_by(|&a, &b| {
                let sa = signed_area_2d(&mesh.positions, &loops[a]).abs();
                let sb = signed_area_2d(&mesh.positions, &loops[b]).abs();
                sa.total_cmp(&sb).then(b.cmp(&a))
            })
            .unwrap_or(0);
        let contour = loops.swap_remove(outer);
        if !big_enough(&contour) {
            small_regions.push(contour);
            continue;
        }
        holes.push(make_hole(view, mesh, contour, loops, members.len()));
    }
    // Border loops: the kept surface's boundary toward the outer face and the
    // regions that reach it.
    let kept = |t: u32| !removed[t as usize];
    let mut borders = Vec::new();
    // Only kept triangles on the outer face or beside a region that reaches it
    // can start a border loop: marked from those regions' triangles.
    let mut beside_outside = vec![false; mesh.triangles.len()];
    for (members, _) in (regions.triangles.iter().zip(&regions.touches_hull)).filter(|(_, h)| **h) {
        for &u in members {
            for &t in &mesh.neighbors[u as usize] {
                if t != NONE && !removed[t as usize] {
                    beside_outside[t as usize] = true;
                }
            }
        }
    }
    for t in 0..mesh.triangles.len() as u32 {
        if !beside_outside[t as usize] && !mesh.neighbors[t as usize].contains(&NONE) {
            continue;
        }
        for e in 0..3 {
            let n = mesh.neighbors[t as usize][e];
            let toward_outside = n == NONE || {
                let r = regions.region_of[n as usize];
                r != NONE && regions.touches_hull[r as usize]
            };
            if removed[t as usize] || !toward_outside || visited[half_edge(t, e)] {
                continue;
            }
            if let Ok(l) = trace_loop(mesh, &kept, (t, e), &mut visited) {
                borders.push(Border {
                    points: l.len(),
                    length: closed_length(&view.points, &l),
                    vertices: l,
                });
            }
        }
    }
    finish(mesh, removed, holes, borders, small_regions)
}

fn detect_mesh(view: &RangeView, mesh: &TriMesh, params: &Params) -> Detection {
    let component = regions::components(mesh);
    let all = |_: u32| true;
    let mut visited = vec![false; 3 * mesh.triangles.len()];
    // (component, loop) in discovery order.
    let mut loops: Vec<(u32, Vec<u32>)> = Vec::new();
    for t in 0..mesh.triangles.len() as u32 {
        for e in 0..3 {
            if mesh.neighbors[t as usize][e] != NONE || visited[half_edge(t, e)] {
                continue;
            }
            if let Ok(mut l) = trace_loop(mesh, &all, (t, e), &mut visited) {
                // Traced with the surface on the left; turn it so the hole is.
                l.reverse();
                loops.push((component[t as usize], l));
            }
        }
    }
    let lengths: Vec<f64> = loops
        .iter()
        .map(|(_, l)| closed_length(&view.points, l))
        .collect();
    let mut border_of: HashMap<u32, usize> = HashMap::new();
    if params.outer == Outer::Longest {
        for (i, (c, _)) in loops.iter().enumerate() {
            let best = border_of.entry(*c).or_insert(i);
            if lengths[i] > lengths[*best] {
                *best = i;
            }
        }
    }
    let mut holes = Vec::new();
    let mut borders = Vec::new();
    let mut small_regions = Vec::new();
    for (i, (c, l)) in loops.into_iter().enumerate() {
        if border_of.get(&c) == Some(&i) {
            borders.push(Border {
                points: l.len(),
                length: lengths[i],
                vertices: l,
            });
        } else if l.len() < params.min_contour {
            small_regions.push(l);
        } else {
            holes.push(make_hole(view, mesh, l, Vec::new(), 0));
        }
    }
    let none_removed = vec![false; mesh.triangles.len()];
    finish(mesh, &none_removed, holes, borders, small_regions)
}

fn finish(
    mesh: &TriMesh,
    removed: &[bool],
    mut holes: Vec<Hole>,
    borders: Vec<Border>,
    small_regions: Vec<Vec<u32>>,
) -> Detection {
    for (i, h) in holes.iter_mut().enumerate() {
        h.id = i as u32;
    }
    let faces = mesh
        .triangles
        .iter()
        .zip(removed)
        .filter(|(_, r)| !**r)
        .map(|(t, _)| *t)
        .collect();
    Detection {
        faces,
        holes,
        borders,
        small_regions,
        removed_triangles: removed.iter().filter(|&&r| r).count(),
    }
}

/// Checks the invariants of a detection: every contour and island edge separates
/// a removed triangle of the hole from a kept one (for range meshes: a face from
/// the outside), loops are closed (at least 3 points) and no directed edge is
/// used twice. `Err` describes the first violation.
pub fn check(mesh: &TriMesh, removed: &[bool], detection: &Detection) -> Result<(), String> {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.triangles.len() * 3);
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for e in 0..3 {
            directed.insert((tri[e], tri[(e + 1) % 3]), t as u32);
        }
    }
    let mut used = std::collections::HashSet::new();
    for h in &detection.holes {
        for l in std::iter::once(&h.contour).chain(&h.islands) {
            if l.len() < 3 {
                return Err(format!("hole {} has a loop of {} points", h.id, l.len()));
            }
            for i in 0..l.len() {
                let (a, b) = (l[i], l[(i + 1) % l.len()]);
                if !used.insert((a, b)) {
                    return Err(format!("hole {}: edge {a}->{b} used twice", h.id));
                }
                let ok = if mesh.from_mesh {
                    // The face is on the far side (b -> a) and nothing on this side.
                    directed.get(&(b, a)).is_some_and(|&t| {
                        let e = mesh.edge_index(t, b, a).unwrap_or(0);
                        mesh.neighbors[t as usize][e] == NONE
                    }) && !directed.contains_key(&(a, b))
                } else {
                    directed.get(&(a, b)).is_some_and(|&t| {
                        let e = mesh.edge_index(t, a, b).unwrap_or(0);
                        let n = mesh.neighbors[t as usize][e];
                        removed[t as usize] && n != NONE && !removed[n as usize]
                    })
                };
                if !ok {
                    return Err(format!(
                        "hole {}: edge {a}->{b} does not separate the hole from kept surface",
                        h.id
                    ));
                }
            }
        }
    }
    Ok(())
}
