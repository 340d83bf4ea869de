//! Every picture of a run in one pass over its frames, holding only what
//! the pictures need: a window of recent frames for the trails, the few
//! frames the sheet shows, the replay page's sample, a bounded series for
//! the plots and one GIF frame. Memory does not grow with the run's length.
//!
//! The sheet's panels and the GIF's frames show the run at their own times:
//! between two recorded frames, the state [interpolated](Frame::interpolate)
//! between them (the replay page interpolates for itself). So a frame
//! stands for the times from its own up to the next frame's, and the pass
//! looks one frame ahead.

use super::gif::{GifStream, gif_times_over};
use super::html::{ReplayBuilder, replay_times};
use super::plots::{RunMetrics, plots_of};
use super::snapshot::{sheet, snapshot};
use super::{Pictures, RenderError, RenderOptions, RenderedFiles, save_png, save_svg};
use crate::math::Real;
use crate::output::recording::FrameSource;
use crate::sim::record::{Frame, Recording};
use crate::world::World;
use std::collections::BTreeMap;
use std::path::Path;

/// Most points a plot line keeps (halved, every other frame, past it).
const MAX_PLOT_POINTS: usize = 4096;

/// Trail frames are kept at least this fraction of the trail length apart.
const TRAIL_RESOLUTION: Real = 1.0 / 48.0;

/// Sample times served by one frame, in order.
struct Times {
    times: Vec<Real>,
    next: usize,
}

impl Times {
    fn new(mut times: Vec<Real>) -> Self {
        times.sort_by(Real::total_cmp);
        Self { times, next: 0 }
    }

    /// How many of the remaining times the frame covering `until` (the
    /// next frame's time, `None` for the last frame) stands for.
    fn take(&mut self, until: Option<Real>) -> usize {
        let start = self.next;
        while let Some(&t) = self.times.get(self.next) {
            if until.is_some_and(|u| u <= t + 1e-9) {
                break;
            }
            self.next += 1;
        }
        self.next - start
    }
}

/// `opts` with each group that has no name there named as the recording
/// names it (so a recording drawn without the scenario still names its groups).
fn with_recorded_names(opts: &RenderOptions, header: &Recording) -> RenderOptions {
    let recorded = header.names();
    let fill = |names: &mut Vec<String>| {
        if names.len() < recorded.len() {
            names.resize(recorded.len(), String::new());
        }
        for (n, r) in names.iter_mut().zip(&recorded) {
            if n.is_empty() {
                n.clone_from(r);
            }
        }
    };
    let mut o = opts.clone();
    fill(&mut o.snapshot.style.names);
    fill(&mut o.sheet.style.names);
    fill(&mut o.gif.style.names);
    fill(&mut o.html.names);
    o
}

/// Draws every picture `opts.pictures` asks for from `src` into `out_dir`.
/// A group the options do not name is named as the recording's header
/// names it (`GroupInfo::name`); one named nowhere is `group K`.
pub fn render_source(
    world: &World,
    src: &mut dyn FrameSource,
    out_dir: &Path,
    opts: &RenderOptions,
) -> Result<RenderedFiles, RenderError> {
    std::fs::create_dir_all(out_dir).map_err(|source| RenderError::Io {
        path: out_dir.into(),
        source,
    })?;
    let p = |name: &str| out_dir.join(name);
    let want: Pictures = opts.pictures;
    let header = src.header().clone();
    let opts = &with_recorded_names(opts, &header);
    let span = src.span();
    let mut files = RenderedFiles::default();

    let mut sheet_opts = opts.sheet.clone();
    let sheet_times = sheet_opts.times.clone().unwrap_or_else(|| match span {
        Some((a, b)) => (0..6).map(|k| a + (b - a) * k as Real / 5.0).collect(),
        None => vec![0.0; 6],
    });
    sheet_opts.times = Some(sheet_times.clone());
    // Panel times in the order given, each mapped to its frame as it passes.
    let mut sheet_pending: Vec<(usize, Real)> = if want.sheet {
        sheet_times.iter().copied().enumerate().collect()
    } else {
        Vec::new()
    };
    // By time (t ≥ 0, so its bits sort as it does).
    let mut sheet_frames: BTreeMap<u64, Frame> = BTreeMap::new();

    let mut gif = None;
    let mut gif_times = Times::new(Vec::new());
    if want.gif {
        let path = p("run.gif");
        let f = std::fs::File::create(&path).map_err(|source| RenderError::Io {
            path: path.clone(),
            source,
        })?;
        let g = GifStream::new(world, &header, &opts.gif, std::io::BufWriter::new(f)).map_err(
            |source| RenderError::Gif {
                path: path.clone(),
                source,
            },
        )?;
        let g = match span {
            Some((_, end)) => g.with_end(end),
            None => g,
        };
        gif = Some((g, path));
        gif_times = Times::new(span.map_or(Vec::new(), |s| gif_times_over(s, &opts.gif)));
    }

    let mut replay = ReplayBuilder::new();
    let mut replay_at = Times::new(if want.replay {
        span.map_or(Vec::new(), |s| replay_times(s, header.agents(), &opts.html))
    } else {
        Vec::new()
    });

    let mut plot = RunMetrics::default();
    let (mut plot_stride, mut seen) = (1usize, 0usize);

    let trail = [
        opts.snapshot.style.trail_seconds,
        opts.sheet.style.trail_seconds,
        opts.gif.style.trail_seconds,
    ]
    .into_iter()
    .fold(0.0, Real::max);
    // The trail window: recent frames, the newest with its groups, the
    // others with agents only.
    let mut window = header.clone();
    let mut failed: Option<RenderError> = None;

    // Pushes the state at `t` onto the window when `t` lies after its last
    // frame and before `next`; returns whether it did (pop it after).
    fn push_state(window: &mut Recording, next: Option<&Frame>, t: Real) -> bool {
        let (Some(last), Some(next)) = (window.frames.last(), next) else {
            return false;
        };
        if t <= last.t + 1e-9 {
            return false;
        }
        let f = last.interpolate(next, t);
        window.frames.push(f);
        true
    }

    let mut consume = |f: Frame, next: Option<&Frame>, failed: &mut Option<RenderError>| {
        if failed.is_some() {
            return;
        }
        let now = f.t;
        let until = next.map(|n| n.t);
        // Drop trail frames too old for any picture, and thin the rest.
        let old = window.frames.partition_point(|w| w.t < now - trail - 1e-9);
        window.frames.drain(..old);
        let n = window.frames.len();
        if n >= 2 && window.frames[n - 1].t - window.frames[n - 2].t < trail * TRAIL_RESOLUTION {
            window.frames.pop();
        }
        window.frames.push(f);
        let fi = window.frames.len() - 1;

        if want.sheet {
            // Earlier frames left these times: this one stands for them
            // unless the next frame does.
            let (here, rest): (Vec<_>, Vec<_>) = sheet_pending
                .iter()
                .partition(|&&(_, t)| until.is_none_or(|u| u > t + 1e-9));
            for &(_, t) in &here {
                let pushed = push_state(&mut window, next, t);
                for w in &window.frames {
                    sheet_frames
                        .entry(w.t.to_bits())
                        .or_insert_with(|| w.clone());
                }
                // The panel's own state, with its groups.
                let own = window.frames.last().cloned();
                if let Some(own) = own {
                    sheet_frames.insert(own.t.to_bits(), own);
                }
                if pushed {
                    window.frames.pop();
                }
            }
            sheet_pending = rest;
        }
        if let Some((g, path)) = gif.as_mut() {
            for _ in 0..gif_times.take(until) {
                let t = gif_times.times[gif_times.next - 1];
                let pushed = push_state(&mut window, next, t);
                let r = g.frame(&window, window.frames.len() - 1);
                if pushed {
                    window.frames.pop();
                }
                if let Err(source) = r {
                    *failed = Some(RenderError::Gif {
                        path: path.clone(),
                        source,
                    });
                    return;
                }
            }
        }
        if replay_at.take(until) > 0 {
            replay.add(&window.frames[fi]);
        }
        if want.plots {
            if seen % plot_stride == 0 || until.is_none() {
                plot.push(&window.frames[fi]);
            }
            seen += 1;
            if plot.len() > MAX_PLOT_POINTS {
                plot.halve();
                plot_stride *= 2;
            }
        }
        if until.is_none() && want.snapshot {
            let snap = snapshot(world, &window, fi, &opts.snapshot);
            let (svg, png) = (p("snapshot.svg"), p("snapshot.png"));
            if let Err(e) = save_svg(&snap, &svg).and_then(|()| save_png(&snap, &png)) {
                *failed = Some(e);
                return;
            }
            files.snapshot_svg = Some(svg);
            files.snapshot_png = Some(png);
        }
        // From now on a trail frame.
        window.frames[fi].groups = Vec::new();
    };

    let mut pending: Option<Frame> = None;
    src.pass(&mut |f: Frame| {
        if let Some(prev) = pending.replace(f) {
            consume(prev, pending.as_ref(), &mut failed);
        }
    })?;
    if let Some(last) = pending.take() {
        consume(last, None, &mut failed);
    }
    if let Some(e) = failed {
        return Err(e);
    }

    let empty = src.frame_count() == 0;
    if want.snapshot && files.snapshot_svg.is_none() {
        // No frames: the world alone.
        let snap = snapshot(world, &header, 0, &opts.snapshot);
        let (svg, png) = (p("snapshot.svg"), p("snapshot.png"));
        save_svg(&snap, &svg)?;
        save_png(&snap, &png)?;
        files.snapshot_svg = Some(svg);
        files.snapshot_png = Some(png);
    }
    if want.sheet {
        let mut rec: Recording = header.clone();
        rec.frames = sheet_frames.into_values().collect();
        rec.frames
            .sort_by(|a, b| a.t.total_cmp(&b.t).then(a.step.cmp(&b.step)));
        if empty {
            sheet_opts.times = opts.sheet.times.clone();
        }
        let sh = sheet(world, &rec, &sheet_opts);
        let (svg, png) = (p("sheet.svg"), p("sheet.png"));
        save_svg(&sh, &svg)?;
        save_png(&sh, &png)?;
        files.sheet_svg = Some(svg);
        files.sheet_png = Some(png);
    }
    if let Some((g, path)) = gif {
        g.finish().map_err(|source| RenderError::Gif {
            path: path.clone(),
            source,
        })?;
        files.gif = Some(path);
    }
    if want.replay {
        let path = p("replay.html");
        let io = |source| RenderError::Io {
            path: path.clone(),
            source,
        };
        let f = std::fs::File::create(&path).map_err(io)?;
        replay
            .write_page(world, &header, &opts.html, std::io::BufWriter::new(f))
            .map_err(io)?;
        files.html = Some(path);
    }
    if want.plots {
        for (stem, scene) in plots_of(&plot, header.agents(), &opts.snapshot.style.names) {
            let svg = p(&format!("{stem}.svg"));
            let png = p(&format!("{stem}.png"));
            save_svg(&scene, &svg)?;
            save_png(&scene, &png)?;
            files.plots.push(svg);
            files.plots.push(png);
        }
    }
    Ok(files)
}
