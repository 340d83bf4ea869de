//! The outputs a run can write, by name: the registry behind the CLI's
//! `--outputs`. Each entry is a data file (its sink's constructor) or one
//! of the pictures (drawn together at the end by one pictures sink, in one
//! pass over the recording). Adding an output is its sink's file in
//! [`sinks`](super::sinks) plus one line in [`OUTPUTS`].

use super::sinks::{
    events::EventsSink, recording::RecordingSink, series::SeriesSink, trajectory::TrajectorySink,
};
use super::{RunSink, TEMP_RECORDING};
use std::path::Path;

/// What an output is.
#[derive(Clone, Copy)]
pub enum OutputKind {
    /// A data file written by its own sink, made from the folder to write
    /// into and the steps between recorded frames.
    Sink(fn(&Path, u64) -> Box<dyn RunSink>),
    /// The recording (`recording.jsonl`): a sink too, and what the
    /// pictures are drawn from.
    Recording,
    /// One of the pictures (its flag in [`Pictures`](crate::render::Pictures)).
    Picture(Picture),
    /// Always written (`summary.json`); naming it changes nothing.
    Always,
}

/// The pictures, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Picture {
    /// `sheet.png/.svg`: the time-lapse panels.
    Sheet,
    /// `snapshot.png/.svg`: the last frame.
    Snapshot,
    /// `plot_*.png/.svg`: measures over time.
    Plots,
    /// `run.gif`: the run animated.
    Gif,
    /// `replay.html`: the self-contained replay page.
    Replay,
}

/// One output: its `--outputs` name, what it is and a line of help.
#[derive(Clone, Copy)]
pub struct OutputEntry {
    /// The name `--outputs` takes.
    pub name: &'static str,
    /// What it is.
    pub kind: OutputKind,
    /// One line of help.
    pub doc: &'static str,
    /// Whether `all` (the CLI's default) includes it; an output that is
    /// costly for large runs (`mcap`) is written only when named.
    pub in_all: bool,
}

fn trajectory(dir: &Path, _: u64) -> Box<dyn RunSink> {
    Box::new(TrajectorySink::new(dir))
}
fn timeseries(dir: &Path, _: u64) -> Box<dyn RunSink> {
    Box::new(SeriesSink::new(dir))
}
fn events(dir: &Path, _: u64) -> Box<dyn RunSink> {
    Box::new(EventsSink::new(dir))
}
#[cfg(feature = "mcap")]
fn mcap(dir: &Path, _: u64) -> Box<dyn RunSink> {
    Box::new(super::sinks::mcap::McapSink::new(dir))
}

/// Every output, in the order the help lists them.
pub const OUTPUTS: &[OutputEntry] = &[
    OutputEntry {
        name: "trajectory",
        kind: OutputKind::Sink(trajectory),
        doc: "trajectory.csv: every agent at every step",
        in_all: true,
    },
    OutputEntry {
        name: "timeseries",
        kind: OutputKind::Sink(timeseries),
        doc: "timeseries.csv: measures per step",
        in_all: true,
    },
    OutputEntry {
        name: "events",
        kind: OutputKind::Sink(events),
        doc: "events.json: overlap onsets and arrivals",
        in_all: true,
    },
    OutputEntry {
        name: "recording",
        kind: OutputKind::Recording,
        doc: "recording.jsonl: frames and routes, for pictures and replays",
        in_all: true,
    },
    OutputEntry {
        name: "sheet",
        kind: OutputKind::Picture(Picture::Sheet),
        doc: "sheet.png/.svg: time-lapse panels",
        in_all: true,
    },
    OutputEntry {
        name: "snapshot",
        kind: OutputKind::Picture(Picture::Snapshot),
        doc: "snapshot.png/.svg: the last frame",
        in_all: true,
    },
    OutputEntry {
        name: "plots",
        kind: OutputKind::Picture(Picture::Plots),
        doc: "plot_*.png/.svg: measures over time",
        in_all: true,
    },
    OutputEntry {
        name: "gif",
        kind: OutputKind::Picture(Picture::Gif),
        doc: "run.gif: the run animated",
        in_all: true,
    },
    OutputEntry {
        name: "replay",
        kind: OutputKind::Picture(Picture::Replay),
        doc: "replay.html: the replay page",
        in_all: true,
    },
    #[cfg(feature = "mcap")]
    OutputEntry {
        name: "mcap",
        kind: OutputKind::Sink(mcap),
        doc: "run.mcap: the run for Foxglove (only when named: not in all)",
        in_all: false,
    },
    OutputEntry {
        name: "summary",
        kind: OutputKind::Always,
        doc: "summary.json (always written)",
        in_all: true,
    },
];

/// The names of [`OUTPUTS`], in order.
pub fn output_names() -> Vec<&'static str> {
    OUTPUTS.iter().map(|o| o.name).collect()
}

/// The names of the pictures, in order (what `render --outputs` takes).
pub fn picture_names() -> Vec<&'static str> {
    OUTPUTS
        .iter()
        .filter(|o| matches!(o.kind, OutputKind::Picture(_)))
        .map(|o| o.name)
        .collect()
}

/// A choice of outputs: names of [`OUTPUTS`] (`summary.json` and
/// `scenario.toml` are always written).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Outputs {
    names: Vec<&'static str>,
}

impl Outputs {
    /// Every output `all` names (every one but those written only when
    /// named, `mcap`).
    pub fn all() -> Self {
        Outputs {
            names: OUTPUTS
                .iter()
                .filter(|e| e.in_all)
                .map(|e| e.name)
                .collect(),
        }
    }

    /// Nothing but the summary.
    pub fn none() -> Self {
        Outputs::default()
    }

    /// Parses names (`all` for every one of `allowed` that `all` includes,
    /// see [`OutputEntry::in_all`]); `allowed` lists the names the caller
    /// takes, `flag` names the option in the message.
    pub fn parse(names: &[String], allowed: &[&str], flag: &str) -> Result<Outputs, String> {
        let mut o = Outputs::none();
        for raw in names {
            let name = raw.trim();
            if name == "all" {
                for a in allowed {
                    if OUTPUTS.iter().any(|e| e.name == *a && e.in_all) {
                        o.insert(a);
                    }
                }
                continue;
            }
            if !allowed.contains(&name) {
                return Err(format!(
                    "{flag}: `{name}` is not an output\n  hint: give a comma-separated list of {} (or all)",
                    allowed.join(", ")
                ));
            }
            o.insert(name);
        }
        Ok(o)
    }

    fn insert(&mut self, name: &str) {
        if let Some(e) = OUTPUTS.iter().find(|e| e.name == name)
            && !self.names.contains(&e.name)
        {
            self.names.push(e.name);
        }
    }

    /// Whether `name` is chosen.
    pub fn has(&self, name: &str) -> bool {
        self.names.contains(&name)
    }

    /// Drops `name` from the choice.
    pub fn remove(&mut self, name: &str) {
        self.names.retain(|n| *n != name);
    }

    /// Drops every picture from the choice.
    pub fn remove_pictures(&mut self) {
        self.names.retain(|n| {
            !OUTPUTS
                .iter()
                .any(|e| e.name == *n && matches!(e.kind, OutputKind::Picture(_)))
        });
    }

    fn entries(&self) -> impl Iterator<Item = &'static OutputEntry> + '_ {
        OUTPUTS.iter().filter(|e| self.has(e.name))
    }

    /// The pictures chosen.
    #[cfg(feature = "render")]
    pub fn pictures(&self) -> crate::render::Pictures {
        let mut p = crate::render::Pictures::NONE;
        for e in self.entries() {
            if let OutputKind::Picture(k) = e.kind {
                match k {
                    Picture::Sheet => p.sheet = true,
                    Picture::Snapshot => p.snapshot = true,
                    Picture::Plots => p.plots = true,
                    Picture::Gif => p.gif = true,
                    Picture::Replay => p.replay = true,
                }
            }
        }
        p
    }

    /// Whether any picture is chosen.
    pub fn any_picture(&self) -> bool {
        self.entries()
            .any(|e| matches!(e.kind, OutputKind::Picture(_)))
    }

    /// The sinks writing the chosen data files into `dir`, in registry
    /// order, the recording (kept, or a temporary file when only the
    /// pictures want it) with frames every `every` steps, and last the
    /// pictures drawn as `draw` says (its `pictures` replaced by the
    /// choice).
    pub fn sinks(
        &self,
        dir: &Path,
        every: u64,
        draw: &super::draw::DrawOptions,
    ) -> Vec<Box<dyn RunSink>> {
        let mut v: Vec<Box<dyn RunSink>> = Vec::new();
        let mut recording = None;
        for e in self.entries() {
            match e.kind {
                OutputKind::Sink(make) => v.push(make(dir, every)),
                OutputKind::Recording => recording = Some(RecordingSink::FILE),
                OutputKind::Picture(_) | OutputKind::Always => {}
            }
        }
        let pictures = cfg!(feature = "render") && self.any_picture();
        if recording.is_none() && pictures {
            recording = Some(TEMP_RECORDING);
        }
        if let Some(name) = recording {
            v.push(Box::new(RecordingSink::new(dir, name, every)));
        }
        #[cfg(feature = "render")]
        if let Some(name) = recording.filter(|_| pictures) {
            v.push(Box::new(super::sinks::pictures::PicturesSink::new(
                dir,
                &dir.join(name),
                draw.clone(),
                self.pictures(),
            )));
        }
        #[cfg(not(feature = "render"))]
        let _ = draw;
        v
    }
}
