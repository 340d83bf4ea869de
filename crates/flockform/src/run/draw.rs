//! Drawing a run folder's pictures (sheet, snapshot, plots, GIF, replay
//! page) from its `scenario.toml` and recording: what `flockform render`
//! does, and what the pictures sink does at the end of a run.

#[cfg(feature = "render")]
use crate::output::recording::{FrameSource, MemorySource, RecordingFile};
#[cfg(feature = "render")]
use crate::render::{Pictures, RenderOptions, RenderedFiles};
#[cfg(feature = "render")]
use crate::run::SinkError;
#[cfg(feature = "render")]
use crate::scenario;
#[cfg(feature = "render")]
use std::path::Path;

/// Most panels one sheet draws ([`DrawOptions::times`]).
pub const MAX_TIMES: usize = 48;

#[cfg(feature = "render")]
/// Largest older-format `recording.json` read, bytes (2 GiB; it is read
/// whole).
const MAX_RECORDING_BYTES: u64 = 2 << 30;

/// How the pictures are drawn (which ones: the [`Outputs`](super::Outputs)
/// chosen).
#[derive(Clone, Debug, PartialEq)]
pub struct DrawOptions {
    /// Times of the time-lapse panels, s, each ≥ 0 and within the run, at
    /// most [`MAX_TIMES`] (`None`: six evenly spaced).
    pub times: Option<Vec<f64>>,
    /// GIF frame rate, frames per second, in (0, 100]. Default 12.
    pub fps: f32,
    /// GIF width, px, within [`GIF_SIDE`](crate::render::gif::GIF_SIDE).
    /// Default 640.
    pub gif_width: u32,
}

impl Default for DrawOptions {
    fn default() -> Self {
        DrawOptions {
            times: None,
            fps: 12.0,
            gif_width: 640,
        }
    }
}

impl DrawOptions {
    /// Checks the options alone (before any simulation runs); the message
    /// names the flag and the fix.
    pub fn check(&self) -> Result<(), String> {
        if let Some(t) = self
            .times
            .as_ref()
            .and_then(|ts| ts.iter().find(|t| !t.is_finite() || **t < 0.0))
        {
            return Err(format!(
                "--times: {t} is not a time\n  hint: give times in seconds ≥ 0, e.g. --times 0,30,60"
            ));
        }
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 100.0) {
            return Err(format!(
                "--fps {} is out of range\n  hint: give a frame rate in (0, 100]; the default is 12",
                self.fps
            ));
        }
        #[cfg(feature = "render")]
        let (lo, hi) = crate::render::gif::GIF_SIDE;
        #[cfg(not(feature = "render"))]
        let (lo, hi) = (u32::MIN, u32::MAX);
        if !(lo..=hi).contains(&self.gif_width) {
            return Err(format!(
                "--gif-width {} is out of range\n  hint: give a width of {lo}–{hi} px; the default is 640",
                self.gif_width
            ));
        }
        if let Some(ts) = &self.times
            && ts.len() > MAX_TIMES
        {
            return Err(format!(
                "--times gives {} times\n  hint: give at most {MAX_TIMES} (one sheet panel each)",
                ts.len()
            ));
        }
        Ok(())
    }

    /// Checks [`DrawOptions::times`] against a run's time limit, s, before
    /// it runs (a time after it could never be drawn).
    pub fn check_within(&self, time_limit: f64) -> Result<(), String> {
        match self
            .times
            .as_ref()
            .and_then(|ts| ts.iter().find(|t| **t > time_limit))
        {
            Some(t) => Err(format!(
                "--times: {t} s is after the scenario's time limit ({time_limit} s), so the run never reaches it\n  hint: give times between 0 and {time_limit} (or raise `time_limit` in the scenario)"
            )),
            None => Ok(()),
        }
    }
}

/// Draws `pictures` as `opts` says into `dir`, a run folder (or its
/// staging folder) holding `scenario.toml` and `recording.jsonl` (or an
/// older `recording.json`); `recording` names another recording to draw
/// from. Bad input (options, a missing or mismatched recording) is
/// [`SinkError::Bad`] with the fix.
#[cfg(feature = "render")]
pub fn draw_folder(
    dir: &Path,
    opts: &DrawOptions,
    pictures: Pictures,
    recording: Option<&Path>,
) -> Result<RenderedFiles, SinkError> {
    draw_into(dir, dir, opts, pictures, recording)
}

/// The folder inside a run folder that [`render_folder`] draws into before
/// its pictures are moved in.
#[cfg(feature = "render")]
pub const RENDER_STAGE_DIR: &str = ".render.partial";

/// `flockform render DIR`: [`draw_folder`] on a finished run folder, safely:
/// the folder is locked ([`FolderLock`](crate::run::FolderLock)), the
/// pictures are drawn into [`RENDER_STAGE_DIR`] and each moved in (a
/// rename) only when all of them were drawn, so a failure (bad recording,
/// full disk) leaves the earlier pictures as they were.
#[cfg(feature = "render")]
pub fn render_folder(
    dir: &Path,
    opts: &DrawOptions,
    pictures: Pictures,
) -> Result<RenderedFiles, SinkError> {
    let folder = |e: crate::run::FolderError| match e {
        crate::run::FolderError::Bad(m) => SinkError::Bad(m),
        other => SinkError::Bad(format!(
            "{}: {other}\n  hint: render needs a run folder you can write",
            dir.display()
        )),
    };
    opts.check().map_err(SinkError::Bad)?;
    if !dir.is_dir() {
        return Err(SinkError::Bad(format!(
            "{}: cannot read: not a folder\n  hint: give a folder written by `flockform run` (with the recording among its --outputs)",
            dir.display()
        )));
    }
    let _lock = crate::run::FolderLock::acquire(dir).map_err(folder)?;
    let stage = dir.join(RENDER_STAGE_DIR);
    crate::run::folder::clear_stage(&stage).map_err(folder)?;
    std::fs::create_dir(&stage).map_err(SinkError::io("creating", &stage))?;
    let drawn = draw_into(dir, &stage, opts, pictures, None);
    let moved = drawn.and_then(|mut files| {
        for p in paths_mut(&mut files) {
            let to = dir.join(p.file_name().unwrap_or_default());
            std::fs::rename(&*p, &to).map_err(SinkError::io("moving in", &to))?;
            *p = to;
        }
        Ok(files)
    });
    let _ = crate::run::folder::clear_stage(&stage);
    moved
}

/// Every path of `files`, to change.
#[cfg(feature = "render")]
fn paths_mut(files: &mut RenderedFiles) -> impl Iterator<Item = &mut std::path::PathBuf> {
    [
        &mut files.snapshot_svg,
        &mut files.snapshot_png,
        &mut files.sheet_svg,
        &mut files.sheet_png,
        &mut files.gif,
        &mut files.html,
    ]
    .into_iter()
    .flatten()
    .chain(files.plots.iter_mut())
}

#[cfg(feature = "render")]
fn draw_into(
    dir: &Path,
    out: &Path,
    opts: &DrawOptions,
    pictures: Pictures,
    recording: Option<&Path>,
) -> Result<RenderedFiles, SinkError> {
    opts.check().map_err(SinkError::Bad)?;
    let bad = |m: String| SinkError::Bad(m);
    let sc_path = dir.join("scenario.toml");
    let hint =
        "hint: give a folder written by `flockform run` (with the recording among its --outputs)";
    let text = scenario::read_text(&sc_path, scenario::MAX_SCENARIO_BYTES)
        .map_err(|e| bad(format!("{}: cannot read: {e}\n  {hint}", sc_path.display())))?;
    let label = sc_path.display().to_string();
    let sc = scenario::parse(&text, &label).map_err(|e| bad(e.to_string()))?;
    let jsonl = dir.join("recording.jsonl");
    let old = dir.join("recording.json");
    let rec_path = match recording {
        Some(p) => p.to_path_buf(),
        None if !jsonl.exists() && old.exists() => old.clone(),
        None => jsonl,
    };
    let mut older: Option<crate::sim::record::Recording> = None;
    let mut file: Option<RecordingFile> = None;
    if rec_path == old {
        // The format before recordings streamed: one JSON object, read whole.
        let rec_text = scenario::read_text(&rec_path, MAX_RECORDING_BYTES).map_err(|e| {
            bad(format!(
                "{}: cannot read: {e}\n  {hint}",
                rec_path.display()
            ))
        })?;
        older = Some(serde_json::from_str(&rec_text).map_err(|e| {
            bad(format!(
                "{}:{}:{}: not a flockform recording: {e}\n  {hint}",
                rec_path.display(),
                e.line(),
                e.column()
            ))
        })?);
    } else {
        if !rec_path.is_file() {
            return Err(bad(format!(
                "{}: cannot read: no such file\n  {hint}",
                rec_path.display()
            )));
        }
        file = Some(RecordingFile::open(&rec_path).map_err(|e| bad(format!("{e}\n  {hint}")))?);
    }
    let mut mem;
    let src: &mut dyn FrameSource = match (&mut file, &older) {
        (Some(f), _) => f,
        (None, Some(r)) => {
            mem = MemorySource::new(r);
            &mut mem
        }
        (None, None) => unreachable!("one recording was read"),
    };
    let header = src.header();
    let recorded_map = header.map.clone();
    let agents_ok = match &older {
        Some(r) => r.frames.iter().all(|f| f.agents.len() == sc.total_agents()),
        None => true, // every frame was checked against the header
    };
    if src.frame_count() == 0 || header.goals.len() != sc.total_agents() || !agents_ok {
        return Err(bad(format!(
            "{}: the recording does not match {} ({} agents)\n  {hint}",
            rec_path.display(),
            sc_path.display(),
            sc.total_agents()
        )));
    }
    let end = src.span().map_or(0.0, |s| s.1);
    if let Some(t) = opts
        .times
        .as_ref()
        .and_then(|ts| ts.iter().find(|t| **t > end + 1e-9))
    {
        return Err(bad(format!(
            "--times: {t} s is after the end of the run ({end:.2} s)\n  hint: give times between 0 and {end:.2}"
        )));
    }
    let world = scenario::build_world(&sc);
    let mut files =
        crate::render::render_source(&world, src, out, &render_options(&sc, opts, pictures))?;
    files.warnings.extend(map_changed(
        recorded_map.as_ref(),
        world.map_stamp(),
        &rec_path,
    ));
    Ok(files)
}

/// A warning when the map a recording's run was on (`recorded`, from its
/// header) is not the map the world is built from now (`now`): its files
/// changed (another hash), or it cannot be read. `None` when they agree
/// or the run had no map.
#[cfg(feature = "render")]
pub fn map_changed(
    recorded: Option<&crate::world::map::MapStamp>,
    now: Option<&crate::world::map::MapStamp>,
    recording: &Path,
) -> Option<String> {
    let rec = recorded?;
    let hint = "hint: re-run the scenario to draw the run on the map it ran on, or put the map's YAML file and image back as they were";
    match now {
        Some(n) if n.hash == rec.hash => None,
        Some(n) => Some(format!(
            "warning: {}: the map changed since the run ({} records {}, its files now hash {}): the pictures draw today's map under the recorded trajectories\n  {hint}",
            n.file,
            recording.display(),
            rec.hash,
            n.hash
        )),
        None => Some(format!(
            "warning: {}: the map the run was on cannot be read now ({} records {}): the pictures are drawn without it\n  {hint}",
            rec.file,
            recording.display(),
            rec.hash
        )),
    }
}

/// The renderer's options for `pictures` of a run of `sc` drawn as `opts` asks.
#[cfg(feature = "render")]
fn render_options(
    sc: &scenario::Scenario,
    opts: &DrawOptions,
    pictures: Pictures,
) -> RenderOptions {
    let mut r = RenderOptions::default();
    r.sheet.times = opts.times.clone();
    if let Some(n) = opts.times.as_ref().map(Vec::len) {
        // Panels in a near-square grid: 4 → 2×2, 6 → 3×2, 9 → 3×3.
        r.sheet.cols = if n <= 3 {
            n.max(1)
        } else {
            (n as f64).sqrt().ceil() as usize
        };
    }
    r.gif.fps = opts.fps;
    r.gif.width = opts.gif_width;
    r.pictures = pictures;
    r.html.title = format!("{} — {} — seed {}", sc.name, sc.method_label(), sc.seed);
    let title = format!(
        "{} \u{2014} {} \u{2014} seed {} \u{2014} {} agents",
        sc.name,
        sc.method_label(),
        sc.seed,
        sc.total_agents()
    );
    r.sheet.title = Some(title);
    r.gif.title = Some(format!(
        "{} \u{2014} {} \u{2014} seed {}",
        sc.name,
        sc.method_label(),
        sc.seed
    ));
    // Group names for the legends, plots and the replay page.
    let names: Vec<String> = sc.groups().into_iter().map(|g| g.name).collect();
    r.snapshot.style.names = names.clone();
    r.sheet.style.names = names.clone();
    r.gif.style.names = names.clone();
    r.html.names = names;
    r
}

/// The files drawn, labelled as the CLI names them: the sheet `picture`,
/// the `replay` page, the `animation`; the others unlabelled.
#[cfg(feature = "render")]
pub fn labelled(files: &RenderedFiles) -> Vec<(Option<&'static str>, std::path::PathBuf)> {
    let mut v = Vec::new();
    let mut push = |label: Option<&'static str>, p: &Option<std::path::PathBuf>| {
        if let Some(p) = p {
            v.push((label, p.clone()));
        }
    };
    push(None, &files.snapshot_svg);
    push(None, &files.snapshot_png);
    push(None, &files.sheet_svg);
    push(Some("picture"), &files.sheet_png);
    push(Some("replay"), &files.html);
    push(Some("animation"), &files.gif);
    for p in &files.plots {
        v.push((None, p.clone()));
    }
    v
}
