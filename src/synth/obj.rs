//! A minimal Wavefront OBJ reader for the meshes placed in synthetic scenes:
//! `v x y z` and `f a b c ...` lines (indices 1-based or negative, `a/t/n`
//! forms accepted, polygons fanned), everything else ignored.

use super::raycast::V3;

/// A triangle mesh read from OBJ.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObjMesh {
    /// Vertices.
    pub vertices: Vec<V3>,
    /// Triangles.
    pub triangles: Vec<[usize; 3]>,
}

/// Parses OBJ text; errors name the 1-based line.
///
/// ```
/// let m = lacuna::synth::obj::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n").unwrap();
/// assert_eq!(m.triangles, vec![[0, 1, 3], [0, 3, 2]]);
/// assert!(lacuna::synth::obj::parse_obj("f 1 2 3\n").is_err());
/// ```
pub fn parse_obj(text: &str) -> Result<ObjMesh, String> {
    let mut m = ObjMesh::default();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let mut p = [0.0; 3];
                for slot in &mut p {
                    *slot = it
                        .next()
                        .and_then(|s| s.parse::<f64>().ok())
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| format!("line {n}: bad vertex"))?;
                }
                m.vertices.push(p);
            }
            Some("f") => {
                let mut idx = Vec::new();
                for tok in it {
                    let first = tok.split('/').next().unwrap_or("");
                    let k: i64 = first
                        .parse()
                        .map_err(|_| format!("line {n}: bad face index '{tok}'"))?;
                    let len = m.vertices.len() as i64;
                    let k = if k < 0 { len + k } else { k - 1 };
                    if k < 0 || k >= len {
                        return Err(format!("line {n}: face index {tok} out of range"));
                    }
                    idx.push(k as usize);
                }
                if idx.len() < 3 {
                    return Err(format!("line {n}: face with fewer than 3 vertices"));
                }
                for w in 1..idx.len() - 1 {
                    m.triangles.push([idx[0], idx[w], idx[w + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok(m)
}

impl ObjMesh {
    /// Keeps the connected component (through shared vertices) with the most
    /// triangles, e.g. Suzanne's head without its separate eyes.
    pub fn largest_component(&self) -> ObjMesh {
        let mut parent: Vec<usize> = (0..self.vertices.len()).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for t in &self.triangles {
            for e in 1..3 {
                let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[e]));
                parent[a] = b;
            }
        }
        let mut count = vec![0usize; self.vertices.len()];
        for t in &self.triangles {
            let r = find(&mut parent, t[0]);
            count[r] += 1;
        }
        let Some(best) = (0..count.len()).max_by_key(|&i| (count[i], usize::MAX - i)) else {
            return self.clone();
        };
        let triangles = self
            .triangles
            .iter()
            .filter(|t| find(&mut parent, t[0]) == best)
            .copied()
            .collect();
        ObjMesh {
            vertices: self.vertices.clone(),
            triangles,
        }
    }

    /// Centres the bounding box on the origin and scales its largest extent to
    /// `size`.
    pub fn normalized(&self, size: f64) -> ObjMesh {
        let used: Vec<usize> = self.triangles.iter().flatten().copied().collect();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &v in &used {
            for i in 0..3 {
                lo[i] = lo[i].min(self.vertices[v][i]);
                hi[i] = hi[i].max(self.vertices[v][i]);
            }
        }
        let ext = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
        let s = if ext > 0.0 { size / ext } else { 1.0 };
        let vertices = self
            .vertices
            .iter()
            .map(|p| std::array::from_fn(|i| (p[i] - (lo[i] + hi[i]) / 2.0) * s))
            .collect();
        ObjMesh {
            vertices,
            triangles: self.triangles.clone(),
        }
    }
}
