"""Closed outlines read from files: a CSV of vertices, a DXF polyline (ezdxf), an SVG path
(svgelements). Each reader returns the (m, 2) vertices in order, in the file's units; every
failure is a ``ValueError`` whose message says what is wrong with the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: points per SVG path segment that is a curve (lines and polylines keep their vertices)
SVG_CURVE_POINTS = 64


def read_outline(path: str | Path) -> np.ndarray:
    """The vertices of the one closed outline in ``path`` (by its suffix: .csv, .dxf, .svg)."""
    path = Path(path)
    readers = {".csv": _csv, ".txt": _csv, ".dxf": _dxf, ".svg": _svg}
    reader = readers.get(path.suffix.lower())
    if reader is None:
        raise ValueError(f"{path.name}: unknown outline format {path.suffix or '(no suffix)'!r};"
                         f" give a .csv of vertices, a .dxf with one closed polyline or an .svg"
                         f" with one closed path")
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    try:
        v = reader(path)
    except ValueError:
        raise
    except Exception as exc:  # the libraries' own errors on a damaged file
        raise ValueError(f"{path.name}: not a readable {path.suffix[1:].upper()} file "
                         f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})"
                         ) from None
    if len(v) < 3:
        raise ValueError(f"{path.name}: the outline has {len(v)} vertices; a closed outline "
                         f"needs at least 3")
    return v


def numeric_rows(path, what: str, separators: str = ",") -> list[tuple[int, list[float]]]:
    """(line number, numbers) of each row of a small CSV file: blank and ``#`` lines skipped,
    lines before the first row of numbers taken for a header; a later line that is not
    numbers is a ``ValueError`` naming it (``what``: what a row should be)."""
    rows = []
    for k, line in enumerate(Path(path).read_text(errors="replace").splitlines(), 1):
        for sep in separators[1:]:
            line = line.replace(sep, separators[0])
        cells = [c.strip() for c in line.split(separators[0]) if c.strip()]
        if not cells or line.lstrip().startswith("#"):
            continue
        try:
            rows.append((k, [float(c) for c in cells]))
        except ValueError:
            if rows:
                raise ValueError(f"line {k}: {line.strip()[:60]!r} is not {what}") from None
    return rows


def _csv(path: Path) -> np.ndarray:
    """Two columns x, y (a header line allowed); the last vertex joins the first."""
    try:
        rows = numeric_rows(path, "two numbers x, y", separators=",;")
    except ValueError as exc:
        raise ValueError(f"{path.name} {exc}") from None
    for k, values in rows:
        if len(values) != 2:
            raise ValueError(f"{path.name} line {k}: {len(values)} numbers; give two, x and y")
    v = np.asarray([values for _, values in rows], dtype=np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{path.name}: a vertex is NaN or infinite")
    return v


def _dxf(path: Path) -> np.ndarray:
    import ezdxf

    doc = ezdxf.readfile(str(path))
    lines = [e for e in doc.modelspace() if e.dxftype() in ("LWPOLYLINE", "POLYLINE")]
    closed = [e for e in lines if e.closed or _ends_meet(_dxf_points(e))]
    if not closed:
        what = f"{len(lines)} open polylines" if lines else "no polyline"
        raise ValueError(f"{path.name}: {what} and no closed one; the outline must be one "
                         f"closed LWPOLYLINE or POLYLINE (close it in the CAD program)")
    if len(closed) > 1:
        raise ValueError(f"{path.name}: {len(closed)} closed polylines; give one outline per "
                         f"file (a union of several shapes is `union: [...]`)")
    return _dxf_points(closed[0])


def _dxf_points(entity) -> np.ndarray:
    if entity.dxftype() == "LWPOLYLINE":
        return np.array([(p[0], p[1]) for p in entity.get_points("xy")], dtype=np.float64)
    return np.array([(v.dxf.location.x, v.dxf.location.y) for v in entity.vertices],
                    dtype=np.float64)


def _ends_meet(v: np.ndarray) -> bool:
    return len(v) > 2 and bool(np.allclose(v[0], v[-1]))


def _svg(path: Path) -> np.ndarray:
    """The one closed path, its y axis turned up (SVG's points down)."""
    import svgelements as se

    svg = se.SVG.parse(str(path))
    paths = [e for e in svg.elements() if isinstance(e, se.Shape) and not isinstance(e, se.Group)]
    closed = []
    for shape in paths:
        p = se.Path(shape)
        segs = list(p.segments())
        if any(isinstance(s, se.Close) for s in segs) or (
                len(segs) > 2 and segs[-1].end is not None and segs[0].end is not None
                and abs(segs[-1].end - segs[0].end) < 1e-12):
            closed.append(p)
    if not closed:
        raise ValueError(f"{path.name}: {len(paths)} shapes, none closed; the outline must be "
                         f"one closed path (ending with Z)")
    if len(closed) > 1:
        raise ValueError(f"{path.name}: {len(closed)} closed shapes; give one outline per file")
    pts = []
    for seg in closed[0].segments():
        if isinstance(seg, (se.Move, se.Close)) or seg.end is None:
            continue
        if isinstance(seg, se.Line):
            pts.append((seg.end.x, seg.end.y))
        else:
            for t in np.linspace(0.0, 1.0, SVG_CURVE_POINTS + 1)[1:]:
                q = seg.point(t)
                pts.append((q.x, q.y))
    v = np.asarray(pts, dtype=np.float64)
    v[:, 1] = -v[:, 1]
    return v
