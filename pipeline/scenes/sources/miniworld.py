"""Procedural indoor scenes rendered with MiniWorld, enumerated into the scene-dump contract.

A scene is a few touching rectangular rooms (walls, floor and ceiling textured from MiniWorld's
bundled textures, 1 m wide doorways between rooms), furniture standing on the 0.5 m grid
(coloured boxes and MiniWorld's bundled meshes: office desk and chair, barrel, cone, medkit),
small meshes standing *on* furniture (duckie, potion, keys, balls, keycard; they block nothing)
and framed portraits on the walls, so that views are distinguishable. Room geometry is fixed by
the :class:`SceneSpec`; furniture, decorations and pictures are placed from a
``numpy.random.Generator``, so one seed gives one layout and one set of images.

Bare walls are the exception: a wall's texture repeats every metre, so facing it from 0.25 m
shows the same picture at cells a period apart (8-14 % of the default scenes' states had a
pixel-identical twin). ``wall_panels`` paints a band of stripes that never repeats along every
wall (:func:`panel_textures`); the layout and the states do not change.

Coordinates
-----------
``location`` is (x, y) in metres on the floor, seen from above with y pointing "north" (up on
a map). MiniWorld's floor plane is (x, z) with ``z = -y``. A heading ``h`` in degrees is measured
counter-clockwise from +x, so the agent looks along ``(cos h, sin h)``: 0 = east (+x),
90 = north (+y), 180 = west, 270 = south. MiniWorld's agent angle is then exactly
``radians(h)`` (its forward vector is ``(cos d, 0, -sin d)`` in (x, y, z)). *Turn right* is
clockwise seen from above (``h - 90``), *turn left* counter-clockwise (``h + 90``), matching
MiniWorld's own turn actions and what a viewer sees (a test checks that an object on the
agent's right appears in the right half of its view).

States and graph
----------------
Cells are 0.5 m squares; a room of W x D metres has (2W) x (2D) cells whose centres lie 0.25 m
from its walls. A cell is *free* when a disc of radius ``AGENT_RADIUS`` = 0.2 m at its centre
meets no wall segment and no furniture footprint. States are free cells x 4 headings, ordered
cell by cell (cells sorted by y, then x) and heading by heading (0, 90, 180, 270):
``state = 4 * cell + heading_index``. Actions follow the contract: 0 forward and 3 backward
move 0.5 m along (or against) the heading, keeping it, when the target cell is free and the
disc swept along the move meets no wall (so moves go through doorways, never through walls),
else -1; 1 turn right and 2 turn left always succeed.

Rendering
---------
MiniWorld renders through pyglet/OpenGL; on a machine without a display it needs
``PYGLET_HEADLESS=true`` (pyglet then uses EGL; here Mesa's llvmpipe software renderer). This
module sets that variable if it is unset, *before* pyglet is imported; pyglet and miniworld are
imported only when a scene is rendered, so importing this module needs no OpenGL. One MiniWorld
environment (one hidden window and frame buffer) is made per scene; the agent is moved to every
state and :meth:`render_obs` is called, nothing is re-created per view. Domain randomisation is
off. The camera sits ``cam_height`` metres above the cell centre, pitch 0, with a vertical field
of view ``fov_deg`` (square images: the same horizontally, so with 90 degrees the four headings
tile the full circle). Defaults: 224 x 224 (the EfficientNet-Lite0 input size, so no resize),
90 degrees, 1.5 m. AI2-THOR's dumps are 300 x 400; ours are smaller for speed.

The six default scenes carry the study's THOR scene names and about their sizes, but they are
*stand-ins*, not the THOR scenes; ``attrs['note']`` says so in every dump.
"""

from __future__ import annotations

import colorsys
import copy
import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pipeline.common.seeding import derive_seed
from pipeline.scenes.graph import is_connected

CELL = 0.5  # metres per grid cell (the THOR grid)
AGENT_RADIUS = 0.2  # metres; collision disc used to decide free cells and moves
HEADINGS = (0, 90, 180, 270)
WALL_HEIGHT = 2.7
DOOR_CELLS = 2  # doorway width in cells (1.0 m)
DOOR_HEIGHT = 2.2
PICTURE_WIDTH = 0.7
PICTURE_Y = 1.45

DEFAULT_IMAGE_SIZE = (224, 224)  # (H, W)
DEFAULT_FOV_DEG = 90.0
DEFAULT_CAM_HEIGHT = 1.5


def _ensure_headless() -> None:
    """Make pyglet use EGL (no X display). Must run before pyglet is first imported."""
    os.environ.setdefault("PYGLET_HEADLESS", "true")


_ensure_headless()


# ----------------------------------------------------------------------------------- specs


@dataclass(frozen=True)
class RoomRect:
    """An axis-aligned room in whole cells: x0, y0 (south-west corner) and size w x h."""

    x0: int
    y0: int
    w: int
    h: int
    wall_tex: str = "drywall"
    floor_tex: str = "floor_tiles_bw"
    ceil_tex: str = "ceiling_tiles"

    def cells(self) -> set[tuple[int, int]]:
        return {(self.x0 + i, self.y0 + j) for i in range(self.w) for j in range(self.h)}


@dataclass(frozen=True)
class Furniture:
    """A floor object with a footprint of ``w x d`` whole cells.

    ``kind`` is ``"box"`` (coloured box of ``height`` metres, ``color`` RGB in 0..1) or
    ``"mesh"`` (a MiniWorld mesh ``mesh`` scaled to fit the footprint and ``height``).
    ``on_top`` names meshes placed on its top surface (decorations; they block nothing).
    ``against_wall`` restricts placement to footprints touching a wall of its room.
    """

    name: str
    w: int
    d: int
    height: float
    kind: str = "box"
    color: tuple[float, float, float] = (0.8, 0.8, 0.8)
    mesh: str = ""
    on_top: tuple[str, ...] = ()
    against_wall: bool = True


@dataclass(frozen=True)
class SceneSpec:
    """Everything fixed about a scene: room geometry, furniture list and number of pictures."""

    kind: str  # bathroom, bedroom, living_room, test
    rooms: tuple[RoomRect, ...]
    furniture: tuple[Furniture, ...]
    pictures: int = 4
    description: str = ""

    @property
    def room_cells(self) -> int:
        return sum(r.w * r.h for r in self.rooms)

    @property
    def expected_states(self) -> int:
        """States if every furniture cell is blocked and every other cell free (the default
        layouts are built so that this holds exactly)."""
        return 4 * (self.room_cells - sum(f.w * f.d for f in self.furniture))


WHITE = (0.92, 0.92, 0.9)


def _bathroom(rooms: tuple[RoomRect, ...], extra: tuple[Furniture, ...] = ()) -> tuple[Furniture, ...]:
    return (
        Furniture("bathtub", 4, 2, 0.55, color=WHITE, on_top=("duckie",)),
        Furniture("sink", 1, 1, 0.85, color=(0.85, 0.88, 0.95), on_top=("potion",)),
        Furniture("toilet", 1, 1, 0.45, color=(0.95, 0.95, 0.95), on_top=("key_yellow",)),
        Furniture("cabinet", 1, 1, 0.35, kind="mesh", mesh="medkit"),
    ) + extra


SCENE_SPECS: dict[str, SceneSpec] = {
    # 8 x 7 cells = 56, minus 11 blocked = 45 cells -> 180 states (THOR bathroom_02: 180)
    "bathroom_02": SceneSpec(
        kind="bathroom",
        rooms=(RoomRect(0, 0, 8, 7, wall_tex="marble", floor_tex="floor_tiles_bw", ceil_tex="ceiling_tile_noborder"),),
        furniture=_bathroom(()),
        pictures=3,
        description="single tiled bathroom with bathtub, sink, toilet",
    ),
    # bathroom + small toilet room: 8x7 + 4x4 = 72, minus 9 -> 63 cells -> 252 states
    "bathroom_03": SceneSpec(
        kind="bathroom",
        rooms=(
            RoomRect(0, 0, 8, 7, wall_tex="marble", floor_tex="floor_tiles_bw", ceil_tex="ceiling_tile_noborder"),
            RoomRect(8, 1, 4, 4, wall_tex="stucco", floor_tex="concrete_tiles", ceil_tex="ceiling_tile_noborder"),
        ),
        furniture=_bathroom((), (Furniture("towel_rack", 2, 1, 1.0, color=(0.2, 0.45, 0.75), on_top=("ball_blue",)),)),
        pictures=4,
        description="bathroom with a separate toilet room",
    ),
    # bedroom + alcove: 10x8 + 4x4 = 96, minus 19 -> 77 cells -> 308 states
    "bedroom_03": SceneSpec(
        kind="bedroom",
        rooms=(
            RoomRect(0, 0, 10, 8, wall_tex="drywall", floor_tex="wood", ceil_tex="ceiling_tiles"),
            RoomRect(2, 8, 4, 4, wall_tex="stucco", floor_tex="wood_planks", ceil_tex="ceiling_tiles"),
        ),
        furniture=(
            Furniture("bed", 4, 3, 0.55, color=(0.45, 0.25, 0.6), on_top=("ball_purple",)),
            Furniture("wardrobe", 2, 1, 2.0, color=(0.5, 0.32, 0.18)),
            Furniture("desk", 2, 1, 0.75, kind="mesh", mesh="office_desk"),
            Furniture("chair", 1, 1, 0.9, kind="mesh", mesh="office_chair", against_wall=False),
            Furniture("nightstand", 1, 1, 0.55, color=(0.6, 0.4, 0.25), on_top=("key_red",)),
        ),
        pictures=5,
        description="bedroom with a reading alcove",
    ),
    # bedroom + walk-in closet: 12x9 + 3x4 = 120, minus 18 -> 102 cells -> 408 states (THOR: 408)
    "bedroom_04": SceneSpec(
        kind="bedroom",
        rooms=(
            RoomRect(0, 0, 12, 9, wall_tex="stucco", floor_tex="wood_planks", ceil_tex="ceiling_tiles"),
            RoomRect(12, 3, 3, 4, wall_tex="drywall", floor_tex="wood", ceil_tex="ceiling_tiles"),
        ),
        furniture=(
            Furniture("bed", 4, 3, 0.6, color=(0.2, 0.35, 0.7), on_top=("ball_green",)),
            Furniture("wardrobe", 2, 1, 2.0, color=(0.45, 0.3, 0.15)),
            Furniture("dresser", 2, 1, 0.9, color=(0.85, 0.8, 0.7), on_top=("potion",)),
            Furniture("nightstand", 1, 1, 0.55, color=(0.6, 0.4, 0.25), on_top=("keycard",)),
            Furniture("chair", 1, 1, 0.9, kind="mesh", mesh="office_chair", against_wall=False),
        ),
        pictures=6,
        description="bedroom with a walk-in closet",
    ),
    # L-shaped living room: 14x10 + 6x6 = 176, minus 20 -> 156 cells -> 624 states
    "living_room_03": SceneSpec(
        kind="living_room",
        rooms=(
            RoomRect(0, 0, 14, 10, wall_tex="brick_wall", floor_tex="wood_planks", ceil_tex="ceiling_tiles"),
            RoomRect(0, 10, 6, 6, wall_tex="drywall", floor_tex="wood", ceil_tex="ceiling_tiles"),
        ),
        furniture=(
            Furniture("sofa", 4, 2, 0.8, color=(0.7, 0.15, 0.15)),
            Furniture("coffee_table", 2, 1, 0.45, color=(0.4, 0.25, 0.12), on_top=("duckie",), against_wall=False),
            Furniture("tv_stand", 3, 1, 0.6, color=(0.1, 0.1, 0.1)),
            Furniture("desk", 2, 1, 0.75, kind="mesh", mesh="office_desk"),
            Furniture("armchair", 1, 1, 0.9, kind="mesh", mesh="office_chair", against_wall=False),
            Furniture("plant", 1, 1, 0.7, kind="mesh", mesh="cone"),
            Furniture("barrel", 1, 1, 0.8, kind="mesh", mesh="barrel"),
        ),
        pictures=8,
        description="L-shaped living room with a dining nook",
    ),
    # living room + hallway: 13x9 + 4x4 = 133, minus 16 -> 117 cells -> 468 states (THOR: 468)
    "living_room_08": SceneSpec(
        kind="living_room",
        rooms=(
            RoomRect(0, 0, 13, 9, wall_tex="drywall", floor_tex="wood", ceil_tex="ceiling_tiles"),
            RoomRect(13, 2, 4, 4, wall_tex="cinder_blocks", floor_tex="concrete_tiles", ceil_tex="ceiling_tiles"),
        ),
        furniture=(
            Furniture("sofa", 3, 2, 0.8, color=(0.15, 0.5, 0.3)),
            Furniture("coffee_table", 2, 1, 0.45, color=(0.4, 0.25, 0.12), on_top=("key_blue",), against_wall=False),
            Furniture("tv_stand", 3, 1, 0.6, color=(0.1, 0.1, 0.1), on_top=("ball_red",)),
            Furniture("bookshelf", 2, 1, 1.8, color=(0.55, 0.35, 0.2)),
            Furniture("armchair", 1, 1, 0.9, kind="mesh", mesh="office_chair", against_wall=False),
            Furniture("plant", 1, 1, 0.7, kind="mesh", mesh="cone"),
            Furniture("barrel", 1, 1, 0.8, kind="mesh", mesh="barrel", on_top=("potion",)),
        ),
        pictures=7,
        description="living room with an entrance hall",
    ),
}

#: A 3 x 2 cell room (24 states) with one 1-cell box in a corner-free spot: renders in seconds.
TINY_SPEC = SceneSpec(
    kind="test",
    rooms=(RoomRect(0, 0, 4, 3, wall_tex="brick_wall", floor_tex="wood", ceil_tex="ceiling_tiles"),),
    furniture=(Furniture("crate", 1, 1, 0.6, color=(0.9, 0.2, 0.1), on_top=("duckie",)),),
    pictures=2,
    description="tiny test room: 4 x 3 cells, one box -> 11 free cells, 44 states",
)


# ---------------------------------------------------------------------------------- layout


@dataclass
class PlacedObject:
    name: str
    kind: str  # box | mesh
    cells: tuple[int, int, int, int]  # footprint in cells: x0, y0, w, d
    height: float
    color: tuple[float, float, float]
    mesh: str
    dir_deg: int  # 0 or 90
    on_top: tuple[tuple[str, float, float, float], ...]  # (mesh, x, y, dir_deg)


@dataclass
class Door:
    room_a: int
    room_b: int
    # a segment on the shared wall, in metres: ((x0, y0), (x1, y1))
    segment: tuple[tuple[float, float], tuple[float, float]]


@dataclass
class Picture:
    texture: str  # path of the portrait PNG, relative to miniworld/textures
    x: float
    y: float
    normal_deg: float  # direction the picture faces (into the room)


@dataclass
class Layout:
    """A scene's floor plan, in metres (x, y) with 0.5 m cells; enough to draw its map."""

    cell: float
    rooms: list[tuple[float, float, float, float]]  # x0, y0, x1, y1 per room
    doors: list[Door]
    objects: list[PlacedObject]
    pictures: list[Picture]
    free_cells: np.ndarray  # (M, 2) int: free cell indices (i, j), sorted by j then i
    wall_segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))  # (S, 2, 2) metres

    def cell_centres(self) -> np.ndarray:
        """(M, 2) float32 metres."""
        return ((self.free_cells + 0.5) * self.cell).astype(np.float32)

    def to_json(self) -> str:
        return json.dumps(
            {
                "cell": self.cell,
                "rooms": self.rooms,
                "doors": [[d.room_a, d.room_b, d.segment] for d in self.doors],
                "objects": [
                    {"name": o.name, "kind": o.kind, "cells": o.cells, "height": o.height, "color": o.color,
                     "mesh": o.mesh, "dir_deg": o.dir_deg, "on_top": o.on_top}
                    for o in self.objects
                ],
                "pictures": [[p.texture, p.x, p.y, p.normal_deg] for p in self.pictures],
                "free_cells": self.free_cells.tolist(),
                "wall_segments": np.round(self.wall_segments, 4).tolist(),
            }
        )

    @classmethod
    def from_json(cls, text: str) -> "Layout":
        d = json.loads(text)
        return cls(
            cell=float(d["cell"]),
            rooms=[tuple(r) for r in d["rooms"]],
            doors=[Door(a, b, (tuple(s[0]), tuple(s[1]))) for a, b, s in d["doors"]],
            objects=[
                PlacedObject(o["name"], o["kind"], tuple(o["cells"]), o["height"], tuple(o["color"]), o["mesh"],
                             o["dir_deg"], tuple(tuple(t) for t in o["on_top"]))
                for o in d["objects"]
            ],
            pictures=[Picture(*p) for p in d["pictures"]],
            free_cells=np.asarray(d["free_cells"], dtype=np.int64).reshape(-1, 2),
            wall_segments=np.asarray(d["wall_segments"], dtype=np.float64).reshape(-1, 2, 2),
        )


def _shared_edges(a: RoomRect, b: RoomRect) -> list[tuple[str, float, int, int]]:
    """Edges where rooms a and b touch: (axis, coordinate_in_cells, start, end) along the edge.
    axis 'x' means a vertical wall at x = coordinate; 'y' a horizontal wall at y = coordinate."""
    out = []
    for xa, xb in ((a.x0 + a.w, b.x0), (b.x0 + b.w, a.x0)):
        if xa == xb:
            lo, hi = max(a.y0, b.y0), min(a.y0 + a.h, b.y0 + b.h)
            if hi - lo >= DOOR_CELLS:
                out.append(("x", xa, lo, hi))
    for ya, yb in ((a.y0 + a.h, b.y0), (b.y0 + b.h, a.y0)):
        if ya == yb:
            lo, hi = max(a.x0, b.x0), min(a.x0 + a.w, b.x0 + b.w)
            if hi - lo >= DOOR_CELLS:
                out.append(("y", ya, lo, hi))
    return out


def _connected(cells: set[tuple[int, int]], passable: set[tuple[tuple[int, int], tuple[int, int]]]) -> bool:
    """True if ``cells`` form one 4-connected component, where a step between cells in
    different rooms must be in ``passable`` (the doorway pairs)."""
    def neighbours(c):
        steps = ((c[0] + dx, c[1] + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)))
        return [n for n in steps if (c, n) in passable]

    return is_connected(cells, neighbours)


def build_layout(spec: SceneSpec, rng: np.random.Generator, *, max_tries: int = 2000) -> Layout:
    """Place doors, furniture, decorations and pictures for ``spec`` from ``rng``.

    Furniture footprints lie on whole cells, never on a doorway's two neighbouring cells, and
    never disconnect the free cells. Raises ``RuntimeError`` if a piece does not fit.
    """
    room_of: dict[tuple[int, int], int] = {}
    for k, r in enumerate(spec.rooms):
        for c in r.cells():
            if c in room_of:
                raise ValueError(f"rooms {room_of[c]} and {k} overlap at cell {c}")
            room_of[c] = k

    # Steps allowed between cells: inside one room, or through a doorway.
    passable: set[tuple[tuple[int, int], tuple[int, int]]] = set()
    for c, k in room_of.items():
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            n = (c[0] + dx, c[1] + dy)
            if room_of.get(n) == k:
                passable.add((c, n))
    doors: list[Door] = []
    door_cells: set[tuple[int, int]] = set()
    for a in range(len(spec.rooms)):
        for b in range(a + 1, len(spec.rooms)):
            for axis, coord, lo, hi in _shared_edges(spec.rooms[a], spec.rooms[b]):
                start = int(rng.integers(lo, hi - DOOR_CELLS + 1))
                for t in range(start, start + DOOR_CELLS):
                    if axis == "x":
                        p, q = (coord - 1, t), (coord, t)
                    else:
                        p, q = (t, coord - 1), (t, coord)
                    passable.update({(p, q), (q, p)})
                    door_cells.update({p, q})
                if axis == "x":
                    seg = ((coord * CELL, start * CELL), (coord * CELL, (start + DOOR_CELLS) * CELL))
                else:
                    seg = ((start * CELL, coord * CELL), ((start + DOOR_CELLS) * CELL, coord * CELL))
                doors.append(Door(a, b, seg))
    if len(spec.rooms) > 1 and not _connected(set(room_of), passable):
        raise ValueError("the rooms of this spec are not connected by doorways")

    free = set(room_of)
    objects: list[PlacedObject] = []
    for f in spec.furniture:
        for _ in range(max_tries):
            rot = int(rng.integers(0, 2))
            w, d = (f.w, f.d) if rot == 0 else (f.d, f.w)
            k = int(rng.integers(0, len(spec.rooms)))
            r = spec.rooms[k]
            if w > r.w or d > r.h:
                continue
            x0 = int(rng.integers(r.x0, r.x0 + r.w - w + 1))
            y0 = int(rng.integers(r.y0, r.y0 + r.h - d + 1))
            if f.against_wall and not (x0 == r.x0 or y0 == r.y0 or x0 + w == r.x0 + r.w or y0 + d == r.y0 + r.h):
                continue
            fp = {(x0 + i, y0 + j) for i in range(w) for j in range(d)}
            if not fp <= free or fp & door_cells:
                continue
            if not _connected(free - fp, passable):
                continue
            free -= fp
            cx, cy = (x0 + w / 2) * CELL, (y0 + d / 2) * CELL
            tops = tuple(
                (m, float(cx + rng.uniform(-0.15, 0.15) * w * CELL), float(cy + rng.uniform(-0.15, 0.15) * d * CELL),
                 float(rng.choice([0, 90, 180, 270])))
                for m in f.on_top
            )
            objects.append(PlacedObject(f.name, f.kind, (x0, y0, w, d), f.height, f.color, f.mesh, 90 * rot, tops))
            break
        else:
            raise RuntimeError(f"could not place furniture '{f.name}' in {max_tries} tries")

    # Wall segments (metres) of every room, minus doorways: used for pictures and collisions.
    walls = _wall_segments(spec, doors)
    pictures: list[Picture] = []
    portraits = _portrait_names()
    lengths = np.array([np.linalg.norm(s[1] - s[0]) for s, _ in walls])
    usable = [i for i, L in enumerate(lengths) if L >= PICTURE_WIDTH + 0.3]
    for _ in range(spec.pictures):
        if not usable or not portraits:
            break
        i = int(rng.choice(usable))
        (p0, p1), normal = walls[i]
        t = rng.uniform((PICTURE_WIDTH / 2 + 0.1) / lengths[i], 1 - (PICTURE_WIDTH / 2 + 0.1) / lengths[i])
        p = p0 + t * (p1 - p0)
        name = portraits[int(rng.integers(0, len(portraits)))]
        pictures.append(Picture(name, float(p[0]), float(p[1]), float(math.degrees(math.atan2(normal[1], normal[0])))))

    free_cells = np.array(sorted(free, key=lambda c: (c[1], c[0])), dtype=np.int64).reshape(-1, 2)
    return Layout(
        cell=CELL,
        rooms=[(r.x0 * CELL, r.y0 * CELL, (r.x0 + r.w) * CELL, (r.y0 + r.h) * CELL) for r in spec.rooms],
        doors=doors,
        objects=objects,
        pictures=pictures,
        free_cells=free_cells,
        wall_segments=np.array([s for s, _ in walls], dtype=np.float64).reshape(-1, 2, 2),
    )


def _cross2(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _wall_segments(spec: SceneSpec, doors: list[Door]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every room's wall pieces with the doorways cut out: ((p0, p1), inward normal)."""
    out = []
    for k, r in enumerate(spec.rooms):
        x0, y0, x1, y1 = r.x0 * CELL, r.y0 * CELL, (r.x0 + r.w) * CELL, (r.y0 + r.h) * CELL
        edges = [  # (p0, p1, inward normal)
            ((x0, y0), (x1, y0), (0.0, 1.0)),
            ((x1, y0), (x1, y1), (-1.0, 0.0)),
            ((x1, y1), (x0, y1), (0.0, -1.0)),
            ((x0, y1), (x0, y0), (1.0, 0.0)),
        ]
        for p0, p1, n in edges:
            p0, p1 = np.array(p0), np.array(p1)
            d = p1 - p0
            L = float(np.linalg.norm(d))
            u = d / L
            cuts = []
            for door in doors:
                if k not in (door.room_a, door.room_b):
                    continue
                q0, q1 = np.array(door.segment[0]), np.array(door.segment[1])
                # on this edge's line?
                if abs(_cross2(u, q0 - p0)) > 1e-9 or abs(_cross2(u, q1 - p0)) > 1e-9:
                    continue
                a, b = sorted((float(np.dot(q0 - p0, u)), float(np.dot(q1 - p0, u))))
                if b <= 0 or a >= L:
                    continue
                cuts.append((max(a, 0.0), min(b, L)))
            cuts.sort()
            pos = 0.0
            for a, b in cuts + [(L, L)]:
                if a - pos > 1e-9:
                    out.append(((p0 + pos * u, p0 + a * u), np.array(n)))
                pos = max(pos, b)
    return out


def _portrait_names() -> list[str]:
    import importlib.util

    spec = importlib.util.find_spec("miniworld")
    if spec is None or spec.origin is None:
        return []
    folder = os.path.join(os.path.dirname(spec.origin), "textures", "portraits")
    if not os.path.isdir(folder):
        return []
    return sorted(f[:-4] for f in os.listdir(folder) if f.endswith(".png"))


# ------------------------------------------------------------------------------ wall panels

#: The band of every wall a panel covers (metres above the floor): it holds the whole view of an
#: agent facing the wall from 0.25 m (1.25-1.75 m at 90 degrees, camera at 1.5 m).
PANEL_BOTTOM, PANEL_TOP = 0.8, 2.2
PANEL_PX_PER_M = 128
PANEL_STRIPE_M = (0.04, 0.3)  # stripe widths are drawn uniformly from this range


#: ``wall_panels`` values: ``none`` (MiniWorld's repeating wall textures), ``stripes`` (one
#: non-repeating band of coloured stripes per wall) or ``glyphs`` (a row of tiles per wall, each
#: with a pattern of its own and a shape on it). ``True``/``False`` read as stripes/none.
PANEL_STYLES = ("none", "stripes", "glyphs")


def panel_style(value: Any) -> str:
    """``wall_panels`` as one of :data:`PANEL_STYLES` (booleans as stripes/none); ValueError otherwise."""
    if value is None or value is False:
        return "none"
    if value is True:
        return "stripes"
    if isinstance(value, str) and value in PANEL_STYLES:
        return value
    raise ValueError(f"found {value!r}; valid: {', '.join(PANEL_STYLES)} (true = stripes, false = none)")


def panel_textures(wall_segments: np.ndarray, rng: np.random.Generator, style: str = "stripes") -> list[np.ndarray]:
    """One painted panel per wall segment: (H, W, 3) uint8, as long as the segment.

    MiniWorld's wall textures repeat every metre, so an agent facing a wall from 0.25 m sees the
    same picture at every cell a period apart (measured: 8-14 % of each default scene's states had
    a pixel-identical twin). ``stripes``: vertical stripes of random widths and colours with a thin
    dark joint between them, drawn afresh along every wall, so no window of it repeats; but to an
    ImageNet encoder every close-up window is "stripes" (cosine 0.95-0.97 between views 8-19 moves
    apart). ``glyphs``: :func:`glyph_row`, windows that differ in kind, not only in colour.
    """
    if style not in ("stripes", "glyphs"):
        raise ValueError(f"panel style: found {style!r}; valid: stripes, glyphs")
    h = int(round((PANEL_TOP - PANEL_BOTTOM) * PANEL_PX_PER_M))
    out = []
    for seg in np.asarray(wall_segments, dtype=np.float64).reshape(-1, 2, 2):
        w = max(int(round(float(np.linalg.norm(seg[1] - seg[0])) * PANEL_PX_PER_M)), 1)
        if style == "glyphs":
            out.append(glyph_row(h, w, rng))
            continue
        row = np.empty((w, 3), dtype=np.float64)
        x = 0
        while x < w:
            width = int(round(rng.uniform(*PANEL_STRIPE_M) * PANEL_PX_PER_M))
            hue, sat, val = rng.uniform(0, 1), rng.uniform(0.2, 0.7), rng.uniform(0.35, 0.95)
            row[x:x + width] = colorsys.hsv_to_rgb(hue, sat, val)
            row[x:x + 2] *= 0.3  # the joint
            x += width
        img = np.repeat(row[None], h, axis=0)
        img[:3] *= 0.3  # top and bottom rails
        img[-3:] *= 0.3
        out.append(np.clip(np.round(img * 255), 0, 255).astype(np.uint8))
    return out


GLYPH_TILE_M = (0.3, 0.6)  # tile widths are drawn uniformly from this range
#: background patterns of a tile and shapes drawn on it (:func:`_pattern`, :func:`_shape_mask`)
GLYPH_PATTERNS = ("plain", "checker", "dots", "hbands", "vbands", "diagonal", "grid", "waves")
GLYPH_SHAPES = ("disc", "ring", "square", "diamond", "triangle", "cross", "star", "bar", "chevron", "crescent")


def _colour(rng: np.random.Generator, sat: tuple[float, float], val: tuple[float, float]) -> np.ndarray:
    return np.array(colorsys.hsv_to_rgb(rng.uniform(0, 1), rng.uniform(*sat), rng.uniform(*val)))


def _pattern(kind: str, yy: np.ndarray, xx: np.ndarray, period: float, phase: float) -> np.ndarray:
    """A boolean (H, W) mask of background pattern ``kind`` (coordinates in pixels)."""
    u, v = (xx + phase) / period, (yy + phase) / period
    if kind == "plain":
        return np.zeros(xx.shape, dtype=bool)
    if kind == "checker":
        return (np.floor(u) + np.floor(v)) % 2 == 0
    if kind == "dots":
        return (u % 1 - 0.5) ** 2 + (v % 1 - 0.5) ** 2 < 0.09
    if kind == "hbands":
        return v % 1 < 0.5
    if kind == "vbands":
        return u % 1 < 0.5
    if kind == "diagonal":
        return (u + v) % 1 < 0.5
    if kind == "grid":
        return (u % 1 < 0.15) | (v % 1 < 0.15)
    if kind == "waves":
        return (v + 0.3 * np.sin(2 * np.pi * u)) % 1 < 0.5
    raise ValueError(kind)


def _shape_mask(kind: str, yy: np.ndarray, xx: np.ndarray, cy: float, cx: float, r: float, angle: float) -> np.ndarray:
    """A boolean mask of shape ``kind`` centred at (cy, cx), of radius ``r`` pixels, turned by ``angle``."""
    c, s = math.cos(angle), math.sin(angle)
    x = (c * (xx - cx) + s * (yy - cy)) / r
    y = (-s * (xx - cx) + c * (yy - cy)) / r
    rad = np.hypot(x, y)
    if kind == "disc":
        return rad < 1
    if kind == "ring":
        return (rad < 1) & (rad > 0.6)
    if kind == "square":
        return (np.abs(x) < 0.8) & (np.abs(y) < 0.8)
    if kind == "diamond":
        return np.abs(x) + np.abs(y) < 1
    if kind == "triangle":
        return (y < 0.6) & (y > 1.8 * np.abs(x) - 1)
    if kind == "cross":
        return ((np.abs(x) < 0.3) & (np.abs(y) < 1)) | ((np.abs(y) < 0.3) & (np.abs(x) < 1))
    if kind == "star":
        theta = np.arctan2(y, x)
        return rad < 0.5 + 0.5 * np.abs(np.cos(2.5 * theta))
    if kind == "bar":
        return (np.abs(x) < 1) & (np.abs(y) < 0.3)
    if kind == "chevron":
        return (np.abs(y - 0.8 * np.abs(x)) < 0.3) & (np.abs(x) < 1)
    if kind == "crescent":
        return (rad < 1) & (np.hypot(x - 0.45, y) > 0.8)
    raise ValueError(kind)


def glyph_row(h: int, w: int, rng: np.random.Generator) -> np.ndarray:
    """A (h, w, 3) uint8 wall panel: tiles of random widths (``GLYPH_TILE_M``), each with its own
    background pattern in two colours and one large shape of a contrasting colour, placed, sized
    and turned at random, with a dark joint between tiles and rails at top and bottom.

    A view from 0.25 m spans 0.5 m of wall: one or two tiles, so each close-up view shows a pattern
    and a shape that its neighbours a few cells along the wall do not share.
    """
    img = np.empty((h, w, 3), dtype=np.float64)
    x = 0
    while x < w:
        tw = min(max(int(round(rng.uniform(*GLYPH_TILE_M) * PANEL_PX_PER_M)), 8), w - x)
        yy, xx = np.mgrid[0:h, 0:tw].astype(np.float64)
        base = _colour(rng, (0.1, 0.6), (0.45, 0.95))
        second = _colour(rng, (0.1, 0.6), (0.3, 0.9))
        kind = GLYPH_PATTERNS[int(rng.integers(len(GLYPH_PATTERNS)))]
        pat = _pattern(kind, yy, xx, period=rng.uniform(6, 24), phase=rng.uniform(0, 24))
        tile = np.where(pat[..., None], second, base)
        shape = GLYPH_SHAPES[int(rng.integers(len(GLYPH_SHAPES)))]
        r = rng.uniform(0.25, 0.45) * min(tw, h)
        # the shape sits mostly in the band a close-up view sees (1.25-1.75 m above the floor)
        cy = h * (PANEL_TOP - rng.uniform(1.3, 1.7)) / (PANEL_TOP - PANEL_BOTTOM)
        cx = rng.uniform(0.35, 0.65) * tw
        mask = _shape_mask(shape, yy, xx, cy, cx, r, rng.uniform(0, 2 * math.pi))
        ink = _colour(rng, (0.7, 1.0), (0.15, 1.0))
        tile[mask] = ink
        tile[:, :2] *= 0.3  # the joint
        img[:, x:x + tw] = tile
        x += tw
    img[:3] *= 0.3  # top and bottom rails
    img[-3:] *= 0.3
    return np.clip(np.round(img * 255), 0, 255).astype(np.uint8)


# -------------------------------------------------------------------------- free cells, graph


def _disc_hits_segments(p: np.ndarray, r: float, segs: np.ndarray) -> bool:
    if len(segs) == 0:
        return False
    a, b = segs[:, 0], segs[:, 1]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    closest = a + t[:, None] * ab
    return bool((np.linalg.norm(closest - p, axis=1) < r - 1e-9).any())


def _disc_hits_rect(p: np.ndarray, r: float, rect: tuple[float, float, float, float]) -> bool:
    x0, y0, x1, y1 = rect
    q = np.array([min(max(p[0], x0), x1), min(max(p[1], y0), y1)])
    return bool(np.linalg.norm(q - p) < r - 1e-9)


def _inside_rooms(p: np.ndarray, rooms: list[tuple[float, float, float, float]]) -> bool:
    return any(x0 < p[0] < x1 and y0 < p[1] < y1 for x0, y0, x1, y1 in rooms)


def free_cells_geometric(layout: Layout, radius: float = AGENT_RADIUS) -> np.ndarray:
    """(M, 2) int cells whose centre disc meets no wall and no furniture, sorted by (j, i).

    Recomputes freeness from the geometry (walls, footprints), independently of the
    cell bookkeeping in :func:`build_layout`; :func:`enumerate_scene` uses this one.
    """
    x0 = int(round(min(r[0] for r in layout.rooms) / layout.cell))
    y0 = int(round(min(r[1] for r in layout.rooms) / layout.cell))
    x1 = int(round(max(r[2] for r in layout.rooms) / layout.cell))
    y1 = int(round(max(r[3] for r in layout.rooms) / layout.cell))
    rects = [_footprint_m(o, layout.cell) for o in layout.objects]
    out = []
    for j in range(y0, y1):
        for i in range(x0, x1):
            p = (np.array([i, j], dtype=np.float64) + 0.5) * layout.cell
            if not _inside_rooms(p, layout.rooms):
                continue
            if _disc_hits_segments(p, radius, layout.wall_segments):
                continue
            if any(_disc_hits_rect(p, radius, rc) for rc in rects):
                continue
            out.append((i, j))
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def _footprint_m(o: PlacedObject, cell: float) -> tuple[float, float, float, float]:
    x0, y0, w, d = o.cells
    return (x0 * cell, y0 * cell, (x0 + w) * cell, (y0 + d) * cell)


_HEADING_VEC = {0: (1, 0), 90: (0, 1), 180: (-1, 0), 270: (0, -1)}


def build_graph(cells: np.ndarray, wall_segments: np.ndarray, cell: float = CELL,
                radius: float = AGENT_RADIUS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States of free ``cells`` x 4 headings: (location (N,2) float32, rotation (N,) int64,
    graph (N,4) int64), in the order described in the module docstring."""
    index = {(int(c[0]), int(c[1])): k for k, c in enumerate(cells)}
    n = 4 * len(cells)
    location = np.repeat(((cells + 0.5) * cell).astype(np.float32), 4, axis=0).reshape(n, 2)
    rotation = np.tile(np.array(HEADINGS, dtype=np.int64), len(cells))
    graph = np.full((n, 4), -1, dtype=np.int64)

    def move_ok(c: tuple[int, int], t: tuple[int, int]) -> bool:
        if t not in index:
            return False
        a = (np.array(c, dtype=np.float64) + 0.5) * cell
        b = (np.array(t, dtype=np.float64) + 0.5) * cell
        return not any(_disc_hits_segments(a + s * (b - a), radius, wall_segments) for s in (0.25, 0.5, 0.75))

    for k, c in enumerate(cells):
        c = (int(c[0]), int(c[1]))
        for hi, h in enumerate(HEADINGS):
            s = 4 * k + hi
            dx, dy = _HEADING_VEC[h]
            fwd, back = (c[0] + dx, c[1] + dy), (c[0] - dx, c[1] - dy)
            if move_ok(c, fwd):
                graph[s, 0] = 4 * index[fwd] + hi
            if move_ok(c, back):
                graph[s, 3] = 4 * index[back] + hi
            graph[s, 1] = 4 * k + (hi - 1) % 4  # right: h - 90
            graph[s, 2] = 4 * k + (hi + 1) % 4  # left: h + 90
    return location, rotation, graph


# ------------------------------------------------------------------------------- rendering


@dataclass
class RenderedScene:
    """A scene enumerated into the contract's arrays (features and distances come later)."""

    observation: np.ndarray  # (N, H, W, 3) uint8
    location: np.ndarray  # (N, 2) float32, metres
    rotation: np.ndarray  # (N,) int64, degrees
    graph: np.ndarray  # (N, 4) int64
    attrs: dict[str, Any]
    layout: Layout
    render_seconds: float = 0.0

    @property
    def num_states(self) -> int:
        return int(self.graph.shape[0])


def _make_env(layout: Layout, textures: list[tuple[str, str, str]], image_size: tuple[int, int],
              panels: list[np.ndarray] | None = None):
    """One MiniWorld environment showing ``layout`` (``textures``: wall, floor, ceiling per room;
    ``panels``: one painted image per wall segment, see :func:`panel_textures`, or none);
    imports pyglet/miniworld lazily."""
    _ensure_headless()
    from miniworld.entity import Box, ImageFrame, MeshEnt
    from miniworld.miniworld import MiniWorldEnv
    from miniworld.opengl import Texture
    from miniworld.params import DEFAULT_PARAMS
    from miniworld.utils import get_file_path

    _install_fast_texture_loader()

    class _ColorBox(Box):
        def __init__(self, rgb, size):
            super().__init__(color="grey", size=size)
            self.rgb = np.asarray(rgb, dtype=np.float64)

        def randomize(self, params, rng):
            self.color_vec = self.rgb

        @property
        def is_static(self):
            return True

    class _Picture(ImageFrame):
        def __init__(self, pos, dir, path, width):
            key = ("picture", path)
            if key not in Texture.tex_cache:
                Texture.tex_cache[key] = Texture(Texture.load(path), path)
            self.tex = Texture.tex_cache[key]
            self.pos, self.dir, self.radius = pos, dir, 0
            self.width, self.depth = width, 0.04
            self.height = (float(self.tex.height) / self.tex.width) * width

    class _Panel(ImageFrame):
        """A painted band flat on a wall, 1 cm deep (pictures, 4 cm deep, hang in front of it)."""

        def __init__(self, pos, dir, image, width, height):
            rgba = np.concatenate([image, np.full(image.shape[:2] + (1,), 255, np.uint8)], axis=2)
            self.tex = Texture(_gl_texture(rgba), "wall_panel")
            self.pos, self.dir, self.radius = pos, dir, 0
            self.width, self.depth, self.height = width, 0.01, height

    def _mesh(name: str, x: float, y: float, base: float, dir_deg: float, max_w: float, max_d: float,
              height: float) -> MeshEnt:
        ent = MeshEnt(mesh_name=name, height=height, static=True)
        mn, mx = ent.mesh.min_coords, ent.mesh.max_coords
        ex, ez = float(mx[0] - mn[0]), float(mx[2] - mn[2])
        if int(round(dir_deg)) % 180 == 90:
            ex, ez = ez, ex
        ent.scale = min(height / float(mx[1]), 0.92 * max_w / ex, 0.92 * max_d / ez)
        ent.height = ent.scale * float(mx[1])
        ent.radius = 0.0
        ent.pos = np.array([x, base, -y])
        ent.dir = math.radians(dir_deg)
        return ent

    lay = layout

    class _SceneEnv(MiniWorldEnv):
        def _gen_world(self):
            rooms = []
            for (x0, y0, x1, y1), spec_room in zip(lay.rooms, textures):
                rooms.append(self.add_rect_room(min_x=x0, max_x=x1, min_z=-y1, max_z=-y0,
                                                wall_height=WALL_HEIGHT, wall_tex=spec_room[0],
                                                floor_tex=spec_room[1], ceil_tex=spec_room[2]))
            for door in lay.doors:
                (ax, ay), (bx, by) = door.segment
                if ax == bx:
                    self.connect_rooms(rooms[door.room_a], rooms[door.room_b], min_z=-max(ay, by), max_z=-min(ay, by),
                                       max_y=DOOR_HEIGHT)
                else:
                    self.connect_rooms(rooms[door.room_a], rooms[door.room_b], min_x=min(ax, bx), max_x=max(ax, bx),
                                       max_y=DOOR_HEIGHT)
            for o in lay.objects:
                fx0, fy0, fx1, fy1 = _footprint_m(o, lay.cell)
                cx, cy = (fx0 + fx1) / 2, (fy0 + fy1) / 2
                w, d = fx1 - fx0, fy1 - fy0
                if o.kind == "box":
                    ent = _ColorBox(o.color, size=[0.96 * w, o.height, 0.96 * d])
                    ent.pos, ent.dir = np.array([cx, 0.0, -cy]), 0.0
                    top = o.height
                else:
                    ent = _mesh(o.mesh, cx, cy, 0.0, o.dir_deg, w, d, o.height)
                    top = ent.height
                self.entities.append(ent)
                for name, x, y, dd in o.on_top:
                    self.entities.append(_mesh(name, x, y, top, dd, 0.35, 0.35, 0.3))
            for seg, image in zip(lay.wall_segments, panels or []):
                (ax, ay), (bx, by) = seg
                length = math.hypot(bx - ax, by - ay)
                # inward normal: the segments run counter-clockwise around their room
                n = math.atan2(bx - ax, -(by - ay))
                pos = np.array([(ax + bx) / 2, (PANEL_BOTTOM + PANEL_TOP) / 2, -(ay + by) / 2])
                self.entities.append(_Panel(pos, n, image, max(length - 0.02, 0.01), PANEL_TOP - PANEL_BOTTOM))
            for p in lay.pictures:
                path = get_file_path("textures", os.path.join("portraits", p.texture), "png")
                # ImageFrame faces local +x; MiniWorld's angle d maps +x to (cos d, -sin d) in (x, z),
                # i.e. (cos d, sin d) in (x, y): so d is the normal's angle in our frame.
                n = math.radians(p.normal_deg)
                pos = np.array([p.x, PICTURE_Y, -p.y])
                self.entities.append(_Picture(pos, n, path, PICTURE_WIDTH))
            self.agent.pos = np.array([lay.rooms[0][0] + 0.25, 0.0, -(lay.rooms[0][1] + 0.25)])
            self.agent.dir = 0.0
            self.agent.cam_fwd_disp = 0.0

    # Light: MiniWorld's point light sits at a fixed position; put it over the scene centre.
    cx = (min(r[0] for r in lay.rooms) + max(r[2] for r in lay.rooms)) / 2
    cy = (min(r[1] for r in lay.rooms) + max(r[3] for r in lay.rooms)) / 2
    params = copy.deepcopy(DEFAULT_PARAMS)
    params.set("light_pos", [cx, 2.5, -cy], [cx - 1, 2.4, -cy - 1], [cx + 1, 2.6, -cy + 1])
    env = _SceneEnv.__new__(_SceneEnv)
    h, w = image_size
    MiniWorldEnv.__init__(env, obs_width=w, obs_height=h, window_width=64, window_height=64, params=params,
                          domain_rand=False)
    return env


_FAST_LOAD_INSTALLED = False


def _install_fast_texture_loader() -> None:
    """Replace MiniWorld's ``Texture.load`` by one that decodes PNGs with Pillow.

    MiniWorld converts every texture to RGBA through pyglet's pure-Python regex path, which
    takes about 2 s per 512 x 512 texture; Pillow + numpy does the same in milliseconds. The
    uploaded pixels are identical (same decoded PNG, rows bottom-up as OpenGL expects, same
    mipmaps and trilinear filtering).
    """
    global _FAST_LOAD_INSTALLED
    if _FAST_LOAD_INSTALLED:
        return
    from miniworld.opengl import Texture
    from PIL import Image

    def load(cls, tex_path):
        img = Image.open(tex_path).convert("RGBA")
        return _gl_texture(np.asarray(img))

    Texture.load = classmethod(load)
    _FAST_LOAD_INSTALLED = True


def _gl_texture(rgba: np.ndarray):
    """Upload an (H, W, 4) uint8 image (top row first) as a mipmapped OpenGL texture; returns a
    handle that MiniWorld's ``Texture`` wraps."""
    from ctypes import POINTER, byref

    from pyglet import gl

    class _Tex:
        def __init__(self, tex_id, width, height):
            self.target, self.id, self.width, self.height = gl.GL_TEXTURE_2D, tex_id, width, height

    data = np.ascontiguousarray(np.asarray(rgba, dtype=np.uint8)[::-1])
    h, w = data.shape[:2]
    tid = gl.GLuint(0)
    gl.glGenTextures(1, byref(tid))
    gl.glEnable(gl.GL_TEXTURE_2D)
    gl.glBindTexture(gl.GL_TEXTURE_2D, tid.value)
    gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 1)
    gl.glTexImage2D(gl.GL_TEXTURE_2D, 0, gl.GL_RGB, w, h, 0, gl.GL_RGBA, gl.GL_UNSIGNED_BYTE,
                    data.ctypes.data_as(POINTER(gl.GLubyte)))
    gl.glHint(gl.GL_GENERATE_MIPMAP_HINT, gl.GL_NICEST)
    gl.glGenerateMipmap(gl.GL_TEXTURE_2D)
    gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_MAG_FILTER, gl.GL_LINEAR)
    gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_MIN_FILTER, gl.GL_LINEAR_MIPMAP_LINEAR)
    gl.glBindTexture(gl.GL_TEXTURE_2D, 0)
    return _Tex(tid.value, w, h)


def _configure_camera(env, fov_deg: float, cam_height: float) -> None:
    a = env.agent
    a.cam_height, a.cam_fov_y, a.cam_fwd_disp, a.cam_pitch = float(cam_height), float(fov_deg), 0.0, 0.0


def render_views(env, location: np.ndarray, rotation: np.ndarray, *, progress: bool = False) -> np.ndarray:
    """Render the agent's view at each (x, y, heading); returns (N, H, W, 3) uint8."""
    n = len(rotation)
    h, w = env.obs_fb.height, env.obs_fb.width
    out = np.empty((n, h, w, 3), dtype=np.uint8)
    it = range(n)
    if progress:
        from pipeline.common.progress import bar as tqdm

        it = tqdm(it, desc="render", unit="view")
    for s in it:
        x, y = float(location[s, 0]), float(location[s, 1])
        env.agent.pos = np.array([x, 0.0, -y])
        env.agent.dir = math.radians(float(rotation[s]))
        out[s] = env.render_obs()
    return out


def enumerate_scene(
    spec: SceneSpec,
    *,
    seed: int,
    image_size: tuple[int, int] = DEFAULT_IMAGE_SIZE,
    fov_deg: float = DEFAULT_FOV_DEG,
    cam_height: float = DEFAULT_CAM_HEIGHT,
    wall_panels: str | bool = "none",
    name: str = "",
    progress: bool = False,
) -> RenderedScene:
    """Build ``spec``'s layout from ``numpy.random.default_rng(seed)`` and render every state.

    ``image_size`` is (H, W). ``wall_panels`` (one of :data:`PANEL_STYLES`) paints a
    non-repeating band along every wall (:func:`panel_textures`, from a generator of its own, so the
    layout and the states are the same either way). Returns observation, location, rotation, graph, the layout and
    attrs (str/int/float only, ready for HDF5) naming the source, seed, room and camera.
    """
    if fov_deg <= 0 or fov_deg >= 180:
        raise ValueError(f"fov_deg must lie in (0, 180); got {fov_deg}")
    rng = np.random.default_rng(seed)
    layout = build_layout(spec, rng)
    cells = free_cells_geometric(layout)
    if len(cells) == 0:
        raise RuntimeError("the scene has no free cell")
    layout.free_cells = cells
    location, rotation, graph = build_graph(cells, layout.wall_segments)

    style = panel_style(wall_panels)
    panels = (panel_textures(layout.wall_segments, np.random.default_rng(derive_seed(seed, "wall_panels")), style)
              if style != "none" else None)

    t0 = time.perf_counter()
    env = _make_env(layout, [(r.wall_tex, r.floor_tex, r.ceil_tex) for r in spec.rooms], image_size, panels)
    try:
        _configure_camera(env, fov_deg, cam_height)
        observation = render_views(env, location, rotation, progress=progress)
    finally:
        _close_env(env)
    seconds = time.perf_counter() - t0

    x0 = min(r[0] for r in layout.rooms)
    x1 = max(r[2] for r in layout.rooms)
    y0 = min(r[1] for r in layout.rooms)
    y1 = max(r[3] for r in layout.rooms)
    attrs: dict[str, Any] = {
        "source": "miniworld",
        "scene_name": name or spec.kind,
        "scene_kind": spec.kind,
        "note": ("procedural MiniWorld stand-in sized like the AI2-THOR scene of this name; "
                 "not the THOR scene"),
        "description": spec.description,
        "seed": int(seed),
        "miniworld_version": _miniworld_version(),
        "renderer": "pyglet/OpenGL via EGL (PYGLET_HEADLESS=true)",
        "grid_cell_m": float(CELL),
        "agent_radius_m": float(AGENT_RADIUS),
        "num_rooms": len(spec.rooms),
        "num_free_cells": int(len(cells)),
        "num_objects": len(layout.objects),
        "num_pictures": len(layout.pictures),
        "extent_m": f"{x0:g},{y0:g},{x1:g},{y1:g}",
        "camera_height_m": float(cam_height),
        "camera_fov_y_deg": float(fov_deg),
        "camera_pitch_deg": 0.0,
        "image_height": int(image_size[0]),
        "image_width": int(image_size[1]),
        "heading_convention": "degrees counter-clockwise from +x; turn right = -90, turn left = +90",
        "layout_json": layout.to_json(),
    }
    if panels is not None:
        attrs["wall_panels"] = len(panels)
    if style == "glyphs":  # stripes record no style, so their dumps keep the bytes they had
        attrs["wall_panel_style"] = style
    return RenderedScene(observation, location, rotation, graph, attrs, layout, seconds)


def _close_env(env) -> None:
    try:
        env.close()
    finally:
        win = getattr(env, "shadow_window", None)
        if win is not None:
            try:
                win.close()
            except Exception:  # pragma: no cover - best effort on teardown
                pass


def _miniworld_version() -> str:
    try:
        from importlib.metadata import version

        return version("miniworld")
    except Exception:  # pragma: no cover
        return "unknown"


def default_scene_names() -> list[str]:
    return list(SCENE_SPECS)


def get_spec(name: str) -> SceneSpec:
    """The spec of a default scene (or ``"tiny"``); unknown names list the valid ones."""
    if name == "tiny":
        return TINY_SPEC
    if name not in SCENE_SPECS:
        raise ValueError(f"unknown miniworld scene '{name}'; valid: {', '.join(sorted(SCENE_SPECS))}, tiny")
    return SCENE_SPECS[name]
