//! The drawing abstraction: a retained display list in image pixels (y down)
//! that both back ends ([`Scene::to_svg`] and [`Scene::to_pixmap`]) consume,
//! so every figure is described once.

use crate::math::{Aabb, Real, Vec2, v2};

/// An sRGB colour with straight (not premultiplied) alpha.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgba {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
    /// Alpha (255 = opaque).
    pub a: u8,
}

impl Rgba {
    /// Opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self { r, g, b, a: 255 }
    }
    /// The same colour with alpha scaled by `f` (0..1).
    pub fn fade(self, f: f32) -> Self {
        Self {
            a: (self.a as f32 * f.clamp(0.0, 1.0)).round() as u8,
            ..self
        }
    }
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.r, self.g, self.b)
    }
    /// Alpha as 0..1.
    pub fn alpha(self) -> f32 {
        self.a as f32 / 255.0
    }
}

/// Palette used by the figures (also read by tests).
pub mod palette {
    use super::Rgba;
    /// Figure background.
    pub const BACKGROUND: Rgba = Rgba::rgb(255, 255, 255);
    /// Obstacle fill.
    pub const OBSTACLE: Rgba = Rgba::rgb(150, 150, 150);
    /// Obstacle outline.
    pub const OBSTACLE_EDGE: Rgba = Rgba::rgb(90, 90, 90);
    /// World boundary frame.
    pub const FRAME: Rgba = Rgba::rgb(60, 60, 60);
    /// Goal circles.
    pub const GOAL: Rgba = Rgba::rgb(40, 150, 60);
    /// Formation boundary.
    pub const BOUNDARY: Rgba = Rgba::rgb(30, 60, 200);
    /// Control nodes.
    pub const NODE: Rgba = Rgba::rgb(20, 20, 20);
    /// Guidance route.
    pub const ROUTE: Rgba = Rgba::rgb(230, 120, 0);
    /// Free sensor rays.
    pub const SENSOR: Rgba = Rgba::rgb(110, 170, 110);
    /// Blocked sensor rays.
    pub const SENSOR_BLOCKED: Rgba = Rgba::rgb(220, 30, 30);
    /// Reference points.
    pub const REF: Rgba = Rgba::rgb(170, 60, 170);
    /// Body of a moving agent of the first group (`GROUPS[0]`).
    pub const AGENT: Rgba = GROUPS[0];
    /// Ring around an agent outside its boundary.
    pub const AGENT_OUTSIDE: Rgba = Rgba::rgb(220, 30, 30);
    /// Opacity of an arrived agent's body (its group's colour, faded).
    pub const ARRIVED_ALPHA: f32 = 0.4;
    /// Group colours: `output::palette::GROUPS` (Okabe–Ito, the one
    /// definition shared with the replay page and `run.mcap`); group `k`
    /// gets `GROUPS[k % 8]`.
    pub const GROUPS: [Rgba; 8] = {
        let c = crate::output::palette::GROUPS;
        let mut out = [Rgba::rgb(0, 0, 0); 8];
        let mut k = 0;
        while k < 8 {
            out[k] = Rgba::rgb(c[k][0], c[k][1], c[k][2]);
            k += 1;
        }
        out
    };
    /// Outline and heading tick of bodies.
    pub const AGENT_EDGE: Rgba = Rgba::rgb(10, 20, 50);
    /// Trails (of the first group; each group's trail is its colour).
    pub const TRAIL: Rgba = GROUPS[0];
    /// Text and axes.
    pub const INK: Rgba = Rgba::rgb(20, 20, 20);
    /// Grid lines of plots.
    pub const GRID: Rgba = Rgba::rgb(225, 225, 225);
    /// Series colours of plots and bars: the group colours.
    pub const SERIES: [Rgba; 8] = GROUPS;

    /// Colour of group `g`.
    pub fn group(g: usize) -> Rgba {
        GROUPS[g % GROUPS.len()]
    }
}

/// Stroke style.
#[derive(Clone, Debug, PartialEq)]
pub struct Stroke {
    /// Colour.
    pub color: Rgba,
    /// Width, px.
    pub width: f32,
    /// Dash pattern (on, off, ...), px; `None` for solid.
    pub dash: Option<Vec<f32>>,
    /// Round caps and joins (else butt/miter).
    pub round: bool,
}

impl Stroke {
    /// Solid stroke with round caps.
    pub fn solid(color: Rgba, width: f32) -> Self {
        Self {
            color,
            width,
            dash: None,
            round: true,
        }
    }
    /// Dashed stroke.
    pub fn dashed(color: Rgba, width: f32, dash: &[f32]) -> Self {
        Self {
            color,
            width,
            dash: Some(dash.to_vec()),
            round: false,
        }
    }
    /// Dotted stroke (round dots `width` apart by `gap`).
    pub fn dotted(color: Rgba, width: f32, gap: f32) -> Self {
        Self {
            color,
            width,
            dash: Some(vec![0.01, gap]),
            round: true,
        }
    }
}

/// Fill and/or stroke of a shape.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Style {
    /// Fill colour.
    pub fill: Option<Rgba>,
    /// Outline.
    pub stroke: Option<Stroke>,
}

impl Style {
    /// Fill only.
    pub fn fill(c: Rgba) -> Self {
        Self {
            fill: Some(c),
            stroke: None,
        }
    }
    /// Stroke only.
    pub fn stroke(s: Stroke) -> Self {
        Self {
            fill: None,
            stroke: Some(s),
        }
    }
    /// Fill and stroke.
    pub fn both(c: Rgba, s: Stroke) -> Self {
        Self {
            fill: Some(c),
            stroke: Some(s),
        }
    }
}

/// Horizontal text anchor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// Text starts at the point.
    Start,
    /// Text is centred on the point.
    Middle,
    /// Text ends at the point.
    End,
}

/// A point in image pixels (y down).
pub type Px = (f32, f32);

/// One drawable item, in image pixels.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// A named group (SVG `<g id class>`), optionally clipped to a rectangle.
    Group {
        /// SVG id (empty for none).
        id: String,
        /// SVG class (empty for none).
        class: String,
        /// Clip rectangle (x, y, w, h), px.
        clip: Option<[f32; 4]>,
        /// Children.
        items: Vec<Item>,
    },
    /// A polyline or polygon.
    Path {
        /// Vertices.
        pts: Vec<Px>,
        /// Whether the last point joins the first.
        closed: bool,
        /// Style.
        style: Style,
    },
    /// A rotated ellipse (a circle when rx == ry).
    Ellipse {
        /// Centre.
        c: Px,
        /// Semi-axis along `rot`.
        rx: f32,
        /// Semi-axis across `rot`.
        ry: f32,
        /// Rotation clockwise on screen, degrees (SVG convention).
        rot_deg: f32,
        /// Style.
        style: Style,
    },
    /// An axis-aligned rectangle.
    Rect {
        /// x, y, w, h.
        r: [f32; 4],
        /// Style.
        style: Style,
    },
    /// A single line of text; `pos` is on the baseline.
    Text {
        /// Baseline anchor point.
        pos: Px,
        /// Cap height-ish size (font size), px.
        size: f32,
        /// Anchor.
        anchor: Anchor,
        /// Colour.
        color: Rgba,
        /// Rotation, degrees clockwise (−90 for y-axis labels).
        rot_deg: f32,
        /// The text.
        text: String,
    },
}

impl Item {
    /// A named group.
    pub fn group(id: &str, class: &str, items: Vec<Item>) -> Self {
        Item::Group {
            id: id.into(),
            class: class.into(),
            clip: None,
            items,
        }
    }
    /// A straight segment.
    pub fn line(a: Px, b: Px, s: Stroke) -> Self {
        Item::Path {
            pts: vec![a, b],
            closed: false,
            style: Style::stroke(s),
        }
    }
    /// An open polyline.
    pub fn polyline(pts: Vec<Px>, s: Stroke) -> Self {
        Item::Path {
            pts,
            closed: false,
            style: Style::stroke(s),
        }
    }
    /// A closed polygon.
    pub fn polygon(pts: Vec<Px>, style: Style) -> Self {
        Item::Path {
            pts,
            closed: true,
            style,
        }
    }
    /// A circle.
    pub fn circle(c: Px, r: f32, style: Style) -> Self {
        Item::Ellipse {
            c,
            rx: r,
            ry: r,
            rot_deg: 0.0,
            style,
        }
    }
    /// Horizontal text.
    pub fn text(pos: Px, size: f32, anchor: Anchor, color: Rgba, text: impl Into<String>) -> Self {
        Item::Text {
            pos,
            size,
            anchor,
            color,
            rot_deg: 0.0,
            text: text.into(),
        }
    }
}

/// A figure: a canvas size, a background and a display list.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Background colour (`None` for transparent).
    pub background: Option<Rgba>,
    /// Items in painter's order.
    pub items: Vec<Item>,
}

impl Scene {
    /// An empty scene on a white background.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            background: Some(palette::BACKGROUND),
            items: Vec::new(),
        }
    }
    /// Appends an item.
    pub fn push(&mut self, item: Item) {
        self.items.push(item);
    }
}

/// World → image transform: uniform scale, y flipped (world y up, image y
/// down), a world region fitted into a pixel rectangle with margins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Pixels per metre.
    pub scale: Real,
    /// Pixel x of world x = `region.min.x`.
    pub ox: Real,
    /// Pixel y of world y = `region.max.y`.
    pub oy: Real,
    /// The world region shown.
    pub region: Aabb,
}

impl View {
    /// Fits `region` into the pixel rectangle `rect` = (x, y, w, h) leaving
    /// `margin` px on every side, centred, aspect preserved.
    pub fn fit(region: Aabb, rect: [f32; 4], margin: f32) -> Self {
        let [x, y, w, h] = rect.map(|v| v as Real);
        let m = margin as Real;
        let size = region.max - region.min;
        let sx = (w - 2.0 * m).max(1.0) / size.x.max(1e-9);
        let sy = (h - 2.0 * m).max(1.0) / size.y.max(1e-9);
        let scale = sx.min(sy);
        let ox = x + (w - size.x * scale) * 0.5;
        let oy = y + (h - size.y * scale) * 0.5;
        Self {
            scale,
            ox,
            oy,
            region,
        }
    }
    /// World point → pixel.
    pub fn px(&self, p: Vec2) -> Px {
        (
            (self.ox + (p.x - self.region.min.x) * self.scale) as f32,
            (self.oy + (self.region.max.y - p.y) * self.scale) as f32,
        )
    }
    /// Pixel → world point.
    pub fn world(&self, q: Px) -> Vec2 {
        v2(
            self.region.min.x + (q.0 as Real - self.ox) / self.scale,
            self.region.max.y - (q.1 as Real - self.oy) / self.scale,
        )
    }
    /// World length → pixels.
    pub fn len(&self, l: Real) -> f32 {
        (l * self.scale) as f32
    }
    /// Pixel rectangle (x, y, w, h) covered by the region.
    pub fn rect(&self) -> [f32; 4] {
        let size = self.region.max - self.region.min;
        [
            self.ox as f32,
            self.oy as f32,
            (size.x * self.scale) as f32,
            (size.y * self.scale) as f32,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_round_trips_and_flips_y() {
        let r = Aabb::from_corners(v2(0.0, 0.0), v2(4.0, 2.0));
        let v = View::fit(r, [0.0, 0.0, 420.0, 220.0], 10.0);
        assert!((v.scale - 100.0).abs() < 1e-9);
        assert_eq!(v.px(v2(0.0, 2.0)), (10.0, 10.0));
        assert_eq!(v.px(v2(4.0, 0.0)), (410.0, 210.0));
        let p = v2(1.3, 0.7);
        assert!((v.world(v.px(p)) - p).length() < 1e-4);
    }
}
