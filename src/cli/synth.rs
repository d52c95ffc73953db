//! `lacuna synth`: labeled scenes from the virtual range scanner.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;
use lacuna::synth::SynthParams;
use lacuna::synth::scene::{Dropouts, ObjectSet, ProjectorSide, SceneFamily};

use super::{dflt, stage_args};

fn defaults() -> SynthParams {
    SynthParams::default()
}

/// The arguments of `lacuna synth`.
#[derive(Args, Debug, Clone)]
pub struct SynthArgs {
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The generator's parameters.
    #[command(flatten)]
    pub params: SynthParamArgs,
}

stage_args! {
    /// The generator's parameters: [`SynthParams`].
    pub struct SynthParamArgs => SynthParams {
        #[arg(long, help = dflt("First seed; scene i has seed SEED + i", defaults().seed))]
        seed: Option<u64> => |p, v| p.seed = v,

        #[arg(long, help = dflt("Number of scenes", defaults().count))]
        count: Option<u64> => |p, v| p.count = v,

        #[arg(long, help = dflt("Image width, pixels", defaults().width))]
        width: Option<u32> => |p, v| p.width = v,

        #[arg(long, help = dflt("Image height, pixels", defaults().height))]
        height: Option<u32> => |p, v| p.height = v,

        #[arg(long, help = dflt("Scales the depth noise and its quantization (variants of the benchmark's sensor; 1: 0.5-2 mm z^2 noise, 0-1.5 mm z^2 steps)", defaults().variant.noise_scale))]
        noise_scale: Option<f64> => |p, v| p.variant.noise_scale = v,

        #[arg(long, help = dflt("Scales the projector baseline (1: 4-15 cm)", defaults().variant.baseline_scale))]
        baseline_scale: Option<f64> => |p, v| p.variant.baseline_scale = v,

        #[arg(long, value_name = "METRES",
              help = dflt("Largest thickness of the plates with designed openings (plates, cabinets, chair backs): each gets 25-100 % of it, so its openings have inner walls; 0: zero-thickness plates (the benchmark's scenes)", defaults().variant.thickness))]
        thickness: Option<f64> => |p, v| p.variant.thickness = v,

        #[arg(long, value_parser = ["random", "left", "right", "above", "below"],
              help = dflt("Projector side: random (along x, either side), left, right, above, below", "random"))]
        projector: Option<String> => |p, v| p.variant.projector = match v.as_str() {
            "left" => ProjectorSide::Left,
            "right" => ProjectorSide::Right,
            "above" => ProjectorSide::Above,
            "below" => ProjectorSide::Below,
            _ => ProjectorSide::Random,
        },

        #[arg(long, value_parser = ["harmonic", "lobes", "mixed"],
              help = dflt("Dropout patch outlines: harmonic (a radius modulated by random harmonics), lobes (a union of overlapping balls), mixed (either)", "harmonic"))]
        dropouts: Option<String> => |p, v| p.variant.dropouts = match v.as_str() {
            "lobes" => Dropouts::Lobes,
            "mixed" => Dropouts::Mixed,
            _ => Dropouts::Harmonic,
        },

        #[arg(long, value_parser = ["benchmark", "furniture", "mixed", "planes"],
              help = dflt("Scene family: benchmark (plates and shells with designed openings, solids, meshes), furniture (rooms of tables, slatted chairs, thin legs, cables, people, glossy black monitors), mixed (either, half and half by seed), planes (the sampling benchmark: a tilted wall with openings and dark patches, no shadows)", "benchmark"))]
        scenes: Option<String> => |p, v| p.variant.scenes = match v.as_str() {
            "furniture" => SceneFamily::Furniture,
            "mixed" => SceneFamily::Mixed,
            "planes" => SceneFamily::Planes,
            _ => SceneFamily::Benchmark,
        },

        #[arg(long, value_parser = ["all", "basic", "meshes"],
              help = dflt("Objects: all (analytic shapes and meshes), basic (analytic only), meshes (meshes only)", "all"))]
        objects: Option<String> => |p, v| p.variant.objects = match v.as_str() {
            "basic" => ObjectSet::Basic,
            "meshes" => ObjectSet::Meshes,
            _ => ObjectSet::All,
        },

        #[arg(long, value_name = "K",
              help = dflt("Render each scene from K poses (the folder scene-SSSSS/ of 7-Scenes-style frames frame-XXXXXX.exr with frame-XXXXXX.pose.txt beside them and each view's truth), for the cross-view evidence of detect --poses", "one view"))]
        views: Option<usize> => |p, v| p.views.get_or_insert_with(Default::default).views = v,

        #[arg(long, value_name = "METRES", requires = "views",
              help = dflt("With --views: width of the ellipse the cameras stand on, looking at the scene's median depth", lacuna::synth::views::Rig::default().spread))]
        view_spread: Option<f64> => |p, v| p.views.get_or_insert_with(Default::default).spread = v,

        #[arg(long, value_name = "PATTERN",
              help = dflt("Where the scattered PLY's samples fall: jittered, poisson, blue_noise, lines5-ANGLE, lines10-ANGLE (scan lines 1:5 or 1:10, ANGLE degrees), strips (two overlapping strips, 1:4 density), range (density falling with range, spacing x3)", "one jittered ray per pixel"))]
        sampling: Option<String> => |p, v| p.sampling = Some(
            lacuna::synth::sampling::Pattern::parse(&v).map_err(anyhow::Error::msg)?),
    }
}

/// Runs `lacuna synth`.
pub fn synth(a: &SynthArgs) -> Result<ExitCode> {
    let mut p = SynthParams::default();
    a.params.apply(&mut p)?;
    let mut log = |line: &str| eprintln!("{line}");
    let s = lacuna::synth::synth(&a.out, &p, &mut log)?;
    eprintln!(
        "{} scenes: {} artifact and {} opening regions (not counting borders)",
        s.scenes, s.artifacts, s.openings
    );
    Ok(ExitCode::SUCCESS)
}
