//! Pictures of recorded runs: snapshots, time-lapse sheets, animated GIFs,
//! a self-contained HTML replay and metric plots.
//!
//! Everything here reads recorded frames and the [`World`]; nothing is
//! called from the step loop. [`render_source`] draws every picture in one
//! pass over a [`FrameSource`](crate::output::recording::FrameSource) (a
//! recording file, or one in memory) with bounded memory; the single-figure
//! functions take a [`Recording`] in memory. Figures are built once as a [`Scene`] (a display list in pixels)
//! and written by two back ends: SVG text ([`Scene::to_svg`]) and a
//! tiny-skia raster ([`Scene::to_pixmap`]).

#[doc(hidden)]
pub mod demo;
mod font;
pub mod gif;
pub mod html;
pub mod map;
pub mod plots;
mod raster;
pub mod scene;
pub mod snapshot;
mod stream;
mod svg;

pub use font::has_glyph;
pub use gif::{
    GifError, GifOptions, GifStream, gif_size, gif_times, gif_times_over, gif_view, write_gif,
};
pub use html::{HtmlOptions, ReplayBuilder, replay_data, replay_html, replay_times};
pub use map::{MapMark, map_picture};
pub use plots::{
    Bar, BarChart, LinePlot, RunMetrics, Series, bar_chart, bar_chart_of, line_plot, run_metrics,
    run_plots,
};
pub use raster::pixel_rgba;
pub use scene::{Anchor, Item, Rgba, Scene, Stroke, Style, View, palette};
pub use snapshot::{
    FrameStyle, Layers, SheetOptions, SnapshotOptions, agent_color, even_times, footer_height,
    frame_at, group_name, panel_caption, scale_length, sheet, sheet_views, snapshot, snapshot_view,
};
pub use stream::render_source;

use crate::output::recording::{MemorySource, RecordingError};
use crate::sim::record::Recording;
use crate::world::World;
use std::path::{Path, PathBuf};

/// Which pictures [`render_source`] draws (all by default).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pictures {
    /// `snapshot.svg/png`: the last frame.
    pub snapshot: bool,
    /// `sheet.svg/png`: the time-lapse panels.
    pub sheet: bool,
    /// `run.gif`.
    pub gif: bool,
    /// `replay.html`.
    pub replay: bool,
    /// `plot_*.svg/png`.
    pub plots: bool,
}

impl Default for Pictures {
    fn default() -> Self {
        Self {
            snapshot: true,
            sheet: true,
            gif: true,
            replay: true,
            plots: true,
        }
    }
}

impl Pictures {
    /// No picture.
    pub const NONE: Pictures = Pictures {
        snapshot: false,
        sheet: false,
        gif: false,
        replay: false,
        plots: false,
    };

    /// Whether any picture is asked for.
    pub fn any(&self) -> bool {
        self.snapshot || self.sheet || self.gif || self.replay || self.plots
    }
}

/// Everything [`render_run`] draws and how.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RenderOptions {
    /// The last-frame snapshot.
    pub snapshot: SnapshotOptions,
    /// The time-lapse sheet.
    pub sheet: SheetOptions,
    /// The animation.
    pub gif: GifOptions,
    /// The HTML replay.
    pub html: HtmlOptions,
    /// Which pictures to draw.
    pub pictures: Pictures,
}

/// Paths of the files [`render_run`] wrote (`None`: not asked for).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RenderedFiles {
    /// `snapshot.svg`.
    pub snapshot_svg: Option<PathBuf>,
    /// `snapshot.png`.
    pub snapshot_png: Option<PathBuf>,
    /// `sheet.svg`.
    pub sheet_svg: Option<PathBuf>,
    /// `sheet.png`.
    pub sheet_png: Option<PathBuf>,
    /// `run.gif`.
    pub gif: Option<PathBuf>,
    /// `replay.html`.
    pub html: Option<PathBuf>,
    /// `plot_*.svg` and `plot_*.png`.
    pub plots: Vec<PathBuf>,
    /// What the caller should tell the user although everything was drawn
    /// (e.g. a map changed since the run: [`run::draw`](crate::run::draw)),
    /// one message each, `warning: ` first.
    pub warnings: Vec<String>,
}

impl RenderedFiles {
    /// Every path written.
    pub fn all(&self) -> Vec<&Path> {
        let mut v: Vec<&Path> = [
            &self.snapshot_svg,
            &self.snapshot_png,
            &self.sheet_svg,
            &self.sheet_png,
            &self.gif,
            &self.html,
        ]
        .into_iter()
        .flatten()
        .map(PathBuf::as_path)
        .collect();
        v.extend(self.plots.iter().map(PathBuf::as_path));
        v
    }
}

/// A rendering failure, with the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Creating or writing a file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("cannot encode PNG {path}: {message}")]
    Png {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// The recording could not be read.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// GIF encoding failed.
    #[error("cannot encode GIF {path}: {source}")]
    Gif {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: GifError,
    },
}

pub(crate) fn write(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    std::fs::write(path, bytes).map_err(|source| RenderError::Io {
        path: path.into(),
        source,
    })
}

/// Writes `scene` as SVG to `path`.
pub fn save_svg(scene: &Scene, path: &Path) -> Result<(), RenderError> {
    write(path, scene.to_svg().as_bytes())
}

/// Writes `scene` as PNG to `path`.
pub fn save_png(scene: &Scene, path: &Path) -> Result<(), RenderError> {
    let png = scene.to_png().map_err(|e| RenderError::Png {
        path: path.into(),
        message: e.to_string(),
    })?;
    write(path, &png)
}

/// Renders a run held in memory into `out_dir` (created if missing):
/// `snapshot.svg/png` (last frame), `sheet.svg/png`, `run.gif`,
/// `replay.html` and `plot_*.svg/png`, as `opts.pictures` asks. The same
/// as [`render_source`] on a recording file of the same frames.
pub fn render_run(
    world: &World,
    rec: &Recording,
    out_dir: &Path,
    opts: &RenderOptions,
) -> Result<RenderedFiles, RenderError> {
    render_source(world, &mut MemorySource::new(rec), out_dir, opts)
}
