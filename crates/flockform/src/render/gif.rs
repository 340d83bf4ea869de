//! Animated GIF of a whole run, with a small popularity quantiser: the
//! figures are flat colours plus anti-aliased edges, so the 255 most
//! common 15-bit colours of a frame cover it well.

use super::scene::{Anchor, Item, Scene, View, palette};
use super::snapshot::{
    FrameStyle, dynamic_items, fitted_height, frame_at, region_of, static_items,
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
    /// Drawing style (the label layer draws the time stamp).
    pub style: FrameStyle,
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
        }
    }
}

/// A GIF writing failure.
#[derive(Debug, thiserror::Error)]
#[error("GIF encoding failed: {0}")]
pub struct GifError(#[from] ::gif::EncodingError);

/// Simulated times of the animation frames.
pub fn gif_times(rec: &Recording, opts: &GifOptions) -> Vec<Real> {
    let (Some(a), Some(b)) = (rec.frames.first(), rec.frames.last()) else {
        return vec![];
    };
    let dur = (b.t - a.t).max(0.0);
    let fps = opts.fps.max(0.1) as Real;
    let max = opts.max_frames.max(1);
    let mut speed = opts.speed.unwrap_or(1.0).max(1e-6);
    if opts.speed.is_none() && dur / speed * fps + 1.0 > max as Real {
        speed = dur * fps / (max - 1).max(1) as Real;
    }
    let step = speed / fps;
    let n = ((dur / step + 1e-6).floor() as usize + 1).min(max);
    let mut ts: Vec<Real> = (0..n).map(|k| a.t + k as Real * step).collect();
    if ts.last().is_some_and(|&t| t < b.t - 1e-9) && ts.len() < max {
        ts.push(b.t);
    }
    ts
}

/// Smallest and largest GIF side, px (larger requests are clamped here;
/// the CLI refuses them).
pub const GIF_SIDE: (u32, u32) = (16, 4096);

/// Size of the animation, px.
pub fn gif_size(world: &World, opts: &GifOptions) -> (u16, u16) {
    let region = region_of(world, &opts.style);
    let w = opts.width.clamp(GIF_SIDE.0, GIF_SIDE.1);
    let h = opts
        .height
        .unwrap_or_else(|| fitted_height(region, w, opts.style.margin))
        .clamp(GIF_SIDE.0, GIF_SIDE.1);
    (w as u16, h as u16)
}

/// Writes the animated GIF of the run to `out`; returns the frame count.
pub fn write_gif<W: Write>(
    world: &World,
    rec: &Recording,
    opts: &GifOptions,
    out: W,
) -> Result<usize, GifError> {
    let (w, h) = gif_size(world, opts);
    let region = region_of(world, &opts.style);
    let view = View::fit(region, [0.0, 0.0, w as f32, h as f32], opts.style.margin);
    let ui = (w as f32 / 900.0).clamp(0.45, 2.5);
    let mut bg = Scene::new(w as u32, h as u32);
    let clip = Some([0.0, 0.0, w as f32, h as f32]);
    bg.items = vec![Item::Group {
        id: String::new(),
        class: String::new(),
        clip,
        items: static_items(world, rec, &view, &opts.style.layers, ui),
    }];
    let background = bg.to_pixmap();
    let mut enc = ::gif::Encoder::new(out, w, h, &[])?;
    enc.set_repeat(::gif::Repeat::Infinite)?;
    let delay = (100.0 / opts.fps.max(0.1)).round().max(2.0) as u16;
    let times = gif_times(rec, opts);
    let mut q = Quantiser::new();
    for &t in &times {
        let fi = frame_at(rec, t);
        let mut s = Scene::new(w as u32, h as u32);
        let items = dynamic_items(rec, fi, &view, &opts.style, ui);
        s.items = if opts.style.region.is_some() {
            vec![Item::Group {
                id: String::new(),
                class: String::new(),
                clip,
                items,
            }]
        } else {
            items
        };
        if opts.style.layers.label {
            let size = (14.0 * ui).max(11.0);
            let txt = format!("t = {:.1} s", rec.frames[fi].t);
            s.push(Item::Rect {
                r: [4.0, 4.0, size * 0.62 * txt.len() as f32 + 8.0, size * 1.35],
                style: super::scene::Style::fill(palette::BACKGROUND.fade(0.85)),
            });
            s.push(Item::text(
                (8.0, 4.0 + size * 1.05),
                size,
                Anchor::Start,
                palette::INK,
                txt,
            ));
        }
        let mut pm = background.clone();
        s.draw_onto(&mut pm);
        let (pal, idx) = q.quantise(&pm);
        let mut f = ::gif::Frame::from_palette_pixels(w, h, idx, pal, None);
        f.delay = delay;
        enc.write_frame(&f)?;
    }
    let mut w = enc.into_inner()?;
    w.flush().map_err(::gif::EncodingError::from)?;
    Ok(times.len())
}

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

    /// Palette (≤ 256 RGB triples) and per-pixel indices of an opaque pixmap.
    fn quantise(&mut self, pm: &Pixmap) -> (Vec<u8>, Vec<u8>) {
        self.count.iter_mut().for_each(|c| *c = 0);
        self.sum.iter_mut().for_each(|s| *s = [0; 3]);
        self.map.iter_mut().for_each(|m| *m = UNMAPPED);
        let px = pm.pixels();
        let rgb = |p: &tiny_skia::PremultipliedColorU8| {
            // Opaque background: premultiplied == straight.
            let c = p.demultiply();
            [c.red(), c.green(), c.blue()]
        };
        let bin = |c: [u8; 3]| {
            ((c[0] as usize >> 3) << 10) | ((c[1] as usize >> 3) << 5) | (c[2] as usize >> 3)
        };
        for p in px {
            let c = rgb(p);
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
        let keep = used.len().min(256);
        let mut pal = Vec::with_capacity(keep * 3);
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
        let idx = px.iter().map(|p| self.map[bin(rgb(p))] as u8).collect();
        (pal, idx)
    }
}
