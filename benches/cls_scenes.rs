//! Writes a labeled scene set for `lacuna train` (see `lacuna::model::scenes`):
//!
//! ```text
//! cargo bench --bench cls_scenes -- DIR SEED COUNT [KINDS] [WIDTHxHEIGHT] [NOISE]
//! ```
//!
//! KINDS is a comma-separated list of `shadow`, `dropout`, `opening` (default
//! all three); defaults 120x90 pixels, relative depth noise 0.001.

use lacuna::model::scenes::{Kind, Sensor, write_set};

fn main() -> Result<(), String> {
    // `cargo bench` adds `--bench` to the arguments of a harness-less bench.
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let usage = "usage: cls_scenes DIR SEED COUNT [KINDS] [WxH] [NOISE]";
    let (Some(dir), Some(seed), Some(count)) = (args.first(), args.get(1), args.get(2)) else {
        return Err(usage.into());
    };
    let num = |s: &str| s.parse::<u64>().map_err(|e| format!("{s}: {e}"));
    let kinds: Vec<Kind> = args
        .get(3)
        .map_or("shadow,dropout,opening", String::as_str)
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let mut sensor = Sensor::default();
    if let Some(size) = args.get(4) {
        let (w, h) = size.split_once('x').ok_or(usage)?;
        sensor.width = num(w)? as u32;
        sensor.height = num(h)? as u32;
    }
    if let Some(n) = args.get(5) {
        sensor.noise = n.parse().map_err(|e| format!("{n}: {e}"))?;
    }
    let config = lacuna::config::Config::default();
    let s = write_set(
        dir.as_ref(),
        &kinds,
        num(seed)?,
        num(count)?,
        &sensor,
        &config,
    )?;
    eprintln!(
        "{dir}: {} scenes, {} artifact holes, {} opening holes",
        s.scenes, s.artifacts, s.openings
    );
    Ok(())
}
