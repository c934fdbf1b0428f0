"""The checks a geometry built from shapes must pass before anything runs: each failure is
one :class:`~hydrosph.errors.ConfigError` naming the body and the field, with the fix.

* a body whose shape holds no particle at this dx;
* a clamp that holds none of its body's particles;
* two particles closer than dx/2: two bodies that overlap (subtract one from the other) or,
  inside one body, parts of a union whose lattices do not line up;
* a body reaching outside the walls (the box of the bodies shaped ``walls``, open sides
  aside);
* a body 100 times larger than every other (a length in mm where metres are meant).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .shapes import SIDES, Shape, Subtract, Union, Walls

#: a body this many times larger than the next largest is taken for a unit slip
UNIT_SLIP = 100.0


def _where(x) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in x) + ")"


def _has_walls(shape: Shape) -> list[Walls]:
    if isinstance(shape, Walls):
        return [shape]
    if isinstance(shape, Union):
        return [w for p in shape.parts for w in _has_walls(p)]
    if isinstance(shape, Subtract):
        return _has_walls(shape.a)
    return []


def check_geometry(bodies, shapes: dict[str, Shape], params, dx: float) -> None:
    """Raise :class:`ConfigError` for the first problem of the built ``bodies`` (see the
    module's list). ``shapes``: each body's shape by name; ``params``: the case's parameters
    (``params.bodies[name].clamp``)."""
    for b in bodies:
        if b.n == 0:
            raise ConfigError(f"case.bodies.{b.name}.shape: holds no particle at dx = {dx:g} m "
                              f"({shapes[b.name].name}): the shape is smaller than dx or "
                              f"everything in it was taken away; make it larger or dx finer")
        if params.bodies[b.name].clamp is not None and not np.any(b.fixed):
            raise ConfigError(f"case.bodies.{b.name}.clamp: holds none of the body's "
                              f"{b.n} particles; give a region that overlaps the body")
    check_units(shapes)
    _check_inside_walls(bodies, shapes)
    _check_overlap(bodies, dx)


def _check_overlap(bodies, dx: float) -> None:
    from scipy.spatial import cKDTree

    x = np.concatenate([b.x for b in bodies])
    owner = np.repeat(np.arange(len(bodies)), [b.n for b in bodies])
    pairs = cKDTree(x).query_pairs(0.5 * dx, output_type="ndarray")
    if not len(pairs):
        return
    i, j = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))][0]
    a, b = bodies[owner[i]].name, bodies[owner[j]].name
    if a == b:
        raise ConfigError(f"case.bodies.{a}.shape: two of its particles are closer than dx/2 "
                          f"at {_where(x[i])}: the parts of a union fill their own lattices, "
                          f"and these do not line up; put the parts' corners on one dx grid "
                          f"(or let them not overlap)")
    raise ConfigError(f"case.bodies.{b}.shape: overlaps body '{a}' at {_where(x[i])} "
                      f"(particles closer than dx/2); subtract one from the other, e.g. "
                      f"shape: {{subtract: [..., {a}]}} (a rectangle is filled with "
                      f"round(size / dx) rows: a size that is not a multiple of dx overhangs "
                      f"its box by up to dx/2)")


def _check_inside_walls(bodies, shapes) -> None:
    walls = {n: w for n, s in shapes.items() for w in _has_walls(s)}
    if not walls:
        return
    lo = np.min([w.bounds()[0] for w in walls.values()], axis=0)
    hi = np.max([w.bounds()[1] for w in walls.values()], axis=0)
    for w in walls.values():  # an open side does not hold anything in
        for side in w.open:
            axis, sign = SIDES[side]
            (hi if sign > 0 else lo)[axis] = np.inf if sign > 0 else -np.inf
    for b in bodies:
        if b.name in walls:
            continue
        out = np.flatnonzero(np.any((b.x < lo) | (b.x > hi), axis=1))
        if out.size:
            raise ConfigError(f"case.bodies.{b.name}.shape: {out.size} of its particles lie "
                              f"outside the walls (bodies {', '.join(walls)}), the first at "
                              f"{_where(b.x[out[0]])}; move it inside or widen the walls")


def check_units(shapes: dict[str, Shape]) -> None:
    """A body :data:`UNIT_SLIP` times larger than the next largest is refused (from the
    shapes alone: the estimate checks it before counting particles)."""
    if len(shapes) < 2:
        return
    sizes = sorted(((s.size(), n) for n, s in shapes.items()), reverse=True)
    (big, name), (next_, other) = sizes[0], sizes[1]
    if next_ > 0 and big >= UNIT_SLIP * next_:
        raise ConfigError(f"case.bodies.{name}.shape: {big:.4g} m across, {big / next_:.0f} "
                          f"times the next largest body ('{other}', {next_:.4g} m): a length "
                          f"in mm where metres are meant? (an outline file takes `scale: "
                          f"0.001`)")
