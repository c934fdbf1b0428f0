"""Study files: a base config, overrides for every variant, named variants and a grid.

A study is a YAML file validated like a run config (unknown keys rejected, every field
described, ``hydrosph schema --study``)::

    base: ../elastic_gate.yaml          # relative to the study file
    set: ["time.t_end=0.2"]             # applied to every variant (the --set syntax)
    variants:                           # name -> overrides (dotted key -> value)
      shipped: {}
      no_kgc: {terms.kgc.enabled: false}
    grid:                               # crossed with each other and with the variants
      dx: [0.004, 0.002]

:func:`expand` turns it into :class:`Variant` objects - one per variant and grid point, named
readably (``no_kgc,dx=0.002``), each with its own ``--set`` list and the values of every swept
parameter in its resolved config (the coordinates of the combined result) - and validates every
one of them before anything runs, naming the variant and the field of a bad override.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError, field_validator

from ..runs.checkpoint import value_at
from ..config import format_validation_error, load_config, read_yaml
from ..errors import ConfigError, HydrosphError
from ..params import Params

_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


class StudySpec(Params):
    """A study of variants of one run config."""

    base: str = Field(description="the run config the variants start from: a path relative to "
                      "the study file")
    description: str = Field("", description="free text, stored in the combined result")
    set: list[str] = Field(default_factory=list, description="overrides applied to every "
                           "variant, in the --set syntax (dotted.key=value)")
    variants: dict[str, dict[str, Any]] = Field(
        default_factory=lambda: {"base": {}}, description="named variants, each a mapping of "
        "dotted config keys to values (e.g. terms.<name>.enabled: false, "
        "terms.<name>.between: [[fluid, wall]], or any parameter); {} = the base config as it is")
    grid: dict[str, list[Any]] = Field(
        default_factory=dict, description="dotted config keys and the values to sweep; the "
        "values of all keys are crossed with each other and with every variant")
    unsafe_dx: bool = Field(False, description="allow bodies under 3 particles across (coarse "
                            "points of a convergence study)")
    unsafe_dt: bool = Field(False, description="allow a fixed time step above the stability "
                            "limit")

    @field_validator("variants")
    @classmethod
    def _variants(cls, v):
        if not v:
            raise ValueError("give at least one variant ({} = the base config as it is)")
        for name, overrides in v.items():
            if not _NAME.match(name) or "," in name or "=" in name:
                raise ValueError(f"variant name {name!r}: use letters, digits, _ . - only")
            for key in overrides or {}:
                if not isinstance(key, str) or not _KEY.match(key):
                    raise ValueError(f"variant '{name}': {key!r} is not a dotted config key")
        return v

    @field_validator("grid")
    @classmethod
    def _grid(cls, g):
        for key, values in g.items():
            if not _KEY.match(key):
                raise ValueError(f"{key!r} is not a dotted config key")
            if not values:
                raise ValueError(f"{key}: give at least one value")
            dumped = [yaml.safe_dump(v) for v in values]
            if len(set(dumped)) != len(dumped):
                raise ValueError(f"{key}: a value is listed twice")
        return g


@dataclass
class Variant:
    """One run of a study."""

    name: str
    overrides: list[str]                 # this variant's --set list (after the common ones)
    config: Any                          # the validated RunConfig
    coords: dict[str, Any] = field(default_factory=dict)


@dataclass
class Study:
    """A loaded, expanded and validated study."""

    path: Path
    spec: StudySpec
    base: Path
    common: list[str]                    # the study's `set` and the command line's --set
    variants: list[Variant]
    swept: dict[str, str]                # dotted key -> coordinate name


def load_study(path: str | Path, sets: list[str] | None = None, registry=None) -> Study:
    """Read, validate and expand a study file; every variant's config is validated."""
    path = Path(path)
    raw = read_yaml(path)
    try:
        spec = StudySpec.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, StudySpec, str(path), raw)) from None
    base = (path.parent / spec.base).resolve()
    if not base.is_file():
        raise ConfigError(f"{path}: base: {spec.base} (= {base}) is not a file; give the run "
                          f"config's path relative to the study file")
    common = [*spec.set, *(sets or [])]
    _check_cli_sets(spec, sets or [])
    variants, swept = expand(spec, base, common, registry)
    return Study(path, spec, base, common, variants, swept)


def _check_cli_sets(spec: StudySpec, sets: list[str]) -> None:
    """A --set of the command line must not set a key a variant or the grid sweeps."""
    swept = set(spec.grid) | {k for o in spec.variants.values() for k in (o or {})}
    for item in sets:
        key = item.split("=", 1)[0].strip()
        if key in swept:
            raise ConfigError(f"--set {item!r}: the study varies {key} itself (a variant or the "
                              f"grid); remove it from --set or from the study")


def _flow(value) -> str:
    """``value`` as one line of flow-style YAML (as the --set syntax reads it)."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def _as_set(key: str, value) -> str:
    return f"{key}={_flow(value)}"


def expand(spec: StudySpec, base: Path, common: list[str], registry=None
           ) -> tuple[list[Variant], dict[str, str]]:
    """Every variant x every grid point, validated; and the coordinate name of each swept key."""
    keys = list(dict.fromkeys([*(k for o in spec.variants.values() for k in (o or {})),
                               *spec.grid]))
    names = short_names(keys)
    grid_points = list(itertools.product(*spec.grid.values())) or [()]
    out = []
    for vname, overrides in spec.variants.items():
        for point in grid_points:
            own = [_as_set(k, v) for k, v in (overrides or {}).items()]
            own += [_as_set(k, v) for k, v in zip(spec.grid, point)]
            name = variant_name(vname, dict(zip(spec.grid, point)), names,
                                len(spec.variants) > 1 or not spec.grid)
            try:
                cfg = load_config(base, overrides=[*common, *own], registry=registry)
            except HydrosphError as exc:
                raise ConfigError(f"variant '{name}': {exc}") from None
            dumped = cfg.model_dump(mode="json")
            out.append(Variant(name, own, cfg, {names[k]: _coordinate(dumped, k) for k in keys}))
    seen = [v.name for v in out]
    if len(set(seen)) != len(seen):
        raise ConfigError("two variants get the same name; rename a variant")
    return out, names


def short_names(keys: list[str]) -> dict[str, str]:
    """A readable, unique coordinate name per dotted key: ``terms.kgc.enabled`` -> ``kgc``,
    ``terms.artificial_stress.e`` -> ``e``, ``dx`` -> ``dx``; on a clash, the longer suffix."""
    def candidates(key: str) -> list[str]:
        parts = key.split(".")
        if len(parts) == 3 and parts[0] == "terms" and parts[2] == "enabled":
            parts = parts[:2]
        return ["_".join(parts[-n:]) for n in range(1, len(parts) + 1)]

    names = {}
    for key in keys:
        for cand in candidates(key):
            others = [k for k in keys if k != key and cand in candidates(k)[:1]]
            if not others and cand not in names.values():
                names[key] = cand
                break
        else:
            names[key] = key.replace(".", "_")
    return names


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (int, str)):
        return str(value)
    return _flow(value)


def variant_name(variant: str, point: dict, names: dict[str, str], with_variant: bool) -> str:
    """``variant``, ``variant,dx=0.002``, or (one unnamed variant) ``dx=0.002,e=0.3``."""
    parts = [variant] if with_variant else []
    parts += [f"{names[k]}={_fmt(v)}" for k, v in point.items()]
    return ",".join(parts)


def _coordinate(tree: dict, dotted: str):
    """The value of a swept key in a resolved config; a mapping or list as flow YAML text."""
    value = value_at(tree, dotted)
    return _flow(value) if isinstance(value, (dict, list)) else value
