//! Regions of removed triangles (SPEC "Hole detection" step 4): connected
//! components across shared edges. A region that shares an edge with the outer
//! face (the convex hull) is border; every other region is a hole candidate.

use crate::mesh::{NONE, TriMesh};

/// The removed-triangle components of a mesh.
#[derive(Debug, Clone)]
pub struct Regions {
    /// Region id of every triangle ([`NONE`] for kept triangles).
    pub region_of: Vec<u32>,
    /// Triangles of each region, in discovery order.
    pub triangles: Vec<Vec<u32>>,
    /// Whether each region reaches the outer face.
    pub touches_hull: Vec<bool>,
}

/// Groups the removed triangles into regions, seeded from the lowest triangle
/// index (deterministic).
pub fn find_regions(mesh: &TriMesh, removed: &[bool]) -> Regions {
    let mut region_of = vec![NONE; mesh.triangles.len()];
    let mut triangles = Vec::new();
    let mut touches_hull = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..mesh.triangles.len() {
        if !removed[seed] || region_of[seed] != NONE {
            continue;
        }
        let id = triangles.len() as u32;
        let mut members = Vec::new();
        let mut hull = false;
        region_of[seed] = id;
        stack.push(seed as u32);
        while let Some(t) = stack.pop() {
            members.push(t);
            for &u in &mesh.neighbors[t as usize] {
                if u == NONE {
                    hull = true;
                } else if removed[u as usize] && region_of[u as usize] == NONE {
                    region_of[u as usize] = id;
                    stack.push(u);
                }
            }
        }
        members.sort_unstable();
        triangles.push(members);
        touches_hull.push(hull);
    }
    Regions {
        region_of,
        triangles,
        touches_hull,
    }
}

/// Connected components of all triangles across shared edges (for range meshes).
pub fn components(mesh: &TriMesh) -> Vec<u32> {
    let all = vec![true; mesh.triangles.len()];
    find_regions(mesh, &all).region_of
}
