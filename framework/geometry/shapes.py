"""Shapes: regions of space that answer "is this point inside" and "sample me at dx".

Every shape works in its own dimension (``dim``; the 2D shapes here, 3D ones add ``box``,
``cylinder``, ``sphere`` and surface meshes with the same four methods):

* ``contains(x)``: (n, dim) points -> (n,) bool, the region's inside test;
* ``bounds()``: the (lo, hi) corners of its bounding box [m];
* ``sample(dx, lattice, offset)``: the particle positions that fill it, (n, dim) [m];
* ``count(dx, lattice)``: about how many ``sample`` makes (exact for rectangles, circles and
  annuli on the square lattice), without making them; ``thickness()``: its thinnest size [m]
  (the preflight's "particles across" rule).

The lattices. A shape fills a lattice of spacing ``dx`` anchored on itself, so that a body
is body-fitted where the shape allows it: a rectangle on the cell-centred lattice of its own
corner (round(width/dx) columns, the first at dx/2 from its edge), a circle or an annulus on
the lattice through its centre, a polygon on the cell-centred lattice of its bounding box's
corner. ``lattice="hexagonal"`` puts every other row dx/2 to the side, rows sqrt(3)/2 dx
apart (volume per particle sqrt(3)/2 dx^2); ``offset`` shifts the lattice [m].

Shape algebra: ``Union`` fills each part on its own lattice, a later part leaving out what an
earlier one holds (parts whose corners sit on one dx grid join without a seam; the geometry
checks refuse particles closer than dx/2, a seam of misaligned parts); ``Subtract(a, b)``
keeps the sites of ``a`` outside ``b``. ``Walls(around, layers, open)``: ``layers`` rows of
wall particles outside a shape's outline, except on its ``open`` sides.
"""

from __future__ import annotations

import math

import numpy as np

#: the sides of a shape's bounding box by name: (axis, +1 for the upper side, -1 the lower)
SIDES = {"left": (0, -1), "right": (0, 1), "bottom": (1, -1), "top": (1, 1),
         "front": (2, -1), "back": (2, 1)}
LATTICES = ("square", "hexagonal")
#: sites within this fraction of dx of a boundary are decided as the lattice generators of
#: the shipped cases decide them (a ring keeps r >= inner - 1e-9 dx, r < outer - 1e-9 dx)
_TOL = 1e-9


def cell_volume(dx: float, lattice: str = "square", dim: int = 2) -> float:
    """The volume per particle of a lattice [m^dim]: dx^dim, or sqrt(3)/2 dx^2 (hexagonal)."""
    return dx ** dim * (math.sqrt(3.0) / 2.0 if lattice == "hexagonal" else 1.0)


def lattice_sites(lo, hi, dx: float, anchor, shift: float = 0.5, lattice: str = "square",
                  offset=None) -> np.ndarray:
    """The sites ``anchor + (i + shift) dx`` (per axis) inside the box [lo, hi], row by row
    (x fastest). Hexagonal: rows ``sqrt(3)/2 dx`` apart, odd rows moved dx/2 along x."""
    lo, hi, anchor = (np.asarray(a, dtype=np.float64) for a in (lo, hi, anchor))
    if offset is not None:
        anchor = anchor + np.asarray(offset, dtype=np.float64)
    dim = lo.size
    steps = np.full(dim, dx)
    if lattice == "hexagonal":
        steps[1] = dx * math.sqrt(3.0) / 2.0
    axes = []
    for k in range(dim):
        first = math.floor((lo[k] - anchor[k]) / steps[k] - shift) - 1
        last = math.ceil((hi[k] - anchor[k]) / steps[k] - shift) + 1
        axes.append(anchor[k] + (np.arange(first, last + 1) + shift) * steps[k])
    grids = list(np.meshgrid(*axes, indexing="xy") if dim == 2 else
                 np.meshgrid(*axes, indexing="ij"))
    if lattice == "hexagonal":
        rows = np.round((grids[1] - anchor[1]) / steps[1] - shift).astype(np.int64)
        grids[0] = grids[0] + np.where(rows % 2 == 1, 0.5 * dx, 0.0)
    pts = np.column_stack([g.ravel() for g in grids])
    keep = np.all((pts >= lo - _TOL * dx) & (pts <= hi + _TOL * dx), axis=1)
    return pts[keep]


class Shape:
    """A region of space. Subclasses give ``contains``, ``bounds`` and a ``name`` for
    messages; ``sample``, ``count`` and ``thickness`` have general defaults."""

    dim = 2
    #: where the shape's own lattice is anchored, and the shift (0.5: cell-centred)
    shift = 0.5

    def contains(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def anchor(self) -> np.ndarray:
        return self.bounds()[0]

    def sample(self, dx: float, lattice: str = "square", offset=None) -> np.ndarray:
        """Lattice sites inside the shape, (n, dim) [m]."""
        lo, hi = self.bounds()
        pts = lattice_sites(lo, hi, dx, self.anchor(), self.shift, lattice, offset)
        return pts[self.contains(pts)]

    def distance(self, x: np.ndarray) -> np.ndarray:
        """Signed distance to the outline [m]: positive inside, negative outside (exact for
        rectangles, annuli and polygons; a bound for unions and subtractions)."""
        raise NotImplementedError(f"{self.name}: no distance to its outline (it cannot be "
                                  f"packed)")

    def size(self) -> float:
        """The largest side of the bounding box [m]."""
        lo, hi = self.bounds()
        return float(np.max(hi - lo))

    def volume(self) -> float:
        """The shape's area (2D) or volume [m^dim], for counts."""
        lo, hi = self.bounds()
        return float(np.prod(hi - lo))

    def count(self, dx: float, lattice: str = "square") -> int:
        """About how many particles ``sample`` makes: volume / cell volume."""
        return max(1, int(round(self.volume() / cell_volume(dx, lattice, self.dim))))

    def thickness(self) -> float:
        """The thinnest size [m]: the bounding box's smallest side unless a shape knows more."""
        lo, hi = self.bounds()
        return float(np.min(hi - lo))

    def __repr__(self) -> str:
        return self.name


class Rectangle(Shape):
    """The box [x0, x1] x [y0, y1]. On the square lattice it is filled as the shipped cases
    fill their blocks: round(width/dx) x round(height/dx) cell-centred sites from (x0, y0)
    (at least one row each way)."""

    def __init__(self, x0: float, y0: float, x1: float, y1: float):
        self.x0, self.y0, self.x1, self.y1 = (float(v) for v in (x0, y0, x1, y1))
        self.name = f"rectangle [{x0:g}, {y0:g}, {x1:g}, {y1:g}]"

    def contains(self, x):
        x = np.asarray(x, dtype=np.float64)
        return (x[:, 0] >= self.x0) & (x[:, 0] <= self.x1) & (x[:, 1] >= self.y0) & \
            (x[:, 1] <= self.y1)

    def bounds(self):
        return np.array([self.x0, self.y0]), np.array([self.x1, self.y1])

    def distance(self, x):
        x = np.asarray(x, dtype=np.float64)
        inside = np.minimum.reduce([x[:, 0] - self.x0, self.x1 - x[:, 0], x[:, 1] - self.y0,
                                    self.y1 - x[:, 1]])
        ox = np.maximum.reduce([self.x0 - x[:, 0], x[:, 0] - self.x1, np.zeros(len(x))])
        oy = np.maximum.reduce([self.y0 - x[:, 1], x[:, 1] - self.y1, np.zeros(len(x))])
        return np.where(inside >= 0, inside, -np.hypot(ox, oy))

    def shape_counts(self, dx: float) -> tuple[int, int]:
        return (max(1, int(round((self.x1 - self.x0) / dx))),
                max(1, int(round((self.y1 - self.y0) / dx))))

    def sample(self, dx, lattice="square", offset=None):
        if lattice != "square" or offset is not None:
            return super().sample(dx, lattice, offset)
        nx, ny = self.shape_counts(dx)
        X, Y = np.meshgrid(self.x0 + (np.arange(nx) + 0.5) * dx,
                           self.y0 + (np.arange(ny) + 0.5) * dx, indexing="xy")
        return np.column_stack([X.ravel(), Y.ravel()])

    def count(self, dx, lattice="square"):
        if lattice != "square":
            return super().count(dx, lattice)
        nx, ny = self.shape_counts(dx)
        return nx * ny


class Annulus(Shape):
    """The ring inner <= r < outer about ``centre`` (``inner = 0``: a disc), filled on the
    square lattice through its centre, as the rubber rings are."""

    shift = 0.0

    def __init__(self, centre, inner: float, outer: float):
        self.centre = np.asarray(centre, dtype=np.float64)
        self.inner, self.outer = float(inner), float(outer)
        c = ", ".join(f"{v:g}" for v in self.centre)
        self.name = (f"annulus (centre [{c}], inner {inner:g}, outer {outer:g})" if inner > 0
                     else f"circle (centre [{c}], radius {outer:g})")

    def _radius_inside(self, r: np.ndarray, dx: float = 0.0) -> np.ndarray:
        keep = r < self.outer - _TOL * dx
        return keep & (r >= self.inner - _TOL * dx) if self.inner > 0 else keep

    def contains(self, x):
        d = np.asarray(x, dtype=np.float64) - self.centre
        return self._radius_inside(np.sqrt(np.sum(d * d, axis=1)))

    def bounds(self):
        return self.centre - self.outer, self.centre + self.outer

    def distance(self, x):
        d = np.asarray(x, dtype=np.float64) - self.centre
        r = np.sqrt(np.sum(d * d, axis=1))
        return np.minimum(self.outer - r, r - self.inner) if self.inner > 0 else self.outer - r

    def anchor(self):
        return self.centre

    def sample(self, dx, lattice="square", offset=None):
        if lattice != "square" or offset is not None:
            return super().sample(dx, lattice, offset)
        k = int(np.ceil(self.outer / dx)) + 1
        i = np.arange(-k, k + 1) * dx
        X, Y = np.meshgrid(i, i, indexing="xy")
        keep = self._radius_inside(np.hypot(X, Y), dx)
        return np.column_stack([X[keep], Y[keep]]) + self.centre

    def volume(self):
        return math.pi * (self.outer ** 2 - self.inner ** 2)

    def thickness(self):
        return self.outer - self.inner if self.inner > 0 else 2.0 * self.outer


def Circle(centre, radius: float) -> Annulus:
    """The disc r < radius about ``centre``: an :class:`Annulus` with no hole."""
    return Annulus(centre, 0.0, radius)


class Polygon(Shape):
    """A simple closed polygon (vertices in order, the last joined to the first); the inside
    test and the measures are shapely's. Raises ``ValueError`` for fewer than 3 vertices or a
    polygon that crosses itself (naming where)."""

    def __init__(self, vertices, name: str | None = None):
        import shapely

        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices [x, y], got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("a polygon's vertices must be finite numbers")
        if np.allclose(v[0], v[-1]):
            v = v[:-1]
        self.vertices = v
        self.poly = shapely.Polygon(v)
        if not self.poly.is_valid:
            why = shapely.is_valid_reason(self.poly)
            raise ValueError(f"the polygon is not simple: {why} (its edges cross or touch; "
                             f"list the vertices in order around the outline)")
        if self.poly.area <= 0:
            raise ValueError("the polygon has no area")
        self.name = name or f"polygon of {len(v)} vertices"

    def contains(self, x):
        import shapely

        x = np.asarray(x, dtype=np.float64)
        return shapely.contains_xy(self.poly, x[:, 0], x[:, 1])

    def bounds(self):
        b = self.poly.bounds
        return np.array(b[:2]), np.array(b[2:])

    def distance(self, x):
        import shapely

        x = np.asarray(x, dtype=np.float64)
        d = shapely.distance(self.poly.exterior, shapely.points(x))
        return np.where(self.contains(x), d, -d)

    def volume(self):
        return float(self.poly.area)

    def thickness(self):
        """Twice the radius of the largest inscribed circle (a thin plate: its thickness)."""
        import shapely

        return 2.0 * float(shapely.maximum_inscribed_circle(self.poly).length)


class Union(Shape):
    """Every point of any part. Sampled part by part, each on its own lattice, a later part
    leaving out what an earlier part holds."""

    def __init__(self, parts: list[Shape]):
        if not parts:
            raise ValueError("a union needs at least one shape")
        self.parts = list(parts)
        self.dim = parts[0].dim
        self.name = "union of " + ", ".join(p.name for p in parts)

    def contains(self, x):
        return np.logical_or.reduce([p.contains(x) for p in self.parts])

    def bounds(self):
        lo = np.min([p.bounds()[0] for p in self.parts], axis=0)
        return lo, np.max([p.bounds()[1] for p in self.parts], axis=0)

    def distance(self, x):
        return np.maximum.reduce([p.distance(x) for p in self.parts])

    def sample(self, dx, lattice="square", offset=None):
        out = []
        for k, part in enumerate(self.parts):
            pts = part.sample(dx, lattice, offset)
            for earlier in self.parts[:k]:
                pts = pts[~earlier.contains(pts)]
            out.append(pts)
        return np.concatenate(out)

    def volume(self):
        return sum(p.volume() for p in self.parts)

    def count(self, dx, lattice="square"):
        return sum(p.count(dx, lattice) for p in self.parts)

    def thickness(self):
        return max(p.thickness() for p in self.parts)


class Subtract(Shape):
    """The points of ``a`` outside ``b``; sampled on ``a``'s lattice."""

    def __init__(self, a: Shape, b: Shape):
        self.a, self.b, self.dim = a, b, a.dim
        self.name = f"{a.name} less {b.name}"

    def contains(self, x):
        return self.a.contains(x) & ~self.b.contains(x)

    def distance(self, x):
        return np.minimum(self.a.distance(x), -self.b.distance(x))

    def bounds(self):
        return self.a.bounds()

    def sample(self, dx, lattice="square", offset=None):
        pts = self.a.sample(dx, lattice, offset)
        return pts[~self.b.contains(pts)]

    def volume(self):
        return self.a.volume()

    def count(self, dx, lattice="square"):
        return self.a.count(dx, lattice)

    def thickness(self):
        return self.a.thickness()


class Walls(Shape):
    """``layers`` rows of wall particles outside the outline of ``around``, ``thickness`` =
    layers x dx thick, left out on its ``open`` sides (names of :data:`SIDES`: beyond the
    bounding box's top, ...). A site belongs to the walls when it is outside ``around`` and
    within ``thickness`` of it along every axis (the corners are filled square, as a tank's
    are). Sampled on the lattice of ``around``, so the walls line up with what fills it; a
    rectangle's walls are its floor, left, right and top bands, built as the shipped tanks
    build theirs."""

    def __init__(self, around: Shape, layers: int, dx: float, open=()):
        self.around, self.layers, self.dx = around, int(layers), float(dx)
        self.open = tuple(open)
        self.dim, self.shift = around.dim, around.shift
        self.name = (f"walls ({layers} layers) around {around.name}"
                     + (f", open {', '.join(self.open)}" if self.open else ""))

    @property
    def t(self) -> float:
        return self.layers * self.dx

    def anchor(self):
        return self.around.anchor()

    def bounds(self):
        lo, hi = self.around.bounds()
        lo, hi = lo - self.t, hi + self.t
        for side in self.open:
            axis, sign = SIDES[side]
            (hi if sign > 0 else lo)[axis] = (self.around.bounds()[1 if sign > 0 else 0])[axis]
        return lo, hi

    def _not_open(self, x: np.ndarray) -> np.ndarray:
        keep = np.ones(len(x), dtype=bool)
        lo, hi = self.around.bounds()
        for side in self.open:
            axis, sign = SIDES[side]
            keep &= (x[:, axis] <= hi[axis]) if sign > 0 else (x[:, axis] >= lo[axis])
        return keep

    def contains(self, x):
        x = np.asarray(x, dtype=np.float64)
        out = ~self.around.contains(x) & self._not_open(x)
        idx = np.flatnonzero(out)
        near = np.zeros(len(idx), dtype=bool)
        steps = np.linspace(-self.t, self.t, 4 * self.layers + 1)
        grids = np.meshgrid(*[steps] * self.dim, indexing="ij")
        for d in np.column_stack([g.ravel() for g in grids]):
            todo = ~near
            if not todo.any():
                break
            near[todo] = self.around.contains(x[idx[todo]] + d)
        out[idx] = near
        return out

    def _rectangles(self) -> list[Rectangle]:
        """A rectangle's walls as bands: floor, left, right, top (the corners in the floor and
        the top), as ``tank_walls`` builds them."""
        r, t = self.around, self.t
        closed = {s: s not in self.open for s in ("left", "right", "bottom", "top")}
        x0 = r.x0 - (t if closed["left"] else 0.0)
        x1 = r.x1 + (t if closed["right"] else 0.0)
        bands = []
        if closed["bottom"]:
            bands.append(Rectangle(x0, r.y0 - t, x1, r.y0))
        if closed["left"]:
            bands.append(Rectangle(x0, r.y0, r.x0, r.y1))
        if closed["right"]:
            bands.append(Rectangle(r.x1, r.y0, x1, r.y1))
        if closed["top"]:
            bands.append(Rectangle(x0, r.y1, x1, r.y1 + t))
        return bands

    def sample(self, dx, lattice="square", offset=None):
        if isinstance(self.around, Rectangle) and lattice == "square" and offset is None:
            bands = self._rectangles()
            return np.concatenate([b.sample(dx) for b in bands]) if bands else \
                np.empty((0, self.dim))
        lo, hi = self.bounds()
        pts = lattice_sites(lo, hi, dx, self.anchor(), self.shift, lattice, offset)
        return pts[self.contains(pts)]

    def count(self, dx, lattice="square"):
        if isinstance(self.around, Rectangle) and lattice == "square":
            return sum(b.count(dx) for b in self._rectangles())
        lo, hi = self.bounds()
        return max(1, int(round((float(np.prod(hi - lo)) - self.around.volume())
                                / cell_volume(dx, lattice, self.dim))))

    def volume(self):
        lo, hi = self.bounds()
        return float(np.prod(hi - lo)) - self.around.volume()

    def thickness(self):
        return self.t
