"""A term's bodies against the contract, checked when its pass is set up.

:func:`diagnose` turns a driver that does not compile into one message naming the body at
fault, its file and line and what is wrong: the wrong number of values returned, a constant
its term does not give, or numba's own first lines when it does not compile on its own.
:func:`check_symmetries` probes, on a few real neighbour pairs, the ``pair_symmetry`` a term
declares where the half-pair driver relies on it.
"""

from __future__ import annotations

import dis
import inspect
import re

import numba
import numpy as np
from numba.core import types
from numba.core.errors import NumbaError

from .codegen import PassSpec
from ..errors import PluginError

_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def where(cls) -> str:
    """file:line of a class (its module where it has no source file)."""
    try:
        lines, first = inspect.getsourcelines(cls)
        return f"{inspect.getsourcefile(cls)}:{first}"
    except (OSError, TypeError):
        return getattr(cls, "__module__", "?")


def _body_where(body) -> str:
    """file:line of a jitted body's own Python function: its ``def`` line (below any
    decorator), a lambda's line."""
    fn = getattr(body, "py_func", body)
    code = getattr(fn, "__code__", None)
    if code is None:
        return where(body)
    line = code.co_firstlineno
    try:
        lines, first = inspect.getsourcelines(fn)
        line = next((first + k for k, text in enumerate(lines)
                     if text.lstrip().startswith(("def ", "async def "))), line)
    except (OSError, TypeError):
        pass
    return f"{code.co_filename}:{line}"


#: numba's spelling of the field arrays' namedtuple type (a few hundred characters)
_FIELDS_TYPE = re.compile(r"Fields__\w+\((?:[^()]|\([^()]*\))*\)")


def _first_lines(exc: Exception, n: int = 6) -> str:
    text = _FIELDS_TYPE.sub("f (the field arrays)", _ANSI.sub("", str(exc))).strip().splitlines()
    return " | ".join(line.strip() for line in text[:n] if line.strip())


def _declared(spec: PassSpec, names) -> str:
    fields = spec.plan.fields
    return ", ".join(f"{n} ({fields[n].ncomp})" for n in names) or "nothing"


def diagnose(cp, f, exc: Exception) -> str:
    """Find the body that breaks the driver's compilation; one message naming it."""
    spec = cp.spec
    ftype = numba.typeof(f)
    if spec.pass_.kind == "pair":
        for name in ("w", "dwdr"):
            problem = _check_body(getattr(spec.kernel, name), (types.float64,) * 2, None)
            if problem is not None:
                return (f"kernel '{spec.kernel.type}' ({_body_where(getattr(spec.kernel, name))}"
                        f"): its `{name}(r, h)` function {problem[1]}")
    for k, t in enumerate(spec.pass_.terms):
        const = _constants_tuple(cp, k)
        for what, body, args, names in _bodies(spec, k, t, ftype, numba.typeof(const)):
            problem = _check_body(body, args, spec.ncomp(names))
            if problem is not None:
                return _body_message(t, what, body, problem, spec, names, cp.consts[k])
    terms = ", ".join(f"'{t.name}'" for t in spec.pass_.terms)
    return (f"the {spec.pass_.stage} pass (terms {terms}) does not compile: "
            f"{_first_lines(exc)}")


def _bodies(spec: PassSpec, k: int, t, ftype, ctype) -> list[tuple]:
    """(what, body, argument types, names of the values it returns) of term k's bodies."""
    if spec.pass_.kind != "pair":
        return [("particle", t.cls.particle, (types.intp, ftype, ctype), spec.outputs(k))]
    out = [("pair", t.cls.pair, (types.intp, types.int64) + (types.float64,) * 6 + (ftype, ctype),
            (*t.cls.writes, *t.cls.overrides, *t.cls.accumulates))]
    if t.cls.finish is not None:
        own = (*t.cls.writes, *t.cls.overrides)
        out.append(("finish", t.cls.finish, (types.intp, types.UniTuple(
            types.float64, spec.ncomp(own)), ftype, ctype), own))
    return out


def _body_message(t, what: str, body, problem: tuple[str, str], spec: PassSpec, names,
                  consts: dict) -> str:
    """One line for a body that fails on its own: a wrong return value, a constant the term
    does not give, or numba's first lines."""
    kind, text = problem
    where = f"term '{t.name}' ({_body_where(body)}): its `{what}` function"
    if kind == "return":
        return (f"{where} {text}; it must return a tuple of floats, the components of "
                f"{_declared(spec, names)}, in declaration order")
    missing = _missing_constants(body, consts, text)
    if not missing:
        return f"{where} {text}"
    name = missing[0]
    given = ", ".join(consts) or "none"
    if name in type(t.params).model_fields and getattr(t.params, name) is None:
        fix = (f"terms.{t.config_key}.{name} is null (an optional parameter left null?): give "
               f"terms.{t.config_key}.{name} in the config or a default in constants()")
    else:
        fix = f"add {name!r} to the term's constants() or read one it gives"
    return (f"{where} reads the constant c.{name}, which the term's constants() does not give "
            f"(it gives: {given}); {fix}")


def _missing_constants(body, consts: dict, text: str) -> list[str]:
    """Attributes the body reads from its constants argument ``c`` that ``consts`` lacks (from
    the body's bytecode; else numba's "Unknown attribute 'x' of type C<k>(...)")."""
    fn = getattr(body, "py_func", None)
    code = getattr(fn, "__code__", None)
    found: list[str] = []
    if code is not None and code.co_argcount:
        cname = code.co_varnames[code.co_argcount - 1]
        ins = list(dis.get_instructions(fn))
        for a, b in zip(ins, ins[1:]):
            if a.opname.startswith("LOAD_FAST") and a.argval == cname and \
                    b.opname == "LOAD_ATTR" and b.argval not in consts and b.argval not in found:
                found.append(b.argval)
    if not found:
        found = [m for m in re.findall(r"Unknown attribute '(\w+)' of type C\d+\(", text)
                 if m not in consts]
    return found


def _check_body(body, args: tuple, expected: int | None) -> tuple[str, str] | None:
    """None, or ("compile" | "return", what is wrong)."""
    try:
        body.compile(args)
    except (NumbaError, TypeError) as exc:
        return "compile", f"does not compile: {_first_lines(exc)}"
    if expected is None:
        return None
    ret = body.overloads[args].signature.return_type
    if not isinstance(ret, types.BaseTuple):
        return "return", f"returns a {ret}, not a tuple (write `return (value,)` for one value)"
    if len(ret) != expected:
        return "return", f"returns {len(ret)} value(s) where {expected} are declared"
    if not all(isinstance(e, (types.Float, types.Integer)) for e in ret):
        return "return", f"returns {ret}, not numbers"
    return None


def _constants_tuple(cp, k: int):
    """Term k's constants as the generated driver packs them (its namedtuple ``_C<k>``)."""
    values = [float(v) for v in cp.consts[k].values()] or [0.0]
    return cp.func.py_func.__globals__[f"_C{k}"](*values)


# --------------------------------------------------------------------------- declared symmetries
#: rows tried as one side of a probe pair, probe pairs per term, the round-off a symmetry may show
PROBE_ROWS, PROBE_PAIRS, SYMMETRY_RTOL = 8, 4, 1e-9
#: the label fields a probe pair should differ in first
LABELS = ("group", "mat", "phase")


class SymmetryError(PluginError):
    """A term's declared ``pair_symmetry`` does not hold for its body (:func:`check_symmetries`);
    ``term`` and ``symmetry`` name them."""

    def __init__(self, message: str, term: str, symmetry: str):
        super().__init__(message)
        self.term, self.symmetry = term, symmetry


def check_symmetries(cp, sel, f, h: float, r2max: float) -> None:
    """A half-pair pass calls a term once per pair where it declares ``pair_symmetry``
    "symmetric" or "antisymmetric" under a gradient that keeps it (``Plan.evaluated_once``),
    and gives row j +/- w_i S_ij: the body's S_ji = +/- S_ij is relied on, so it is probed
    here, once at set-up, on a few real neighbour pairs of the run (``_probe_pairs``).

    The body's Python function (``body.py_func``: the same arithmetic, without compiling the
    body on its own, which would cost as much as the pass) is called both ways,
    body(i, j, x_ij, r, W, grad W) and body(j, i, -x_ij, r, W, -grad W), with the term's
    constants: once on the particles' fields as they are, once with the fields the term reads
    (positions aside) set to distinct test values - at set-up derived fields such as ``p`` are
    still zero and the rows of a uniform body alike, where any body linear in grad W looks
    antisymmetric. A difference beyond round-off (``SYMMETRY_RTOL`` of the values) is a
    :class:`~hydrosph.errors.PluginError` naming the term, the particles and both values.
    Gather drivers and mirrored terms rely on no symmetry and are not probed."""
    spec = cp.spec
    if f is None or not spec.half:
        return
    near: dict = {}  # the neighbours of the probed rows, per row selection
    for k, t in enumerate(spec.pass_.terms):
        if not spec.plan.evaluated_once(t):
            continue
        pairs = _probe_pairs(f, sel[k], near, r2max, t.cls.reads)
        if not pairs:
            continue
        rows = np.unique(np.array(pairs).ravel())
        real = type(f)(*(np.array(a[rows]) for a in f))
        local = {int(r): q for q, r in enumerate(rows)}
        const = _constants_tuple(cp, k)
        for fields, altered in ((real, False), (_distinct(real, t.cls.reads), True)):
            for i, j in pairs:
                got = _both_ways(t.cls.pair, spec.kernel, h, f, fields, (i, j), local, const)
                if got is not None and _breaks(*got, t.cls.pair_symmetry):
                    raise SymmetryError(_symmetry_message(t, i, j, *got, altered), t.name,
                                        t.cls.pair_symmetry)


def _probe_pairs(f, sel, near: dict, r2max: float, reads) -> list[tuple[int, int]]:
    """Up to PROBE_PAIRS neighbour pairs (i < j) the driver calls the term for (the pair in its
    ``between``, one of the rows in its ``on``): for a few rows i spread over the term's rows,
    the neighbour j most unlike row i - of another body, material or phase first (where a
    body's i <-> j symmetry is most often broken), then by the fields the term reads; the
    most unlike pairs."""
    m, rm = sel
    g = f.group
    found: dict[tuple[int, int], int] = {}
    for i, nb in _near(f, rm, near, r2max):
        if m is not None:
            nb = nb[m[g[i], g[nb]] != 0]
        if not nb.size:
            continue
        score = np.zeros(nb.size, dtype=np.int64)
        for name in dict.fromkeys((*LABELS, *reads)):  # another body, material, phase first
            a = getattr(f, name)
            score += (a[nb] != a[i]).reshape(nb.size, -1).any(axis=1) * (
                1 + len(reads) * (name in LABELS))
        best = int(np.argmax(score))
        j = int(nb[best])
        found[(min(i, j), max(i, j))] = int(score[best])
    return sorted(found, key=lambda pq: -found[pq])[:PROBE_PAIRS]


def _near(f, rm, near: dict, r2max: float) -> list:
    """[(i, its neighbours)] for PROBE_ROWS rows spread over those of row mask ``rm`` (None:
    all), cached in ``near`` by the mask; O(PROBE_ROWS n), one column compared first."""
    key = None if rm is None else rm.tobytes()
    if key not in near:
        g = f.group
        rows = np.flatnonzero(np.ones(len(g), bool) if rm is None else rm[g] != 0)
        pick = np.unique(rows[np.linspace(0, rows.size - 1, min(PROBE_ROWS, rows.size))
                              .astype(np.int64)]) if rows.size else rows
        x, rmax = f.x, float(np.sqrt(r2max))
        out = []
        for i in pick.tolist():
            nb = np.flatnonzero(np.abs(x[:, 0] - x[i, 0]) < rmax)
            d2 = ((x[nb] - x[i]) ** 2).sum(axis=1)
            out.append((i, nb[(d2 < r2max) & (d2 > 0.0)]))
        near[key] = out
    return near[key]


def _distinct(real, reads):
    """The probe rows' fields with every floating-point field the term reads, positions aside,
    made different per row and component (x (1 +/- 20 %), zeros replaced by test values)."""
    rng = np.random.default_rng(20)
    out = []
    for name, a in zip(real._fields, real):
        if name in reads and name not in ("x", "x0") and a.dtype.kind == "f":
            a = a * (1.0 + 0.2 * rng.uniform(-1.0, 1.0, a.shape))
            zero = a == 0.0
            if zero.any():
                a[zero] = 0.5 * (float(np.abs(a).max()) or 1.0) * rng.uniform(
                    -1.0, 1.0, int(zero.sum()))
        out.append(a)
    return type(real)(*out)


def _both_ways(body, kernel, h: float, f, fields, pair: tuple[int, int], local: dict, const):
    """(body for (i, j), body for (j, i)) on ``fields`` (rows ``local``), as float tuples."""
    i, j = pair
    xij, yij = float(f.x[i, 0] - f.x[j, 0]), float(f.x[i, 1] - f.x[j, 1])
    r = float(np.hypot(xij, yij))
    w = float(_py(kernel.w)(r, h))
    dw = float(_py(kernel.dwdr)(r, h)) / r
    a, b = local[i], local[j]
    one = _call(body, (a, b, xij, yij, r, w, dw * xij, dw * yij, fields, const))
    other = _call(body, (b, a, -xij, -yij, r, w, -dw * xij, -dw * yij, fields, const))
    return None if one is None or other is None else (one, other)


def _py(fn):
    return getattr(fn, "py_func", fn)


def _call(body, args):
    """The body's Python function, or its jitted one if that fails (numba-only code); None
    when neither gives a tuple of numbers."""
    for fn in (_py(body), body):
        try:
            with np.errstate(all="ignore"):
                out = fn(*args)
            return tuple(float(v) for v in out)
        except Exception:
            continue
    return None


def _breaks(one: tuple, other: tuple, symmetry: str) -> bool:
    """Whether S_ji = +S_ij (symmetric) / -S_ij (antisymmetric) fails beyond round-off."""
    a, b = np.array(one), np.array(other)
    if a.shape != b.shape:
        return True
    sign = 1.0 if symmetry == "symmetric" else -1.0
    nan = np.isnan(a) & np.isnan(b)
    mag = np.abs(np.concatenate([a[~nan], b[~nan]]))
    tol = SYMMETRY_RTOL * (float(mag.max()) if mag.size else 0.0)
    with np.errstate(invalid="ignore"):
        ok = (np.abs(a - sign * b) <= tol) | (a == sign * b) | nan
    return not bool(ok.all())


def _symmetry_message(t, i: int, j: int, one: tuple, other: tuple, altered: bool) -> str:
    sym = t.cls.pair_symmetry
    need = "the negation" if sym == "antisymmetric" else "the same value"
    test = " (their fields set to distinct test values)" if altered else ""
    fmt = lambda v: "(" + ", ".join(f"{x + 0.0:.6g}" for x in v) + ")"  # noqa: E731
    return (f"term '{t.name}' ({where(t.cls)}) declares pair_symmetry '{sym}', but its pair "
            f"body is not: for particles {i} and {j}{test} it gives {fmt(one)} one way and "
            f"{fmt(other)} the other ({sym} needs {need}); declare 'mirror' (the default: "
            f"called from both sides) or fix the body")
