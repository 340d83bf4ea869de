//! Animated GIF of a whole run, with a small popularity quantiser: the
//! figures are flat colours plus anti-aliased edges, so the 255 most
//! common 15-bit colours of a frame cover it well. Frames are encoded one
//! at a time ([`GifStream`]) and, after the first, only the rectangle that
//! changed, so a run's GIF costs one frame of memory and little disk.

use super::scene::{Anchor, Item, Scene, View, palette};
use super::snapshot::{
    FrameStyle, dynamic_items, fitted_height, footer, footer_height, frame_at, region_of,
    static_items,
};
use crate::math::Real;
use crate::sim::record::Recording;
use crate::world::World;
use std::io::Write;
use tiny_skia::Pixmap;

/// Options of [`write_gif`].
#[derive(Clone, Debug, PartialEq)]
pub struct GifOptions {
    /// Frames per second of the animation.
    pub fps: f32,
    /// Width, px. Default 640; clamped to [`GIF_SIDE`].
    pub width: u32,
    /// Height, px (`None`: from the region's aspect ratio).
    pub height: Option<u32>,
    /// Simulated seconds per second of animation (`None`: real time, sped
    /// up when needed to stay within `max_frames`).
    pub speed: Option<Real>,
    /// Upper bound on the number of frames.
    pub max_frames: usize,
    /// Drawing style (the label layer draws the time stamp; the obstacle
    /// layer the footer with the scale bar and the group legend).
    pub style: FrameStyle,
    /// Title in the band above the scene (scenario, method, seed);
    /// `None` for none.
    pub title: Option<String>,
}

impl Default for GifOptions {
    fn default() -> Self {
        Self {
            fps: 12.0,
            width: 640,
            height: None,
            speed: None,
            max_frames: 300,
            style: FrameStyle::default(),
            title: None,
        }
    }
}

/// A GIF writing failure.
#[derive(Debug, thiserror::Error)]
#[error("GIF encoding failed: {0}")]
pub struct GifError(#[from] ::gif::EncodingError);

/// Simulated times of the animation frames.
pub fn gif_times(rec: &Recording, opts: &GifOptions) -> Vec<Real> {
    match (rec.frames.first(), rec.frames.last()) {
        (Some(a), Some(b)) => gif_times_over((a.t, b.t), opts),
        _ => vec![],
    }
}

/// Simulated times of the animation frames of a run whose frames span
/// `(first, last)`, s: real time at `fps`, sped up when needed to stay
/// within `max_frames`, and the last frame.
pub fn gif_times_over((t0, t1): (Real, Real), opts: &GifOptions) -> Vec<Real> {
    let dur = (t1 - t0).max(0.0);
    let fps = opts.fps.max(0.1) as Real;
    let max = opts.max_frames.max(1);
    let mut speed = opts.speed.unwrap_or(1.0).max(1e-6);
    if opts.speed.is_none() && dur / speed * fps + 1.0 > max as Real {
        speed = dur * fps / (max - 1).max(1) as Real;
    }
    let step = speed / fps;
    let n = ((dur / step + 1e-6).floor() as usize + 1).min(max);
    let mut ts: Vec<Real> = (0..n).map(|k| t0 + k as Real * step).collect();
    if ts.last().is_some_and(|&t| t < t1 - 1e-9) && ts.len() < max {
        ts.push(t1);
    }
    ts
}

/// Smallest and largest GIF side, px (larger requests are clamped here;
/// the CLI refuses them).
pub const GIF_SIDE: (u32, u32) = (16, 4096);

/// Size of the animation, px: the scene plus the bands above (title,
/// time) and below it (scale bar, legend).
pub fn gif_size(world: &World, opts: &GifOptions) -> (u16, u16) {
    let region = region_of(world, &opts.style);
    let w = opts.width.clamp(GIF_SIDE.0, GIF_SIDE.1);
    let (top, foot) = bands(opts, gif_ui(w as u16));
    let h = opts
        .height
        .unwrap_or_else(|| fitted_height(region, w, opts.style.margin) + (top + foot) as u32)
        .clamp(GIF_SIDE.0, GIF_SIDE.1);
    (w as u16, h as u16)
}

/// Where the animation draws the world: the scene between the band above
/// (title, time) and the band below (scale bar, legend).
pub fn gif_view(world: &World, opts: &GifOptions) -> View {
    let (w, h) = gif_size(world, opts);
    let (top, foot) = bands(opts, gif_ui(w));
    let scene_h = (h as f32 - top - foot).max(1.0);
    View::fit(
        region_of(world, &opts.style),
        [0.0, top, w as f32, scene_h],
        opts.style.margin,
    )
}

fn gif_ui(w: u16) -> f32 {
    (w as f32 / 900.0).clamp(0.45, 2.5)
}

/// Heights of the band above the scene (title and time) and below it
/// (scale bar and legend), px.
fn bands(opts: &GifOptions, ui: f32) -> (f32, f32) {
    let top = if opts.style.layers.label || opts.title.is_some() {
        label_size(ui) * 1.6
    } else {
        0.0
    };
    let foot = if opts.style.layers.obstacles {
        footer_height(ui).max(16.0)
    } else {
        0.0
    };
    (top.round(), foot)
}

fn label_size(ui: f32) -> f32 {
    (14.0 * ui).max(11.0)
}

/// Writes the animated GIF of the run to `out`; returns the frame count.
pub fn write_gif<W: Write>(
    world: &World,
    rec: &Recording,
    opts: &GifOptions,
    out: W,
) -> Result<usize, GifError> {
    let mut g = GifStream::new(world, rec, opts, out)?;
    if let Some(last) = rec.frames.last() {
        g = g.with_end(last.t);
    }
    for t in gif_times(rec, opts) {
        g.frame(rec, frame_at(rec, t))?;
    }
    g.finish()
}

/// An animated GIF written one frame at a time, so a run's frames need
/// not be held together. After the first, each frame stores only the
/// rectangle that changed, its unchanged pixels transparent.
pub struct GifStream<W: Write> {
    enc: ::gif::Encoder<W>,
    opts: GifOptions,
    view: View,
    ui: f32,
    size: (u16, u16),
    background: Pixmap,
    /// The last frame drawn (what a viewer shows now, before quantising).
    shown: Option<Pixmap>,
    delay: u16,
    q: Quantiser,
    frames: usize,
    /// The run's last time, s, for the stamp `t = … / total s`.
    end: Option<Real>,
    top: f32,
}

impl<W: Write> GifStream<W> {
    /// Starts an animation of `world` (its static layers from `header`:
    /// goals) with `opts`.
    pub fn new(
        world: &World,
        header: &Recording,
        opts: &GifOptions,
        out: W,
    ) -> Result<Self, GifError> {
        let (w, h) = gif_size(world, opts);
        let ui = gif_ui(w);
        let (top, foot) = bands(opts, ui);
        let scene_h = (h as f32 - top - foot).max(1.0);
        let view = gif_view(world, opts);
        let mut bg = Scene::new(w as u32, h as u32);
        bg.items = vec![Item::Group {
            id: String::new(),
            class: String::new(),
            clip: Some([0.0, top, w as f32, scene_h]),
            items: static_items(world, header, &view, &opts.style.layers, ui),
        }];
        if let Some(title) = &opts.title {
            bg.push(Item::text(
                (8.0, top * 0.7),
                label_size(ui),
                Anchor::Start,
                palette::INK,
                title.clone(),
            ));
        }
        if foot > 0.0 {
            let groups = header.group_infos().len();
            bg.push(footer(
                &view,
                [0.0, h as f32 - foot, w as f32, foot],
                &opts.style.names,
                groups,
                false,
                ui,
            ));
        }
        let background = bg.to_pixmap();
        let mut enc = ::gif::Encoder::new(out, w, h, &[])?;
        enc.set_repeat(::gif::Repeat::Infinite)?;
        Ok(Self {
            enc,
            opts: opts.clone(),
            view,
            ui,
            size: (w, h),
            background,
            shown: None,
            delay: (100.0 / opts.fps.max(0.1)).round().max(2.0) as u16,
            q: Quantiser::new(),
            frames: 0,
            end: None,
            top,
        })
    }

    /// The stamp of every frame reads `t = … / end s` (the run's last
    /// time, s).
    pub fn with_end(mut self, end: Real) -> Self {
        self.end = Some(end);
        self
    }

    /// Draws frame `fi` of `rec` (with the trails the frames before it in
    /// `rec` give) as the next animation frame.
    pub fn frame(&mut self, rec: &Recording, fi: usize) -> Result<(), GifError> {
        let (w, h) = self.size;
        let (ui, opts) = (self.ui, &self.opts);
        let foot = bands(opts, ui).1;
        // Only the scene between the bands: nothing drawn over them.
        let clip = Some([0.0, self.top, w as f32, h as f32 - self.top - foot]);
        let mut s = Scene::new(w as u32, h as u32);
        let items = dynamic_items(rec, fi, &self.view, &opts.style, ui);
        s.items = vec![Item::Group {
            id: String::new(),
            class: String::new(),
            clip,
            items,
        }];
        if opts.style.layers.label
            && let Some(f) = rec.frames.get(fi)
        {
            let txt = match self.end {
                Some(end) => format!("t = {:.1} / {end:.1} s", f.t),
                None => format!("t = {:.1} s", f.t),
            };
            s.push(Item::text(
                (w as f32 - 8.0, self.top * 0.7),
                label_size(ui),
                Anchor::End,
                palette::INK,
                txt,
            ));
        }
        let mut pm = self.background.clone();
        s.draw_onto(&mut pm);
        let f = match &self.shown {
            None => {
                let (pal, idx) = self.q.quantise(&pm, [0, 0, w as u32, h as u32], None);
                ::gif::Frame::from_palette_pixels(w, h, idx, pal, None)
            }
            Some(prev) => match changed_rect(prev, &pm) {
                // Nothing moved: one transparent pixel keeps the timing.
                None => {
                    let mut f =
                        ::gif::Frame::from_palette_pixels(1, 1, vec![0], vec![0; 3], Some(0));
                    f.dispose = ::gif::DisposalMethod::Keep;
                    f
                }
                Some(r) => {
                    let (pal, idx) = self.q.quantise(&pm, r, Some(prev));
                    let mut f = ::gif::Frame::from_palette_pixels(
                        r[2] as u16,
                        r[3] as u16,
                        idx,
                        pal,
                        Some(TRANSPARENT),
                    );
                    f.left = r[0] as u16;
                    f.top = r[1] as u16;
                    f
                }
            },
        };
        let mut f = f;
        f.delay = self.delay;
        f.dispose = ::gif::DisposalMethod::Keep;
        self.enc.write_frame(&f)?;
        self.shown = Some(pm);
        self.frames += 1;
        Ok(())
    }

    /// Ends the animation; returns the frame count.
    pub fn finish(self) -> Result<usize, GifError> {
        let mut w = self.enc.into_inner()?;
        w.flush().map_err(::gif::EncodingError::from)?;
        Ok(self.frames)
    }
}

/// The smallest rectangle `[x, y, w, h]` holding every pixel that differs
/// between `a` and `b` (same size), or `None` when none does.
fn changed_rect(a: &Pixmap, b: &Pixmap) -> Option<[u32; 4]> {
    let w = a.width() as usize;
    let (pa, pb) = (a.pixels(), b.pixels());
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (y, (ra, rb)) in pa.chunks_exact(w).zip(pb.chunks_exact(w)).enumerate() {
        if ra == rb {
            continue;
        }
        let first = ra.iter().zip(rb).position(|(p, q)| p != q).unwrap_or(0);
        let last = w
            - 1
            - ra.iter()
                .rev()
                .zip(rb.iter().rev())
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(y);
        y1 = y;
    }
    (x0 != usize::MAX).then(|| {
        [
            x0 as u32,
            y0 as u32,
            (x1 - x0 + 1) as u32,
            (y1 - y0 + 1) as u32,
        ]
    })
}

/// Palette index of transparent pixels in frames after the first.
const TRANSPARENT: u8 = 255;

/// Popularity quantiser over 15-bit colour bins (reused between frames).
struct Quantiser {
    count: Vec<u32>,
    sum: Vec<[u32; 3]>,
    map: Vec<u16>,
}

const UNMAPPED: u16 = u16::MAX;

impl Quantiser {
    fn new() -> Self {
        Self {
            count: vec![0; 1 << 15],
            sum: vec![[0; 3]; 1 << 15],
            map: vec![UNMAPPED; 1 << 15],
        }
    }

    /// Palette (≤ 256 RGB triples) and per-pixel indices of the rectangle
    /// `r` (x, y, w, h) of an opaque pixmap. With `prev`, pixels equal to
    /// `prev`'s get [`TRANSPARENT`] and the palette holds at most 255 colours.
    fn quantise(&mut self, pm: &Pixmap, r: [u32; 4], prev: Option<&Pixmap>) -> (Vec<u8>, Vec<u8>) {
        self.count.iter_mut().for_each(|c| *c = 0);
        self.sum.iter_mut().for_each(|s| *s = [0; 3]);
        self.map.iter_mut().for_each(|m| *m = UNMAPPED);
        let stride = pm.width() as usize;
        let px = pm.pixels();
        let old = prev.map(|p| p.pixels());
        let [x0, y0, w, h] = r.map(|v| v as usize);
        let rows = || (y0..y0 + h).map(move |y| y * stride + x0..y * stride + x0 + w);
        let same = |i: usize| old.is_some_and(|o| o[i] == px[i]);
        let rgb = |p: &tiny_skia::PremultipliedColorU8| {
            // Opaque background: premultiplied == straight.
            let c = p.demultiply();
            [c.red(), c.green(), c.blue()]
        };
        let bin = |c: [u8; 3]| {
            ((c[0] as usize >> 3) << 10) | ((c[1] as usize >> 3) << 5) | (c[2] as usize >> 3)
        };
        for i in rows().flatten() {
            if same(i) {
                continue;
            }
            let c = rgb(&px[i]);
            let b = bin(c);
            self.count[b] += 1;
            let s = &mut self.sum[b];
            s[0] += c[0] as u32;
            s[1] += c[1] as u32;
            s[2] += c[2] as u32;
        }
        let mut used: Vec<usize> = (0..self.count.len())
            .filter(|&b| self.count[b] > 0)
            .collect();
        used.sort_unstable_by(|&a, &b| self.count[b].cmp(&self.count[a]).then(a.cmp(&b)));
        let slots = if prev.is_some() { 255 } else { 256 };
        let keep = used.len().min(slots);
        let mut pal = Vec::with_capacity(256 * 3);
        for (i, &b) in used[..keep].iter().enumerate() {
            let n = self.count[b];
            let s = self.sum[b];
            pal.extend([(s[0] / n) as u8, (s[1] / n) as u8, (s[2] / n) as u8]);
            self.map[b] = i as u16;
        }
        for &b in &used[keep..] {
            let n = self.count[b];
            let s = self.sum[b];
            let c = [(s[0] / n) as i32, (s[1] / n) as i32, (s[2] / n) as i32];
            let mut best = (i32::MAX, 0u16);
            for i in 0..keep {
                let d: i32 = (0..3).map(|k| (pal[i * 3 + k] as i32 - c[k]).pow(2)).sum();
                if d < best.0 {
                    best = (d, i as u16);
                }
            }
            self.map[b] = best.1;
        }
        if prev.is_some() {
            // Pad to 256 entries so the transparent index exists.
            pal.resize(256 * 3, 0);
        }
        let idx = rows()
            .flatten()
            .map(|i| {
                if same(i) {
                    TRANSPARENT
                } else {
                    self.map[bin(rgb(&px[i]))] as u8
                }
            })
            .collect();
        (pal, idx)
    }
}
