"""Shapes as config: the YAML forms of :mod:`hydrosph.geometry.shapes`, validated by pydantic.

A shape is a mapping with one key::

    rectangle: [x0, y0, x1, y1]
    circle: {centre: [x, y], radius: r}
    annulus: {centre: [x, y], inner: r0, outer: r1}
    polygon: [[x, y], [x, y], ...]           # in order around the outline, >= 3 vertices
    file: outline.dxf                        # or {path: ..., scale: 0.001, offset: [x, y]}
    union: [SHAPE, SHAPE, ...]
    subtract: [SHAPE, SHAPE]                 # the first less the second
    walls: {around: SHAPE, layers: 3, open: [top]}

and, where a shape is expected inside ``union``, ``subtract`` or ``walls.around``, the name of
a body stands for that body's shape. A ``file`` is read when the config is validated (relative
to the config's folder), so an unreadable, open or self-crossing outline is refused with the
field named; the resolved config keeps its absolute path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import Discriminator, Field, Tag, field_validator, model_validator

from ..params import Params
from .shapes import SIDES, Annulus, Polygon, Rectangle, Shape, Subtract, Walls
from .shapes import Union as UnionShape

Point = tuple[float, float]


def _key(value: Any) -> str | None:
    if isinstance(value, str):
        return "name"
    if isinstance(value, dict) and len(value) == 1:
        return next(iter(value))
    if isinstance(value, Params):
        return next(iter(type(value).model_fields))
    return None


class RectangleSpec(Params):
    rectangle: tuple[float, float, float, float] = Field(
        description="corners (x0, y0, x1, y1) [m], x0 < x1, y0 < y1")

    @field_validator("rectangle")
    @classmethod
    def _ordered(cls, v):
        if not (v[0] < v[2] and v[1] < v[3]):
            raise ValueError(f"give [x0, y0, x1, y1] with x0 < x1 and y0 < y1, got {list(v)}")
        return v

    def build(self, dx, named):
        return Rectangle(*self.rectangle)


class CircleArgs(Params):
    centre: Point = Field(description="centre (x, y) [m]")
    radius: float = Field(gt=0, description="radius [m]")


class CircleSpec(Params):
    circle: CircleArgs

    def build(self, dx, named):
        return Annulus(self.circle.centre, 0.0, self.circle.radius)


class AnnulusArgs(Params):
    centre: Point = Field(description="centre (x, y) [m]")
    inner: float = Field(ge=0, description="inner radius [m]")
    outer: float = Field(gt=0, description="outer radius [m], above inner")

    @model_validator(mode="after")
    def _radii(self):
        if self.inner >= self.outer:
            raise ValueError(f"inner ({self.inner:g}) must be smaller than outer "
                             f"({self.outer:g})")
        return self


class AnnulusSpec(Params):
    annulus: AnnulusArgs

    def build(self, dx, named):
        a = self.annulus
        return Annulus(a.centre, a.inner, a.outer)


class PolygonSpec(Params):
    polygon: list[Point] = Field(min_length=3, description="vertices ((x, y), ...) [m] in "
                                 "order around the outline (the last joins the first)")

    @field_validator("polygon")
    @classmethod
    def _simple(cls, v):
        Polygon(v)  # raises ValueError naming what is wrong
        return v

    def build(self, dx, named):
        return Polygon(self.polygon)


class FileArgs(Params):
    path: str = Field(description="outline file: .csv (x, y rows), .dxf (one closed "
                      "polyline) or .svg (one closed path); relative to the config's folder")
    scale: float = Field(1.0, gt=0, description="metres per unit of the file (0.001: mm)")
    offset: Point = Field((0.0, 0.0), description="added after scaling [m]")

    @field_validator("path")
    @classmethod
    def _readable(cls, v):
        from ..config import config_relative
        from .outlines import read_outline

        p = config_relative(v)
        Polygon(read_outline(p), name=p.name)
        return str(p.resolve())

    def vertices(self) -> np.ndarray:
        from .outlines import read_outline

        return read_outline(self.path) * self.scale + np.asarray(self.offset)


class FileSpec(Params):
    file: FileArgs = Field(description="an outline file (its path), or {path, scale, offset}")

    @field_validator("file", mode="before")
    @classmethod
    def _args(cls, v):
        return {"path": v} if isinstance(v, str) else v

    def build(self, dx, named):
        return Polygon(self.file.vertices(), name=Path(self.file.path).name)


class UnionSpec(Params):
    union: list["ShapeRef"] = Field(min_length=1, description="shapes (or body names)")

    def build(self, dx, named):
        return UnionShape([build_shape(s, dx, named) for s in self.union])


class SubtractSpec(Params):
    subtract: tuple["ShapeRef", "ShapeRef"] = Field(
        description="(a, b): a less b (shapes or body names)")

    def build(self, dx, named):
        return Subtract(*(build_shape(s, dx, named) for s in self.subtract))


class WallsArgs(Params):
    around: "ShapeRef" = Field(description="the shape (or body name) whose outline the walls "
                               "line, from outside")
    layers: int = Field(3, ge=1, le=20, description="rows of wall particles [1] (>= the "
                        "kernel support / dx: 3 for the cubic spline with h = 1.3 dx)")
    open: list[Literal[tuple(SIDES)]] = Field(  # type: ignore[valid-type]
        default_factory=list, description="sides left without wall: top, bottom, left, right")


class WallsSpec(Params):
    walls: WallsArgs

    def build(self, dx, named):
        w = self.walls
        return Walls(build_shape(w.around, dx, named), w.layers, dx, w.open)


_SHAPES = {"rectangle": RectangleSpec, "circle": CircleSpec, "annulus": AnnulusSpec,
           "polygon": PolygonSpec, "file": FileSpec, "union": UnionSpec,
           "subtract": SubtractSpec, "walls": WallsSpec}
_ERROR = ("a shape is a mapping with one key, one of " + ", ".join(_SHAPES)
          + " (where a shape is inside union, subtract or walls: also a body's name)")

ShapeSpec = Annotated[Union[tuple(Annotated[m, Tag(k)] for k, m in _SHAPES.items())],
                      Discriminator(_key, custom_error_type="shape", custom_error_message=_ERROR)]
ShapeRef = Annotated[Union[tuple([Annotated[str, Tag("name")]] + [
    Annotated[m, Tag(k)] for k, m in _SHAPES.items()])],
    Discriminator(_key, custom_error_type="shape", custom_error_message=_ERROR)]

for _m in (UnionSpec, SubtractSpec, WallsArgs):
    _m.model_rebuild()


def build_shape(spec, dx: float, named: dict[str, Shape]) -> Shape:
    """The :class:`~hydrosph.geometry.shapes.Shape` of a spec (or of a body's name)."""
    if isinstance(spec, str):
        return named[spec]
    return spec.build(dx, named)


def names_in(spec) -> list[str]:
    """The body names a spec refers to (inside union, subtract, walls.around)."""
    if isinstance(spec, str):
        return [spec]
    if isinstance(spec, UnionSpec):
        return [n for s in spec.union for n in names_in(s)]
    if isinstance(spec, SubtractSpec):
        return [n for s in spec.subtract for n in names_in(s)]
    if isinstance(spec, WallsSpec):
        return names_in(spec.walls.around)
    return []
