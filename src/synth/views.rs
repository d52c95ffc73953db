//! One scene seen from several poses (`lacuna synth --views K`): the synthetic
//! check of the cross-view evidence (`detect --poses`).
//!
//! The scene keeps its world frame (the frame of the scanner of `lacuna synth`,
//! camera at the origin); the rig (camera and projector, moved together) stands
//! at `K` poses on an ellipse in the plane `z = 0` around the origin, `spread`
//! wide and half as high, every camera looking at the point of the optical axis
//! at the scene's median depth. View `k` sits at angle `2 pi k / K`, so
//! consecutive views are neighbours, as in a hand-held sequence.
//!
//! Each view is a complete `lacuna synth` scene of its own (depth map, true
//! depth, points, labels, label image), named `frame-XXXXXX` (7-Scenes style),
//! with its camera-to-world pose beside it as `frame-XXXXXX.pose.txt` (four rows
//! of four numbers, metres) and its truth from the simulator in that view: the
//! labels of a view are those of the scene moved into the view's camera frame.
//! Material patches stay on the surfaces (a dark patch is dark from every view),
//! each view draws its own noise.

use std::path::Path;

use super::raycast::{Frame, V3, cross, dot, normalize, sub};
use super::scene::Scene;
use super::{SceneFiles, SynthError, labels, sensor, write_scene};
use crate::io::atomic::{Target, write_atomic};

/// The poses of a multi-view scene. `Default` gives the shipped values.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    /// Number of views (at least 1; 1: the camera at the origin).
    pub views: usize,
    /// Width of the ellipse of camera positions, metres (default 0.3: a
    /// hand-held sweep of a few seconds; its height is half of it).
    pub spread: f64,
}

impl Default for Rig {
    fn default() -> Self {
        Rig {
            views: 4,
            spread: 0.3,
        }
    }
}

impl Rig {
    /// Checks the ranges.
    pub fn check(&self) -> Result<(), SynthError> {
        if self.views == 0 || self.views > 1000 {
            return Err(SynthError::Params(format!(
                "{} views is outside 1..1000",
                self.views
            )));
        }
        if !(self.spread.is_finite() && self.spread >= 0.0 && self.spread <= 10.0) {
            return Err(SynthError::Params(format!(
                "view spread {} m is outside 0..10",
                self.spread
            )));
        }
        Ok(())
    }
}

/// The name of view `k`.
pub fn frame_name(k: usize) -> String {
    format!("frame-{k:06}")
}

/// The median planar depth of the scene's first hits over a coarse grid of the
/// centre camera's rays (2 m when nothing is hit).
pub fn median_depth(scene: &Scene) -> f64 {
    let s = &scene.sensor;
    let k = crate::view::Intrinsics::from_hfov(s.width, s.height, s.hfov);
    let mut depths = Vec::new();
    for i in 0..16 {
        for j in 0..12 {
            let u = (i as f64 + 0.5) * s.width as f64 / 16.0;
            let v = (j as f64 + 0.5) * s.height as f64 / 12.0;
            let d = normalize([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0]);
            if let (Some((_, h)), _) = sensor::trace(scene, [0.0; 3], d)
                && h.t <= s.max_range
            {
                depths.push(h.t * d[2]);
            }
        }
    }
    if depths.is_empty() {
        return 2.0;
    }
    depths.sort_by(f64::total_cmp);
    depths[depths.len() / 2]
}

/// A camera at `centre` looking at `target` (OpenCV axes: x right, y down, z
/// forward; the world's y stays down).
pub fn look_at(centre: V3, target: V3) -> Frame {
    let z = normalize(sub(target, centre));
    let x = normalize(cross([0.0, 1.0, 0.0], z));
    let y = cross(z, x);
    Frame {
        origin: centre,
        rot: [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]],
    }
}

/// The camera-to-world pose of every view of `scene` (see the module docs).
///
/// ```
/// use lacuna::synth::views::{Rig, poses};
/// let scene = lacuna::synth::scene::random_scene(3, 64, 48);
/// let p = poses(&scene, &Rig { views: 4, spread: 0.3 });
/// assert_eq!(p.len(), 4);
/// assert!((p[0].origin[0] - 0.15).abs() < 1e-12 && (p[2].origin[0] + 0.15).abs() < 1e-12);
/// ```
pub fn poses(scene: &Scene, rig: &Rig) -> Vec<Frame> {
    if rig.views <= 1 {
        return vec![Frame::new([0.0; 3], 0.0, 0.0, 0.0)];
    }
    let target = [0.0, 0.0, median_depth(scene)];
    let (a, b) = (rig.spread / 2.0, rig.spread / 4.0);
    (0..rig.views)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * k as f64 / rig.views as f64;
            look_at([a * t.cos(), b * t.sin(), 0.0], target)
        })
        .collect()
}

/// The pose file of a view: the 4x4 camera-to-world matrix, one row a line.
///
/// ```
/// use lacuna::synth::raycast::Frame;
/// let text = lacuna::synth::views::pose_text(&Frame::new([1.0, 2.0, 3.0], 0.0, 0.0, 0.0));
/// assert_eq!(text.lines().count(), 4);
/// assert!(text.lines().last().unwrap().split_whitespace().eq(["0", "0", "0", "1"]));
/// ```
pub fn pose_text(eye: &Frame) -> String {
    let mut out = String::new();
    for i in 0..3 {
        let r = eye.rot[i];
        out += &format!(
            "{:.15e} {:.15e} {:.15e} {:.15e}\n",
            r[0] + 0.0,
            r[1] + 0.0,
            r[2] + 0.0,
            eye.origin[i] + 0.0
        );
    }
    out + "0 0 0 1\n"
}

/// `scene` in the camera frame of `eye`: every object moved by the inverse of
/// `eye` (the geometry [`labels::label`] traces; material patches are left in
/// place, the labels do not look at them).
fn in_camera_frame(scene: &Scene, eye: &Frame) -> Scene {
    let rt = |i: usize| [eye.rot[0][i], eye.rot[1][i], eye.rot[2][i]];
    let inv_rot = [rt(0), rt(1), rt(2)];
    let o = eye.origin;
    let inverse = Frame {
        origin: [
            -dot(inv_rot[0], o),
            -dot(inv_rot[1], o),
            -dot(inv_rot[2], o),
        ],
        rot: inv_rot,
    };
    let mut s = scene.clone();
    for obj in &mut s.objects {
        obj.placed.frame = inverse.then(&obj.placed.frame);
    }
    s
}

/// Renders view `k` of `scene` from `eye`, with its truth, named `name`.
pub fn view_files(
    scene: &Scene,
    eye: &Frame,
    k: usize,
    name: &str,
) -> Result<SceneFiles, SynthError> {
    let render = sensor::render_from(scene, eye, k as u64);
    let truth = labels::label(&in_camera_frame(scene, eye), &render, name);
    super::encode_scene(scene, &render, truth, name)
}

/// What [`write_views`] wrote.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ViewsSummary {
    /// Views written.
    pub views: usize,
    /// Non-border artifact regions over all views.
    pub artifacts: usize,
    /// Non-border opening regions over all views.
    pub openings: usize,
}

/// Writes the views of `scene` into `dir` (created if missing): per view the
/// files of [`super::write_scene`] and `frame-XXXXXX.pose.txt`.
pub fn write_views(dir: &Path, scene: &Scene, rig: &Rig) -> Result<ViewsSummary, SynthError> {
    rig.check()?;
    std::fs::create_dir_all(dir).map_err(|source| SynthError::Folder {
        path: dir.display().to_string(),
        source,
    })?;
    let mut summary = ViewsSummary::default();
    for (k, eye) in poses(scene, rig).iter().enumerate() {
        let name = frame_name(k);
        let files = view_files(scene, eye, k, &name)?;
        write_scene(dir, &files)?;
        write_atomic(
            &Target::Path(dir.join(format!("{name}.pose.txt"))),
            pose_text(eye).as_bytes(),
        )?;
        let (a, o) = files.truth.region_counts();
        summary.views += 1;
        summary.artifacts += a;
        summary.openings += o;
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cameras_look_at_the_target_and_are_rigid() {
        let f = look_at([0.2, -0.1, 0.0], [0.0, 0.0, 2.0]);
        let z = f.dir_to_world([0.0, 0.0, 1.0]);
        let to = normalize(sub([0.0, 0.0, 2.0], f.origin));
        assert!((dot(z, to) - 1.0).abs() < 1e-12);
        for i in 0..3 {
            for j in 0..3 {
                let c = |m: usize| [f.rot[0][m], f.rot[1][m], f.rot[2][m]];
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((dot(c(i), c(j)) - want).abs() < 1e-12);
            }
        }
        // the image's x axis stays horizontal
        assert!(f.dir_to_world([1.0, 0.0, 0.0])[1].abs() < 1e-12);
    }

    #[test]
    fn the_pose_file_reads_back_as_the_pose() {
        let eye = look_at([0.15, 0.05, 0.0], [0.0, 0.0, 2.5]);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("frame-000000.pose.txt");
        std::fs::write(&p, pose_text(&eye)).unwrap();
        let pose = crate::io::poses::read_matrix_file(&p).unwrap();
        let q = [0.3, -0.2, 1.7];
        let a = pose.apply(q);
        let b = eye.to_world(q);
        assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-12), "{a:?} {b:?}");
    }

    #[test]
    fn the_camera_frame_scene_sees_what_the_posed_rig_sees() {
        let scene = crate::synth::scene::random_scene(5, 48, 36);
        let eye = look_at([0.1, 0.05, 0.0], [0.0, 0.0, median_depth(&scene)]);
        let moved = in_camera_frame(&scene, &eye);
        let k = crate::view::Intrinsics::from_hfov(48, 36, scene.sensor.hfov);
        let mut hits = 0;
        for (u, v) in [(5.0, 7.0), (24.0, 18.0), (40.0, 30.0), (12.0, 33.0)] {
            let d = normalize([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0]);
            let a = sensor::trace(&scene, eye.origin, eye.dir_to_world(d)).0;
            let b = sensor::trace(&moved, [0.0; 3], d).0;
            assert_eq!(a.map(|x| x.0), b.map(|x| x.0));
            if let (Some(a), Some(b)) = (a, b) {
                assert!((a.1.t - b.1.t).abs() < 1e-9);
                hits += 1;
            }
        }
        assert!(hits > 0);
    }

    #[test]
    fn the_first_view_of_one_is_the_plain_scene() {
        let scene = crate::synth::scene::random_scene(7, 40, 30);
        let rig = Rig {
            views: 1,
            spread: 0.3,
        };
        let eye = poses(&scene, &rig)[0];
        let a = view_files(&scene, &eye, 0, "s").unwrap();
        let b = crate::synth::scene_files(&scene, "s").unwrap();
        assert_eq!(a.exr, b.exr);
        assert_eq!(a.labels, b.labels);
        assert_eq!(a.label_image, b.label_image);
    }
}
