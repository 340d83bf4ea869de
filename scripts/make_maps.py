#!/usr/bin/env python3
"""Writes the example ROS occupancy-grid maps of scenarios/maps/.

Standard library only; deterministic (the hall's clutter comes from a
fixed seed). Run from the repository root:

    python3 scripts/make_maps.py

Each map is a map_server YAML file plus its image (black = occupied,
white = free, grey 205 = unknown, as map_server saves maps), and a
scenario file that runs it. s-bend also gets s-bend-polygons.toml: the
same walls as polygon obstacles, for comparing the grid world's speed
with a polygon world of the same extent (`flockform bench`).
"""

import random
import struct
import zlib
from pathlib import Path

OUT = Path(__file__).resolve().parent.parent / "scenarios" / "maps"
FREE, OCC, UNKNOWN = 254, 0, 205


class Grid:
    """A map: `res` m cells, origin at the lower-left corner (m)."""

    def __init__(self, width_m, height_m, res, origin, fill=FREE):
        self.res = res
        self.origin = origin
        self.w = round(width_m / res)
        self.h = round(height_m / res)
        # rows[0] is the bottom row (y up); images are written top row first.
        self.rows = [[fill] * self.w for _ in range(self.h)]

    def rect(self, x0, y0, x1, y1, v=OCC):
        """Fills the cells whose centres lie in [x0, x1] x [y0, y1] (m, world)."""
        ox, oy = self.origin
        for j in range(self.h):
            cy = oy + (j + 0.5) * self.res
            if y0 <= cy <= y1:
                row = self.rows[j]
                for i in range(self.w):
                    cx = ox + (i + 0.5) * self.res
                    if x0 <= cx <= x1:
                        row[i] = v

    def disc(self, x, y, r, v=OCC):
        ox, oy = self.origin
        for j in range(self.h):
            cy = oy + (j + 0.5) * self.res
            if abs(cy - y) <= r:
                row = self.rows[j]
                for i in range(self.w):
                    cx = ox + (i + 0.5) * self.res
                    if (cx - x) ** 2 + (cy - y) ** 2 <= r * r:
                        row[i] = v

    def border_rects(self, t):
        """The four walls of thickness t (m) around the map's edge, as
        (x0, y0, x1, y1) in metres."""
        ox, oy = self.origin
        x1, y1 = ox + self.w * self.res, oy + self.h * self.res
        return [
            (ox, oy, x1, oy + t),
            (ox, y1 - t, x1, y1),
            (ox, oy, ox + t, y1),
            (x1 - t, oy, x1, y1),
        ]

    def border(self, t):
        """Walls of thickness t (m) around the map's edge."""
        for r in self.border_rects(t):
            self.rect(*r)

    def top_down(self):
        return [bytes(r) for r in reversed(self.rows)]


def write_pgm(path, g):
    with open(path, "wb") as f:
        f.write(b"P5\n# made by scripts/make_maps.py\n%d %d\n255\n" % (g.w, g.h))
        for r in g.top_down():
            f.write(r)


def write_png(path, g):
    def chunk(kind, data):
        c = struct.pack(">I", len(data)) + kind + data
        return c + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    raw = b"".join(b"\x00" + r for r in g.top_down())
    png = b"\x89PNG\r\n\x1a\n"
    png += chunk(b"IHDR", struct.pack(">IIBBBBB", g.w, g.h, 8, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9))
    png += chunk(b"IEND", b"")
    path.write_bytes(png)


def write_yaml(path, image, g):
    path.write_text(
        f"# made by scripts/make_maps.py\n"
        f"image: {image}\n"
        f"mode: trinary\n"
        f"resolution: {g.res}\n"
        f"origin: [{g.origin[0]}, {g.origin[1]}, 0.0]\n"
        f"negate: 0\n"
        f"occupied_thresh: 0.65\n"
        f"free_thresh: 0.196\n"
    )


def write_scenario(path, name, description, yaml, start, goal, time_limit):
    path.write_text(
        f"# {description}\n"
        f"# made by scripts/make_maps.py\n"
        f'name = "{name}"\n'
        f'description = "{description}"\n'
        f"time_limit = {time_limit}\n\n"
        f"[world]\n"
        f'map = "{yaml}"\n\n'
        f"[start]\nposition = [{start[0]}, {start[1]}]\nheading_deg = {start[2]}\n\n"
        f"[goal]\nposition = [{goal[0]}, {goal[1]}]\nheading_deg = {goal[2]}\n"
    )


def ship(g, name, image_kind, description, start, goal, time_limit):
    """Writes map `name`: its image (`pgm` or `png`), YAML and scenario file."""
    image = f"{name}.{image_kind}"
    (write_pgm if image_kind == "pgm" else write_png)(OUT / image, g)
    write_yaml(OUT / f"{name}.yaml", image, g)
    write_scenario(
        OUT / f"{name}.toml", name, description, f"{name}.yaml", start, goal, time_limit
    )


def s_bend():
    """Two 2.6 m lanes and a 4.2 m one, joined by two 180-degree turns
    around 0.4 m walls (the last lane wide so the formation meets its goal
    layout unsqueezed)."""
    lane, top, wall, t = 2.6, 4.2, 0.4, 0.25
    width = 14.0
    height = 2 * t + 2 * lane + top + 2 * wall
    g = Grid(width, height, 0.05, (-1.0, -0.5))
    g.border(t)
    ox, oy = g.origin
    walls = []
    y = oy + t + lane
    # Lower wall open at the right end, upper wall open at the left end.
    walls.append((ox, y, ox + width - 3.0, y + wall))
    y += wall + lane
    walls.append((ox + 3.0, y, ox + width, y + wall))
    for w in walls:
        g.rect(*w)
    start = (round(ox + 1.8, 3), round(oy + t + lane / 2, 3), 0.0)
    goal = (round(ox + width - 2.5, 3), round(oy + height - t - top / 2, 3), 0.0)
    ship(
        g,
        "s-bend",
        "pgm",
        "an S-bend: 2.6, 2.6 and 4.2 m lanes joined by two 180-degree turns (a PGM map)",
        start,
        goal,
        900.0,
    )
    # The same scene as polygons: every wall and the border as rectangles
    # of the same cells (cell-exact: edges on the cell boundaries).
    x1, y1 = ox + g.w * g.res, oy + g.h * g.res
    rects = g.border_rects(t) + walls
    obst = "".join(
        f'\n[[world.obstacles]]\nkind = "polygon"\n'
        f"points = [[{a:.2f}, {b:.2f}], [{c:.2f}, {b:.2f}], [{c:.2f}, {d:.2f}], [{a:.2f}, {d:.2f}]]\n"
        for a, b, c, d in rects
    )
    (OUT / "s-bend-polygons.toml").write_text(
        "# s-bend.toml's walls as polygon obstacles (same extent, same cells),\n"
        "# to compare a grid world's speed with a polygon world's.\n"
        "# made by scripts/make_maps.py\n"
        'name = "s-bend-polygons"\n'
        "time_limit = 900.0\n\n"
        f"[world]\nmin = [{ox}, {oy}]\nmax = [{x1:.2f}, {y1:.2f}]\n{obst}\n"
        f"[start]\nposition = [{start[0]}, {start[1]}]\nheading_deg = {start[2]}\n\n"
        f"[goal]\nposition = [{goal[0]}, {goal[1]}]\nheading_deg = {goal[2]}\n"
    )


def rooms():
    """Three rooms in a row, 2.0 m doors at alternating heights, unknown outside."""
    t = 0.25
    g = Grid(17.0, 10.0, 0.05, (0.0, 0.0), fill=UNKNOWN)
    # The building: x in [0.5, 16.5], y in [0.5, 9.5]; free inside its walls.
    bx0, by0, bx1, by1 = 0.5, 0.5, 16.5, 9.5
    g.rect(bx0, by0, bx1, by1, OCC)
    g.rect(bx0 + t, by0 + t, bx1 - t, by1 - t, FREE)
    # Two inner walls with doors: the first door high, the second low.
    door = 2.0
    for x, dy in ((5.8, 6.6), (11.2, 2.4)):
        g.rect(x, by0, x + t, by1, OCC)
        g.rect(x, dy - door / 2, x + t, dy + door / 2, FREE)
    # A table in the middle room and a cupboard in the last.
    g.rect(7.8, 3.0, 9.4, 4.0, OCC)
    g.rect(13.5, 7.6, 16.5, 9.5, OCC)
    ship(
        g,
        "rooms",
        "png",
        "three rooms joined by 2 m doors at alternating heights, unknown space outside (a PNG map)",
        (2.5, 2.5, 90.0),
        (14.2, 5.0, 0.0),
        900.0,
    )


def hall():
    """A 16 x 10 m hall with pillars and crates, at least 1.8 m apart."""
    t = 0.25
    g = Grid(16.0, 10.0, 0.05, (-8.0, -5.0))
    g.border(t)
    rng = random.Random(12)
    placed = []
    # Keep the start and goal areas clear.
    keep = [(-6.0, 0.0, 2.2), (6.0, 0.0, 2.2)]
    tries = 0
    while len(placed) < 16 and tries < 5000:
        tries += 1
        x, y = rng.uniform(-5.5, 5.5), rng.uniform(-4.0, 4.0)
        r = rng.uniform(0.2, 0.45)
        if any((x - a) ** 2 + (y - b) ** 2 < (c + r) ** 2 for a, b, c in keep):
            continue
        if any((x - a) ** 2 + (y - b) ** 2 < (c + r + 1.8) ** 2 for a, b, c in placed):
            continue
        if abs(y) + r > 5.0 - t - 1.8:
            continue
        placed.append((x, y, r))
    for k, (x, y, r) in enumerate(placed):
        if k % 3 == 2:
            g.rect(x - r, y - r, x + r, y + r)
        else:
            g.disc(x, y, r)
    # The same hall as exact shapes (discs and squares, not cells), for
    # comparing the grid world's speed with a polygon world's.
    ox, oy = g.origin
    x1, y1 = ox + g.w * g.res, oy + g.h * g.res
    shapes = [
        f'\n[[world.obstacles]]\nkind = "rectangle"\ncenter = [{(a + c) / 2:.3f}, {(b + e) / 2:.3f}]\nsize = [{c - a:.3f}, {e - b:.3f}]\n'
        for a, b, c, e in g.border_rects(t)
    ]
    for k, (x, y, r) in enumerate(placed):
        if k % 3 == 2:
            shapes.append(
                f'\n[[world.obstacles]]\nkind = "rectangle"\ncenter = [{x:.3f}, {y:.3f}]\nsize = [{2 * r:.3f}, {2 * r:.3f}]\n'
            )
        else:
            shapes.append(
                f'\n[[world.obstacles]]\nkind = "circle"\ncenter = [{x:.3f}, {y:.3f}]\nradius = {r:.3f}\n'
            )
    (OUT / "hall-shapes.toml").write_text(
        "# hall.toml's pillars and crates as exact discs and rectangles (same\n"
        "# extent), to compare a grid world's speed with a polygon world's.\n"
        "# made by scripts/make_maps.py\n"
        'name = "hall-shapes"\n'
        "time_limit = 600.0\n\n"
        f"[world]\nmin = [{ox}, {oy}]\nmax = [{x1}, {y1}]\n{''.join(shapes)}\n"
        "[start]\nposition = [-6.0, 0.0]\n\n[goal]\nposition = [6.0, 0.0]\n"
    )
    ship(
        g,
        "hall",
        "pgm",
        "a 16 x 10 m hall cluttered with pillars and crates (a PGM map)",
        (-6.0, 0.0, 0.0),
        (6.0, 0.0, 0.0),
        600.0,
    )


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    s_bend()
    rooms()
    hall()
