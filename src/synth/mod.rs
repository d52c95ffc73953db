//! Generated range views with known truth, for tests, benchmarks and examples.
//!
//! * [`fixtures`]: analytic test fixtures (planar grids with gaps, two planes).
//! * The virtual range scanner behind `lacuna synth`: [`scene`] (objects, sensor,
//!   the seeded scene generator), [`furniture`] (the second scene family: rooms of
//!   furniture, cables, people, glossy monitors), [`raycast`] (shapes and rays), [`sensor`] (what
//!   each pixel measures and why it may not), [`labels`] (the truth: hole regions,
//!   label image), [`obj`] (the OBJ reader for the shipped meshes).
//!
//! [`scene_files`] renders one scene into its five files (EXR depth map, the true
//! depth EXR, scattered PLY, labels JSON, label image), [`synth`] writes a seed
//! range into a folder.
//! The file formats are described in `docs/BENCHMARK.md`.

pub mod fixtures;
pub mod furniture;
pub mod labels;
pub mod obj;
pub mod raycast;
pub mod sampling;
pub mod scene;
pub mod sensor;
pub mod views;

use std::io::Cursor;
use std::path::Path;

use thiserror::Error;

use crate::io::atomic::{Target, WriteError, write_atomic};

/// Why `synth` failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SynthError {
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The EXR encoder failed.
    #[error("{name}: cannot encode the EXR depth map: {message}")]
    Exr {
        /// Scene name.
        name: String,
        /// The encoder's message.
        message: String,
    },
    /// The output folder could not be created.
    #[error("{path}: cannot create the folder: {source}")]
    Folder {
        /// The folder.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Bad parameters.
    #[error("{0}")]
    Params(String),
}

/// Parameters of [`synth`].
#[derive(Debug, Clone, PartialEq)]
pub struct SynthParams {
    /// First seed.
    pub seed: u64,
    /// Number of scenes (seeds `seed .. seed + count`).
    pub count: u64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Generator settings (default: the benchmark's scenes).
    pub variant: scene::Variant,
    /// Where the scattered PLY's samples fall (default `None`: one jittered ray
    /// per pixel, as in the depth map's scenes); see [`sampling::Pattern`].
    pub sampling: Option<sampling::Pattern>,
    /// Several views of each scene (`--views K`, default `None`: one view): the
    /// scene of seed `s` goes to the folder `scene-SSSSS/` as the frames of
    /// [`views::write_views`], with their poses.
    pub views: Option<views::Rig>,
}

impl Default for SynthParams {
    fn default() -> Self {
        SynthParams {
            seed: 0,
            count: 10,
            width: 256,
            height: 192,
            variant: scene::Variant::default(),
            sampling: None,
            views: None,
        }
    }
}

/// The encoded files of one scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFiles {
    /// Scene name (file stem).
    pub name: String,
    /// `NAME.exr`: planar depth, channel `Z`, 0 = no data.
    pub exr: Vec<u8>,
    /// `true_depth/NAME.exr` (a subfolder, so that `DIR/*.exr` and folder inputs
    /// see only the measured depth maps): the true planar depth without acquisition artifacts
    /// ([`sensor::true_depth`]: the surface behind every shadow and dropout, no
    /// noise), channel `Z`, 0 where nothing is in range: the fill benchmark's
    /// ground truth.
    pub true_exr: Vec<u8>,
    /// `NAME.ply`: the jittered scattered points, binary little endian float x y z.
    pub ply: Vec<u8>,
    /// `NAME.labels.json`: the [`labels::Labels`].
    pub labels: Vec<u8>,
    /// `NAME.labels.pgm`: the label image.
    pub label_image: Vec<u8>,
    /// The truth, decoded.
    pub truth: labels::Truth,
}

/// The file stem of the scene of `seed`.
pub fn scene_name(seed: u64) -> String {
    format!("scene-{seed:05}")
}

/// Encodes planar depths as a one-channel (`Z`, f32) EXR.
pub fn encode_exr(width: u32, height: u32, depth: &[f32]) -> Result<Vec<u8>, String> {
    encode_exr_with_emitter(width, height, depth, None)
}

/// [`encode_exr`], with the projector's position (camera coordinates, metres)
/// in the layer's `emitter` attribute (`v3f`) when there is one, so that readers
/// know the shadow geometry ([`crate::io::depth::DepthSource::emitter`]).
pub fn encode_exr_with_emitter(
    width: u32,
    height: u32,
    depth: &[f32],
    emitter: Option<[f64; 3]>,
) -> Result<Vec<u8>, String> {
    use ::exr::meta::attribute::AttributeValue;
    use ::exr::prelude::*;
    let ch = AnyChannel::new("Z", FlatSamples::F32(depth.to_vec()));
    let mut attributes = LayerAttributes::default();
    if let Some([x, y, z]) = emitter {
        attributes.other.insert(
            Text::from(crate::io::depth::EMITTER_ATTRIBUTE),
            AttributeValue::FloatVec3((x as f32, y as f32, z as f32)),
        );
    }
    let image = Image::from_layer(Layer::new(
        (width as usize, height as usize),
        attributes,
        Encoding::default(),
        AnyChannels::sort(SmallVec::from_vec(vec![ch])),
    ));
    let mut out = Cursor::new(Vec::new());
    image
        .write()
        .non_parallel()
        .to_buffered(&mut out)
        .map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}

/// Encodes points as a binary little-endian PLY with float x y z.
pub fn encode_points_ply(points: &[[f32; 3]], comment: &str) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\ncomment {comment}\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nend_header\n",
        points.len()
    )
    .into_bytes();
    for p in points {
        for c in p {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    out
}

/// Renders `scene` and encodes its files under the stem `name`.
pub fn scene_files(scene: &scene::Scene, name: &str) -> Result<SceneFiles, SynthError> {
    let render = sensor::render(scene);
    let truth = labels::label(scene, &render, name);
    encode_scene(scene, &render, truth, name)
}

/// Encodes the files of a rendered view of `scene` and its truth under the stem
/// `name`.
pub fn encode_scene(
    scene: &scene::Scene,
    render: &sensor::Render,
    truth: labels::Truth,
    name: &str,
) -> Result<SceneFiles, SynthError> {
    if truth.labels.regions.len() > u16::MAX as usize {
        return Err(SynthError::Params(format!(
            "{name}: {} regions do not fit the 16-bit label image",
            truth.labels.regions.len()
        )));
    }
    let exr = encode_exr_with_emitter(
        render.width,
        render.height,
        &render.depth,
        scene.sensor.projector,
    )
    .map_err(|message| SynthError::Exr {
        name: name.to_string(),
        message,
    })?;
    let true_exr = encode_exr(
        render.width,
        render.height,
        &sensor::true_depth(render, scene.sensor.max_range),
    )
    .map_err(|message| SynthError::Exr {
        name: name.to_string(),
        message,
    })?;
    let ply = encode_points_ply(
        &render.points,
        &format!("lacuna synth {name}, camera at the origin, OpenCV frame"),
    );
    let mut labels = serde_json::to_vec_pretty(&truth.labels).unwrap_or_default();
    labels.push(b'\n');
    let label_image = labels::encode_pgm(render.width, render.height, &truth.image);
    Ok(SceneFiles {
        name: name.to_string(),
        exr,
        true_exr,
        ply,
        labels,
        label_image,
        truth,
    })
}

/// The subfolder of a `synth` folder holding the true depth maps.
pub const TRUE_DEPTH_DIR: &str = "true_depth";

/// Writes the five files of a scene into `dir` (atomically, one by one), the
/// true depth into `dir/true_depth/`.
pub fn write_scene(dir: &Path, files: &SceneFiles) -> Result<(), SynthError> {
    let n = &files.name;
    for (suffix, bytes) in [
        ("exr", &files.exr),
        ("ply", &files.ply),
        ("labels.pgm", &files.label_image),
        ("labels.json", &files.labels),
    ] {
        write_atomic(&Target::Path(dir.join(format!("{n}.{suffix}"))), bytes)?;
    }
    let truth = dir.join(TRUE_DEPTH_DIR);
    std::fs::create_dir_all(&truth).map_err(|source| SynthError::Folder {
        path: truth.display().to_string(),
        source,
    })?;
    write_atomic(
        &Target::Path(truth.join(format!("{n}.exr"))),
        &files.true_exr,
    )?;
    Ok(())
}

/// What [`synth`] wrote.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SynthSummary {
    /// Scenes written.
    pub scenes: usize,
    /// Non-border artifact regions.
    pub artifacts: usize,
    /// Non-border opening regions.
    pub openings: usize,
}

/// Generates the scenes of seeds `seed .. seed + count` into `dir` (created if
/// missing); `log` gets one line per scene.
pub fn synth(
    dir: &Path,
    p: &SynthParams,
    log: &mut dyn FnMut(&str),
) -> Result<SynthSummary, SynthError> {
    if p.width < 8 || p.height < 8 || p.width > 8192 || p.height > 8192 {
        return Err(SynthError::Params(format!(
            "image size {}x{} is outside 8..8192",
            p.width, p.height
        )));
    }
    let v = &p.variant;
    let ok = |x: f64| x.is_finite() && x >= 0.0;
    if !ok(v.noise_scale) || !ok(v.baseline_scale) {
        return Err(SynthError::Params(format!(
            "noise scale {} and baseline scale {} must be finite and >= 0",
            v.noise_scale, v.baseline_scale
        )));
    }
    if !ok(v.thickness) || v.thickness > 1.0 {
        return Err(SynthError::Params(format!(
            "plate thickness {} must be finite and within 0..1 m",
            v.thickness
        )));
    }
    std::fs::create_dir_all(dir).map_err(|source| SynthError::Folder {
        path: dir.display().to_string(),
        source,
    })?;
    let mut summary = SynthSummary::default();
    if let Some(rig) = &p.views {
        if p.sampling.is_some() {
            return Err(SynthError::Params(
                "--sampling does not combine with --views".into(),
            ));
        }
        rig.check()?;
    }
    for seed in p.seed..p.seed.saturating_add(p.count) {
        let s = scene::random_scene_with(seed, p.width, p.height, &p.variant);
        let name = scene_name(seed);
        if let Some(rig) = &p.views {
            let v = views::write_views(&dir.join(&name), &s, rig)?;
            summary.scenes += 1;
            summary.artifacts += v.artifacts;
            summary.openings += v.openings;
            log(&format!(
                "{name}/: {} views, {} objects, {} artifact and {} opening regions over the views",
                v.views,
                s.objects.len(),
                v.artifacts,
                v.openings
            ));
            continue;
        }
        let mut files = scene_files(&s, &name)?;
        if let Some(pattern) = &p.sampling {
            files.ply = encode_points_ply(
                &sampling::render_points(&s, pattern, seed),
                &format!(
                    "lacuna synth {name}, {} sampling, camera at the origin, OpenCV frame",
                    pattern.name()
                ),
            );
        }
        write_scene(dir, &files)?;
        let (a, o) = files.truth.region_counts();
        summary.scenes += 1;
        summary.artifacts += a;
        summary.openings += o;
        log(&format!(
            "{name}: {} objects, {a} artifact and {o} opening regions",
            s.objects.len()
        ));
    }
    Ok(summary)
}
