//! Analytic fixtures: planar grids with gaps of known shape, and a two-plane
//! occlusion scene. Every generator is deterministic (seeded where random).

use crate::view::{InputKind, Intrinsics, P3, RangeView, ViewBuilder};

/// A region cut out of a planar grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gap {
    /// Points strictly within `radius` of `center` are missing.
    Disk {
        /// Center `(x, y)`.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
    /// Points with `inner < distance < outer` from `center` are missing (a gap
    /// with an island inside).
    Ring {
        /// Center `(x, y)`.
        center: [f64; 2],
        /// Inner radius (the island).
        inner: f64,
        /// Outer radius.
        outer: f64,
    },
    /// Points inside the axis-aligned box are missing.
    Rect {
        /// Lower corner.
        min: [f64; 2],
        /// Upper corner.
        max: [f64; 2],
    },
}

impl Gap {
    /// Whether `(x, y)` falls in the gap.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match *self {
            Gap::Disk { center, radius } => (x - center[0]).hypot(y - center[1]) < radius,
            Gap::Ring {
                center,
                inner,
                outer,
            } => {
                let d = (x - center[0]).hypot(y - center[1]);
                d > inner && d < outer
            }
            Gap::Rect { min, max } => x > min[0] && x < max[0] && y > min[1] && y < max[1],
        }
    }
}

/// A small deterministic generator (SplitMix64) so fixtures need no crate.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// Seeds the generator.
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    /// Next value, uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Parameters of [`plane_grid`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneGrid {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Distance between grid points, scene units.
    pub spacing: f64,
    /// Height of the plane (`z`); the viewpoint is the origin.
    pub z: f64,
    /// Missing regions, in the plane's `(x, y)` (origin at grid point (0, 0)).
    pub gaps: Vec<Gap>,
    /// Jitter each point inside its cell by up to this fraction of the spacing
    /// (0 = exact grid), seeded.
    pub jitter: f64,
    /// Seed for the jitter.
    pub seed: u64,
    /// Produce an organized view (pixel grid) instead of scattered points.
    pub organized: bool,
}

impl Default for PlaneGrid {
    fn default() -> Self {
        PlaneGrid {
            width: 80,
            height: 80,
            spacing: 0.01,
            z: 2.0,
            gaps: Vec::new(),
            jitter: 0.0,
            seed: 1,
            organized: false,
        }
    }
}

/// A planar grid of points at height `z` with the given gaps: seen from the
/// origin, a wall facing the sensor. Scattered views use the `xy` positions
/// through the perspective projection, which preserves the grid shape.
pub fn plane_grid(p: &PlaneGrid) -> RangeView {
    let kind = if p.organized {
        InputKind::PlyGrid
    } else {
        InputKind::PlyPoints
    };
    let mut b = if p.organized {
        ViewBuilder::new_grid(kind, [0.0; 3], p.width, p.height)
    } else {
        ViewBuilder::new(kind, [0.0; 3])
    };
    let mut rng = Rng::new(p.seed);
    // Center the grid on the optical axis.
    let ox = (p.width as f64 - 1.0) * p.spacing / 2.0;
    let oy = (p.height as f64 - 1.0) * p.spacing / 2.0;
    for v in 0..p.height {
        for u in 0..p.width {
            let mut x = u as f64 * p.spacing;
            let mut y = v as f64 * p.spacing;
            if p.jitter > 0.0 {
                x += (rng.next_f64() - 0.5) * p.jitter * p.spacing;
                y += (rng.next_f64() - 0.5) * p.jitter * p.spacing;
            }
            if p.gaps.iter().any(|g| g.contains(x, y)) {
                continue;
            }
            let q = [x - ox, y - oy, p.z];
            if p.organized {
                b.push_pixel(q, u, v);
            } else {
                b.push(q);
            }
        }
    }
    b.finish().expect("a plane grid has at least 3 points")
}

/// Converts grid-plane coordinates of [`plane_grid`] to the view's frame.
pub fn plane_point(p: &PlaneGrid, x: f64, y: f64) -> P3 {
    let ox = (p.width as f64 - 1.0) * p.spacing / 2.0;
    let oy = (p.height as f64 - 1.0) * p.spacing / 2.0;
    [x - ox, y - oy, p.z]
}

/// A pinhole depth image (`width` x `height`, 60 degree hfov, OpenCV frame) of a
/// far wall at depth `far` with a near rectangle at depth `near` covering the
/// pixel box `[u0, u1) x [v0, v1)`. Returned as scattered points (the occlusion
/// case of SPEC step 3: veil triangles join the two depths).
pub struct TwoPlanes {
    /// Image columns.
    pub width: u32,
    /// Image rows.
    pub height: u32,
    /// Depth of the far wall.
    pub far: f64,
    /// Depth of the near rectangle.
    pub near: f64,
    /// Pixel box of the near rectangle: `[u0, v0, u1, v1]`.
    pub near_box: [u32; 4],
}

impl Default for TwoPlanes {
    fn default() -> Self {
        TwoPlanes {
            width: 64,
            height: 48,
            far: 4.0,
            near: 2.0,
            near_box: [24, 16, 40, 32],
        }
    }
}

impl TwoPlanes {
    /// Whether pixel `(u, v)` sees the near rectangle.
    pub fn is_near(&self, u: u32, v: u32) -> bool {
        let [u0, v0, u1, v1] = self.near_box;
        u >= u0 && u < u1 && v >= v0 && v < v1
    }

    /// The scene as scattered points (organized = false) or a pixel grid.
    pub fn view(&self, organized: bool) -> RangeView {
        let k = Intrinsics::from_hfov(self.width, self.height, 60.0);
        let kind = if organized {
            InputKind::Exr
        } else {
            InputKind::PlyPoints
        };
        let mut b = if organized {
            ViewBuilder::new_grid(kind, [0.0; 3], self.width, self.height)
        } else {
            ViewBuilder::new(kind, [0.0; 3])
        };
        b.intrinsics(k);
        for v in 0..self.height {
            for u in 0..self.width {
                let z = if self.is_near(u, v) {
                    self.near
                } else {
                    self.far
                };
                let p = k.unproject_planar(u as f64, v as f64, z);
                if organized {
                    b.push_pixel(p, u, v);
                } else {
                    b.push(p);
                }
            }
        }
        b.finish().expect("the scene has points")
    }
}
