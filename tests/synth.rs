//! The virtual range scanner's labels on small hand-checked scenes, and the
//! generator's determinism and class mix.

use lacuna::synth::labels::{Region, decode_pgm};
use lacuna::synth::raycast::{Cutout, Frame, Shape};
use lacuna::synth::scene::{
    Dropouts, Object, ObjectSet, ProjectorSide, Scene, Sensor, Variant, mesh_object, random_scene,
    random_scene_with, wall,
};
use lacuna::synth::{scene_files, scene_name};

fn holes(regions: &[Region]) -> Vec<&Region> {
    regions.iter().filter(|r| !r.border).collect()
}

#[test]
fn plate_with_one_round_opening_and_nothing_behind_has_exactly_one_opening() {
    let plate = Object::new(
        "plate",
        Shape::Plate {
            half: [0.5, 0.4],
            cutouts: vec![Cutout::Circle {
                c: [0.1, 0.05],
                r: 0.12,
            }],
        },
        Frame::new([0.0, 0.0, 2.0], 0.3, -0.2, 0.0),
    );
    let scene = Scene {
        seed: 0,
        sensor: Sensor {
            projector: Some([0.08, 0.0, 0.0]),
            ..Sensor::default()
        },
        objects: vec![plate],
    };
    let files = scene_files(&scene, "plate").unwrap();
    let h = holes(&files.truth.labels.regions);
    assert_eq!(h.len(), 1, "{h:#?}");
    assert_eq!(h[0].label, "opening");
    assert_eq!(h[0].cause, "plate_opening");
    assert_eq!(h[0].shape.as_deref(), Some("circle"));
    assert_eq!(h[0].behind.as_deref(), Some("nothing"));
    // r = 0.12 m at 2 m, fx = 32 / tan 30: radius ~ 1.7 px... about 5 px wide
    assert!(h[0].pixels >= 10 && h[0].pixels <= 60, "{}", h[0].pixels);
    // the background around the plate is out of range and touches the border
    assert!(files.truth.labels.regions.iter().any(|r| r.border));
    // the label image holds the region ids
    let (w, hgt, ids) = decode_pgm(&files.label_image).unwrap();
    assert_eq!((w, hgt), (64, 48));
    assert_eq!(ids.iter().filter(|&&i| i == h[0].id).count(), h[0].pixels);
}

#[test]
fn box_before_a_wall_casts_one_shadow_away_from_the_projector() {
    for side in [1.0, -1.0] {
        let boxed = Object::new(
            "box",
            Shape::Cuboid {
                half: [0.3, 0.3, 0.1],
            },
            Frame::new([0.0, 0.0, 2.0], 0.0, 0.0, 0.0),
        );
        let scene = Scene {
            seed: 0,
            sensor: Sensor {
                projector: Some([0.1 * side, 0.0, 0.0]),
                ..Sensor::default()
            },
            objects: vec![wall(4.0, 0.0), boxed],
        };
        let files = scene_files(&scene, "box").unwrap();
        let labels = &files.truth.labels;
        let h = holes(&labels.regions);
        assert_eq!(h.len(), 1, "{h:#?}");
        assert_eq!(h[0].label, "artifact");
        assert_eq!(h[0].cause, "shadow");
        assert_eq!(h[0].object, "wall");
        // the box's front face spans u = cx +- fx * 0.3 / 1.9
        let k = labels.intrinsics;
        let (left, right) = (k.cx - k.fx * 0.3 / 1.9, k.cx + k.fx * 0.3 / 1.9);
        if side > 0.0 {
            assert!(h[0].centroid[0] < left, "{:?} {left}", h[0].centroid);
        } else {
            assert!(h[0].centroid[0] > right, "{:?} {right}", h[0].centroid);
        }
    }
}

#[test]
fn suzannes_eye_sockets_are_mesh_openings() {
    let s = mesh_object("suzanne", 1.0, Frame::new([0.0, 0.0, 1.6], 0.0, 0.0, 0.0)).unwrap();
    let scene = Scene {
        seed: 0,
        sensor: Sensor {
            width: 96,
            height: 72,
            ..Sensor::default()
        },
        objects: vec![s],
    };
    let files = scene_files(&scene, "suzanne").unwrap();
    let eyes: Vec<&Region> = holes(&files.truth.labels.regions)
        .into_iter()
        .filter(|r| r.cause == "mesh_opening" && r.pixels >= 5)
        .collect();
    assert_eq!(eyes.len(), 2, "{:#?}", files.truth.labels.regions);
    // side by side, in the upper half of the head
    assert!((eyes[0].centroid[1] - eyes[1].centroid[1]).abs() < 6.0);
    assert!((eyes[0].centroid[0] - eyes[1].centroid[0]).abs() > 8.0);
}

#[test]
fn scenes_are_deterministic_and_mix_classes_with_overlapping_sizes() {
    let a = scene_files(&random_scene(3, 64, 48), &scene_name(3)).unwrap();
    let b = scene_files(&random_scene(3, 64, 48), &scene_name(3)).unwrap();
    assert_eq!(a, b);
    let mut art = Vec::new();
    let mut open = Vec::new();
    for seed in 0..12 {
        let f = scene_files(&random_scene(seed, 96, 72), &scene_name(seed)).unwrap();
        for r in holes(&f.truth.labels.regions) {
            if r.pixels >= 10 {
                if r.label == "artifact" {
                    art.push(r.pixels);
                } else {
                    open.push(r.pixels);
                }
            }
        }
    }
    assert!(!art.is_empty() && !open.is_empty(), "{art:?} {open:?}");
    let max = |v: &[usize]| v.iter().copied().max().unwrap_or(0);
    let min = |v: &[usize]| v.iter().copied().min().unwrap_or(0);
    // small openings and large artifacts both exist: size alone cannot separate
    assert!(
        min(&open) < max(&art) && min(&art) < max(&open),
        "{art:?} {open:?}"
    );
}

#[test]
fn exr_and_ply_read_back_with_the_scene_geometry() {
    let f = scene_files(&random_scene(5, 64, 48), "s").unwrap();
    let exr =
        lacuna::io::read_views_from_bytes("s.exr", f.exr.clone(), &Default::default()).unwrap();
    let ply =
        lacuna::io::read_views_from_bytes("s.ply", f.ply.clone(), &Default::default()).unwrap();
    assert_eq!(exr.len(), 1);
    assert_eq!(ply.len(), 1);
    // every valid pixel is a point; the jittered rays give about as many
    let n = exr[0].points.len() as f64;
    assert!(n > 100.0);
    assert!((ply[0].points.len() as f64 - n).abs() < 0.1 * n);
}

/// FNV-1a of the four files of a scene.
fn fingerprint(f: &lacuna::synth::SceneFiles) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for b in [&f.exr, &f.ply, &f.labels, &f.label_image] {
        for &x in b.iter() {
            h = (h ^ u64::from(x)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

#[test]
fn default_variant_reproduces_the_benchmark_scenes_and_variants_change_them() {
    let (w, h) = (64, 48);
    let base = scene_files(&random_scene(3, w, h), "s").unwrap();
    let same = scene_files(&random_scene_with(3, w, h, &Variant::default()), "s").unwrap();
    assert_eq!(base, same);
    // pinned: the files of the default generator (the benchmark scenes of
    // docs/BENCHMARK.md; its held-out EXR rows reproduce with this generator)
    assert_eq!(
        fingerprint(&base),
        PINNED_SCENE_3,
        "{:#x}",
        fingerprint(&base)
    );

    let default = random_scene(3, w, h);
    let with = |v: Variant| random_scene_with(3, w, h, &v);
    // noise and projector settings change the sensor, not the objects
    let noisy = with(Variant {
        noise_scale: 2.0,
        ..Variant::default()
    });
    assert_eq!(noisy.sensor.noise, 2.0 * default.sensor.noise);
    assert_eq!(noisy.objects.len(), default.objects.len());
    assert_ne!(scene_files(&noisy, "s").unwrap().exr, base.exr);
    let above = with(Variant {
        projector: ProjectorSide::Above,
        baseline_scale: 2.0,
        ..Variant::default()
    });
    let (p0, p1) = (
        default.sensor.projector.unwrap(),
        above.sensor.projector.unwrap(),
    );
    assert_eq!(p1[0], 0.0);
    assert!(p1[1] < 0.0 && (p1[1].abs() - 2.0 * p0[0].abs()).abs() < 1e-12);
    // the second dropout generator makes lobed patches
    let mut lobed = 0;
    for seed in 0..8 {
        let s = random_scene_with(
            seed,
            w,
            h,
            &Variant {
                dropouts: Dropouts::Lobes,
                ..Variant::default()
            },
        );
        for o in &s.objects {
            for p in &o.patches {
                assert!(p.harmonics.is_empty() && p.lobes.len() >= 3);
                assert!(p.contains(p.center));
                lobed += 1;
            }
        }
    }
    assert!(lobed > 0);
    // object sets
    let names = |v: ObjectSet| -> Vec<String> {
        (0..6)
            .flat_map(|seed| {
                let o = random_scene_with(
                    seed,
                    w,
                    h,
                    &Variant {
                        objects: v,
                        ..Variant::default()
                    },
                )
                .objects;
                o.into_iter().map(|o| o.name)
            })
            .filter(|n| n != "wall" && n != "floor")
            .collect()
    };
    let meshes = lacuna::synth::scene::mesh_names();
    assert!(
        names(ObjectSet::Meshes)
            .iter()
            .all(|n| meshes.contains(&n.as_str()))
    );
    assert!(
        names(ObjectSet::Basic)
            .iter()
            .all(|n| !meshes.contains(&n.as_str()))
    );
}

// Session 5: the measured EXR's header gained the `emitter` attribute (the
// projector); its samples, the PLY and the labels are those of 0xe717_8e28_fbe9_8f47.
const PINNED_SCENE_3: u64 = 0xd007_ea0e_90d1_7086;

#[test]
fn furniture_scenes_have_slat_openings_thin_legs_people_shadows_and_glossy_dropouts() {
    use lacuna::synth::furniture::OBJECT_NAMES;
    use lacuna::synth::scene::{PatchKind, SceneFamily};
    let furniture = Variant {
        scenes: SceneFamily::Furniture,
        ..Variant::default()
    };
    let (w, h) = (128, 96);
    let meshes = lacuna::synth::scene::mesh_names();
    let (mut slat_openings, mut glossy, mut person_shadows, mut thin) = (0, 0, 0, 0);
    for seed in 0..12 {
        let s = random_scene_with(seed, w, h, &furniture);
        // deterministic, and not a benchmark scene
        let again = random_scene_with(seed, w, h, &furniture);
        assert_eq!(
            scene_files(&s, "f").unwrap(),
            scene_files(&again, "f").unwrap()
        );
        assert!(s.objects.iter().all(|o| {
            OBJECT_NAMES.contains(&o.name.as_str()) || meshes.contains(&o.name.as_str())
        }));
        for o in &s.objects {
            if let Shape::Cylinder { radius, .. } = o.placed.shape
                && radius < 0.04
            {
                thin += 1;
            }
            if o.patches.iter().any(|p| p.kind == PatchKind::Glossy) {
                assert!(o.name == "monitor" || o.name.starts_with("chair"));
            }
        }
        let f = scene_files(&s, "f").unwrap();
        let person = s.objects.iter().any(|o| o.name == "person");
        for r in holes(&f.truth.labels.regions) {
            if r.label == "opening" && r.object == "chair_back" {
                assert_eq!(r.cause, "plate_opening");
                slat_openings += 1;
            }
            if r.cause == "glossy" {
                assert_eq!(r.label, "artifact");
                glossy += 1;
            }
            if person && r.cause == "shadow" && r.pixels >= 20 {
                person_shadows += 1;
            }
        }
    }
    assert!(slat_openings >= 3, "{slat_openings}");
    assert!(glossy >= 1, "{glossy}");
    assert!(person_shadows >= 1, "{person_shadows}");
    assert!(thin >= 24, "{thin}");
    // the mixed family takes each kind of scene
    let mixed = Variant {
        scenes: SceneFamily::Mixed,
        ..Variant::default()
    };
    let kinds: Vec<bool> = (0..8)
        .map(|seed| {
            random_scene_with(seed, w, h, &mixed)
                .objects
                .iter()
                .any(|o| o.name == "chair_seat")
        })
        .collect();
    assert!(kinds.contains(&true) && kinds.contains(&false), "{kinds:?}");
    // the benchmark family is unchanged (pinned in the test above)
    assert_eq!(
        scene_files(&random_scene_with(3, 64, 48, &Variant::default()), "s").unwrap(),
        scene_files(&random_scene(3, 64, 48), "s").unwrap()
    );
}

#[test]
fn thick_plates_give_openings_inner_walls_and_change_nothing_else() {
    let (w, h) = (128, 96);
    let thick = Variant {
        thickness: 0.04,
        ..Variant::default()
    };
    // zero thickness is the benchmark generator (pinned above)
    let zero = Variant {
        thickness: 0.0,
        ..Variant::default()
    };
    assert_eq!(
        scene_files(&random_scene_with(3, 64, 48, &zero), "s").unwrap(),
        scene_files(&random_scene(3, 64, 48), "s").unwrap()
    );
    let (mut slabs, mut wall_pixels, mut thin_wall_pixels) = (0, 0, 0);
    // pixels that cross a cutout and then measure the plate itself: its inner wall
    let walls = |s: &Scene| {
        let r = lacuna::synth::sensor::render(s);
        r.pixels
            .iter()
            .filter(|p| {
                matches!((p.portal, p.hit), (Some((a, _)), Some((b, _))) if a == b)
                    && p.point.is_some()
            })
            .count()
    };
    for seed in 0..16 {
        let base = random_scene(seed, w, h);
        let s = random_scene_with(seed, w, h, &thick);
        assert_eq!(s.sensor, base.sensor);
        assert_eq!(s.objects.len(), base.objects.len());
        for (a, b) in s.objects.iter().zip(&base.objects) {
            assert_eq!((&a.name, &a.patches), (&b.name, &b.patches));
            match (&a.placed.shape, &b.placed.shape) {
                (
                    Shape::Slab { half, cutouts, z },
                    Shape::Plate {
                        half: h0,
                        cutouts: c0,
                    },
                ) => {
                    slabs += 1;
                    assert_eq!((half, cutouts), (h0, c0));
                    assert!(!cutouts.is_empty());
                    let t = z[1] - z[0];
                    assert!((0.01 - 1e-12..=0.04).contains(&t), "{z:?}");
                    // the face the camera sees stays where the plate was
                    let camera = a.placed.frame.to_local([0.0; 3])[2];
                    assert_eq!(if camera >= 0.0 { z[1] } else { z[0] }, 0.0, "{z:?}");
                }
                (Shape::Plate { cutouts, .. }, Shape::Plate { .. }) => {
                    assert!(cutouts.is_empty())
                }
                (x, y) => assert_eq!(format!("{x:?}"), format!("{y:?}")),
            }
        }
        wall_pixels += walls(&s);
        thin_wall_pixels += walls(&base);
        // an opening's own inner wall is not what lies behind it
        let f = scene_files(&s, "t").unwrap();
        let r = lacuna::synth::sensor::render(&s);
        for reg in holes(&f.truth.labels.regions) {
            if reg.label != "opening" {
                continue;
            }
            let seen_through = (0..r.pixels.len())
                .filter(|&i| f.truth.image[i] == reg.id)
                .filter(|&i| {
                    let p = &r.pixels[i];
                    p.point.is_some() && p.hit.map(|h| h.0) != p.portal.map(|q| q.0)
                })
                .count();
            if seen_through == 0 {
                assert_eq!(reg.behind.as_deref(), Some("nothing"), "{reg:?}");
            }
        }
    }
    assert!(slabs >= 8, "{slabs}");
    assert_eq!(thin_wall_pixels, 0);
    assert!(wall_pixels >= 20, "{wall_pixels}");
}

#[test]
fn the_true_depth_is_the_surface_behind_every_artifact() {
    let scene = random_scene(11, 96, 72);
    let render = lacuna::synth::sensor::render(&scene);
    let truth = lacuna::synth::sensor::true_depth(&render, scene.sensor.max_range);
    let files = scene_files(&scene, "t").unwrap();
    let mut behind = 0;
    for (i, (&z, &t)) in render.depth.iter().zip(&truth).enumerate() {
        if z > 0.0 {
            // measured: the truth is the same surface, within the sensor's noise
            assert!((z - t).abs() < 0.05 * t, "pixel {i}: {z} vs {t}");
        } else if files.truth.image[i] != 0 && t > 0.0 {
            behind += 1;
        }
    }
    assert!(behind > 0, "no artifact pixel has a surface behind it");
}
