//! The second scene family of the virtual scanner (`lacuna synth --scenes
//! furniture`): rooms dominated by furniture rather than plates with windows.
//!
//! A room (floor, back wall, sometimes a side wall) seen by a camera pitched down
//! by 0-25 degrees, with what real room-scale RGB-D frames are full of:
//! * tables on four thin legs and chairs whose backs are slatted (the gaps
//!   between the slats are designed cutouts: **openings**, with the wall or the
//!   floor seen through them), on legs 1-4 cm thick;
//! * cables 3-8 mm thick, hanging, lying across or slanted;
//! * people standing in the room (legs, torso, head), whose **shadows** fall on
//!   the wall beside them;
//! * glossy black monitors on the tables (and sometimes a glossy black chair):
//!   material that returns only near normal incidence
//!   ([`super::scene::PatchKind::Glossy`]);
//! * a cabinet or pegboard with designed openings near the wall, mugs and
//!   teapots on the tables (mesh openings), and the benchmark's dark, specular
//!   and dim patches on visible surfaces.
//!
//! The sensor is drawn as in the benchmark (`scene::random_sensor`:
//! projector baseline, range, noise), so `--noise-scale`, `--baseline-scale`,
//! `--projector` and `--dropouts` apply here too; `--objects` does not.

use std::f64::consts::PI;

use super::fixtures::Rng;
use super::raycast::{Cutout, Frame, Shape};
use super::scene::{
    Object, Patch, PatchKind, Scene, Variant, mesh_object, pick, random_cutouts, random_sensor,
    range, wall, with_patches,
};

/// An object named `name` of `shape` placed at `local` inside `room`.
fn placed(name: &str, shape: Shape, room: &Frame, local: Frame) -> Object {
    Object::new(name, shape, room.then(&local))
}

/// Makes the whole object one material (a patch larger than any object).
fn whole(o: &mut Object, kind: PatchKind) {
    o.patches.push(Patch {
        kind,
        center: o.placed.frame.origin,
        radius: 100.0,
        harmonics: Vec::new(),
        lobes: Vec::new(),
    });
}

/// Four vertical legs of `radius` under a top of half extents `hx`, `hz`
/// (inset by `inset`), standing on the floor at `floor_y`, `height` tall, in the
/// piece's frame `piece` (a yaw about the vertical at the piece's centre).
fn legs(
    out: &mut Vec<Object>,
    room: &Frame,
    piece: &Frame,
    (hx, hz, inset): (f64, f64, f64),
    radius: f64,
    (floor_y, height): (f64, f64),
    name: &str,
) {
    let hh = height / 2.0;
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        let at = piece.to_world([sx * (hx - inset), 0.0, sz * (hz - inset)]);
        let local = Frame::new([at[0], floor_y - hh, at[2]], 0.0, 0.0, 0.0);
        out.push(placed(
            name,
            Shape::Cylinder {
                radius,
                half_height: hh,
            },
            room,
            local,
        ));
    }
}

fn table(rng: &mut Rng, room: &Frame, floor_y: f64, out: &mut Vec<Object>) {
    let centre = [range(rng, -0.8, 0.8), 0.0, range(rng, 1.7, 3.0)];
    let yaw = range(rng, -0.6, 0.6);
    let piece = Frame::new(centre, yaw, 0.0, 0.0);
    let (hx, hz) = (range(rng, 0.35, 0.7), range(rng, 0.25, 0.45));
    let thick = range(rng, 0.015, 0.03);
    let height = range(rng, 0.7, 0.76);
    let top_y = floor_y - height;
    out.push(placed(
        "table",
        Shape::Cuboid {
            half: [hx, thick, hz],
        },
        room,
        Frame::new([centre[0], top_y + thick, centre[2]], yaw, 0.0, 0.0),
    ));
    let leg = range(rng, 0.015, 0.035);
    legs(
        out,
        room,
        &piece,
        (hx, hz, 0.05),
        leg,
        (floor_y, height - 2.0 * thick),
        "table_leg",
    );
    if rng.next_f64() < 0.5 {
        // a glossy black monitor on a stand
        let (mw, mh) = (range(rng, 0.22, 0.32), range(rng, 0.13, 0.2));
        let at = piece.to_world([range(rng, -0.5, 0.5) * hx, 0.0, range(rng, -0.5, 0.2) * hz]);
        let stand = range(rng, 0.08, 0.15);
        let myaw = yaw + range(rng, -0.7, 0.7);
        let mut m = placed(
            "monitor",
            Shape::Cuboid {
                half: [mw, mh, range(rng, 0.012, 0.03)],
            },
            room,
            Frame::new([at[0], top_y - stand - mh, at[2]], myaw, 0.0, 0.0),
        );
        whole(&mut m, PatchKind::Glossy);
        out.push(m);
        out.push(placed(
            "monitor_stand",
            Shape::Cylinder {
                radius: 0.02,
                half_height: stand / 2.0,
            },
            room,
            Frame::new([at[0], top_y - stand / 2.0, at[2]], 0.0, 0.0, 0.0),
        ));
    }
    if rng.next_f64() < 0.5 {
        // a mug or a teapot on the table
        let name = if rng.next_f64() < 0.6 {
            "mug"
        } else {
            "teapot"
        };
        let size = range(rng, 0.12, 0.3);
        let at = piece.to_world([range(rng, -0.6, 0.6) * hx, 0.0, range(rng, -0.6, 0.6) * hz]);
        let f = Frame::new(
            [at[0], top_y - size * 0.4, at[2]],
            range(rng, -PI, PI),
            0.0,
            0.0,
        );
        if let Some(o) = mesh_object(name, size, room.then(&f)) {
            out.push(o);
        }
    }
}

fn chair(rng: &mut Rng, room: &Frame, floor_y: f64, out: &mut Vec<Object>) {
    let centre = [range(rng, -1.3, 1.3), 0.0, range(rng, 1.3, 3.2)];
    let yaw = range(rng, -PI, PI);
    let piece = Frame::new(centre, yaw, 0.0, 0.0);
    let (hx, hz) = (range(rng, 0.19, 0.25), range(rng, 0.18, 0.24));
    let seat_h = range(rng, 0.42, 0.48);
    let thick = range(rng, 0.015, 0.03);
    let glossy = rng.next_f64() < 0.2;
    let mut seat = placed(
        "chair_seat",
        Shape::Cuboid {
            half: [hx, thick, hz],
        },
        room,
        Frame::new(
            [centre[0], floor_y - seat_h + thick, centre[2]],
            yaw,
            0.0,
            0.0,
        ),
    );
    // the back: a board with slat gaps (vertical or horizontal), at the seat's back edge
    let bh = range(rng, 0.18, 0.26);
    let gaps = 2 + pick(rng, 4);
    let width = range(rng, 0.015, 0.05);
    let vertical = rng.next_f64() < 0.6;
    let span = if vertical { hx } else { bh };
    let along = if vertical { bh } else { hx };
    let step = 2.0 * span / (gaps as f64 + 1.0);
    let cutouts = (0..gaps)
        .map(|i| {
            let c = -span + step * (i as f64 + 1.0);
            let half = [width / 2.0, along * range(rng, 0.6, 0.85)];
            Cutout::RoundRect {
                c: if vertical { [c, 0.0] } else { [0.0, c] },
                half,
                r: (width / 2.0) * range(rng, 0.0, 0.9),
                angle: if vertical { 0.0 } else { PI / 2.0 },
            }
        })
        .collect();
    let back_at = piece.to_world([0.0, 0.0, -hz]);
    let mut back = placed(
        "chair_back",
        Shape::Plate {
            half: [hx, bh],
            cutouts,
        },
        room,
        Frame::new(
            [back_at[0], floor_y - seat_h - bh, back_at[2]],
            yaw,
            range(rng, -0.15, 0.05),
            0.0,
        ),
    );
    if glossy {
        whole(&mut seat, PatchKind::Glossy);
        whole(&mut back, PatchKind::Glossy);
    }
    out.push(seat);
    out.push(back);
    legs(
        out,
        room,
        &piece,
        (hx, hz, 0.02),
        range(rng, 0.01, 0.02),
        (floor_y, seat_h),
        "chair_leg",
    );
}

fn cable(rng: &mut Rng, room: &Frame, floor_y: f64, out: &mut Vec<Object>) {
    let len = range(rng, 0.3, 1.0);
    let z = range(rng, 1.2, 3.0);
    let (y, roll) = match pick(rng, 3) {
        0 => (floor_y - 0.8 - len, 0.0),                 // hanging
        1 => (floor_y - range(rng, 0.3, 1.2), PI / 2.0), // across
        _ => (floor_y - range(rng, 0.5, 1.4), range(rng, -1.2, 1.2)), // slanted
    };
    out.push(placed(
        "cable",
        Shape::Cylinder {
            radius: range(rng, 0.003, 0.008),
            half_height: len,
        },
        room,
        Frame::new(
            [range(rng, -1.0, 1.0), y, z],
            range(rng, -0.5, 0.5),
            0.0,
            roll,
        ),
    ));
}

fn person(rng: &mut Rng, room: &Frame, floor_y: f64, out: &mut Vec<Object>) {
    let (x, z) = (range(rng, -1.0, 1.0), range(rng, 1.4, 2.8));
    let leg_hh = range(rng, 0.38, 0.45);
    let torso_r = range(rng, 0.14, 0.2);
    let torso_hh = range(rng, 0.25, 0.32);
    for side in [-1.0, 1.0] {
        out.push(placed(
            "person",
            Shape::Cylinder {
                radius: range(rng, 0.05, 0.07),
                half_height: leg_hh,
            },
            room,
            Frame::new(
                [x + side * torso_r * 0.5, floor_y - leg_hh, z],
                0.0,
                0.0,
                0.0,
            ),
        ));
    }
    let torso_y = floor_y - 2.0 * leg_hh - torso_hh;
    out.push(placed(
        "person",
        Shape::Cylinder {
            radius: torso_r,
            half_height: torso_hh,
        },
        room,
        Frame::new([x, torso_y, z], 0.0, 0.0, 0.0),
    ));
    let head = range(rng, 0.09, 0.11);
    out.push(placed(
        "person",
        Shape::Sphere { radius: head },
        room,
        Frame::new([x, torso_y - torso_hh - head * 1.1, z], 0.0, 0.0, 0.0),
    ));
}

/// A cabinet front or pegboard with designed openings, in front of the wall.
fn board(rng: &mut Rng, room: &Frame, floor_y: f64, wall_z: f64, out: &mut Vec<Object>) {
    let half = [range(rng, 0.3, 0.6), range(rng, 0.3, 0.6)];
    let n = 1 + pick(rng, 3);
    let cutouts = random_cutouts(rng, half, n);
    let z = (wall_z - range(rng, 0.05, 0.6)).max(1.2);
    out.push(placed(
        "cabinet",
        Shape::Plate { half, cutouts },
        room,
        Frame::new(
            [
                range(rng, -1.0, 1.0),
                floor_y - half[1] - range(rng, 0.0, 0.8),
                z,
            ],
            range(rng, -0.4, 0.4),
            0.0,
            0.0,
        ),
    ));
}

/// The furniture scene of `seed` (see the module documentation).
pub fn furniture_scene(seed: u64, width: u32, height: u32, v: &Variant) -> Scene {
    let mut rng = Rng::new(seed.wrapping_mul(0xD6E8_FEB8_6659_FD93) ^ 0xF0A1);
    let rng = &mut rng;
    let sensor = random_sensor(rng, width, height, v);
    let room = Frame::new([0.0; 3], 0.0, range(rng, 0.0, 25f64.to_radians()), 0.0);
    let floor_y = range(rng, 0.8, 1.5);
    let wall_z = range(rng, 2.8, 5.0);
    let mut objects = Vec::new();
    let mut back = wall(0.0, 0.0);
    back.placed.frame = room.then(&Frame::new(
        [0.0, 0.0, wall_z],
        range(rng, -0.3, 0.3),
        0.0,
        0.0,
    ));
    if rng.next_f64() < 0.9 {
        objects.push(back);
    }
    objects.push(placed(
        "floor",
        Shape::Plate {
            half: [50.0, 50.0],
            cutouts: Vec::new(),
        },
        &room,
        Frame::new([0.0, floor_y, 3.0], 0.0, PI / 2.0, 0.0),
    ));
    if rng.next_f64() < 0.4 {
        let side = if rng.next_f64() < 0.5 { -1.0 } else { 1.0 };
        objects.push(placed(
            "wall",
            Shape::Plate {
                half: [50.0, 50.0],
                cutouts: Vec::new(),
            },
            &room,
            Frame::new([side * range(rng, 1.6, 2.6), 0.0, 3.0], PI / 2.0, 0.0, 0.0),
        ));
    }
    if rng.next_f64() < 0.75 {
        table(rng, &room, floor_y, &mut objects);
    }
    for _ in 0..1 + pick(rng, 3) {
        chair(rng, &room, floor_y, &mut objects);
    }
    for _ in 0..pick(rng, 4) {
        cable(rng, &room, floor_y, &mut objects);
    }
    if rng.next_f64() < 0.4 {
        person(rng, &room, floor_y, &mut objects);
    }
    if rng.next_f64() < 0.5 {
        board(rng, &room, floor_y, wall_z, &mut objects);
    }
    with_patches(rng, seed, sensor, objects, v.dropouts, 4)
}

/// The names [`furniture_scene`] gives its objects (besides the shipped meshes).
pub const OBJECT_NAMES: [&str; 12] = [
    "wall",
    "cabinet",
    "floor",
    "table",
    "table_leg",
    "monitor",
    "monitor_stand",
    "chair_seat",
    "chair_back",
    "chair_leg",
    "cable",
    "person",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legs_stand_on_the_floor() {
        let mut out = Vec::new();
        let room = Frame::new([0.0; 3], 0.0, 0.0, 0.0);
        let piece = Frame::new([0.0, 0.0, 2.0], 0.3, 0.0, 0.0);
        legs(
            &mut out,
            &room,
            &piece,
            (0.5, 0.4, 0.05),
            0.02,
            (1.0, 0.7),
            "leg",
        );
        assert_eq!(out.len(), 4);
        for o in &out {
            let f = o.placed.frame;
            // bottom of the leg on the floor (y down), centred 0.35 above it
            assert!((f.origin[1] - 0.65).abs() < 1e-12);
            let r = ((f.origin[0]).powi(2) + (f.origin[2] - 2.0).powi(2)).sqrt();
            assert!((r - (0.45f64.powi(2) + 0.35f64.powi(2)).sqrt()).abs() < 1e-12);
        }
    }
}
