//! Renders a finished run: reads `scenario.toml` and `recording.jsonl` from a
//! `flockform run --out DIR` folder and writes the snapshot, time-lapse
//! sheet, plots and replay next to them (no GIF unless `--gif`), streaming
//! the recording.
//!
//! `cargo run --release -p flockform --example render_scenario -- DIR [--gif]`

use flockform::output::recording::RecordingFile;
use flockform::render::{RenderOptions, render_source};
use flockform::scenario;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().ok_or("usage: render_scenario DIR [--gif]")?);
    let gif = args.next().as_deref() == Some("--gif");
    let text = std::fs::read_to_string(dir.join("scenario.toml"))?;
    let sc = scenario::parse(&text, "scenario.toml")?;
    let world = scenario::build_world(&sc);
    let mut rec = RecordingFile::open(&dir.join("recording.jsonl"))?;
    let mut opts = RenderOptions::default();
    opts.pictures.gif = gif;
    let files = render_source(&world, &mut rec, &dir, &opts)?;
    for f in files.all() {
        println!("{}", f.display());
    }
    Ok(())
}
