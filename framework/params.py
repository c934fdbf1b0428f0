"""The base of every parameter model: run config sections, term, material and case parameters.

:class:`Params` is a frozen pydantic model that rejects unknown keys, non-finite numbers,
booleans where a number is expected (YAML ``delta: true`` is not 1.0) and anything but
true/false where a boolean is expected (``enabled: 1`` is not true), and quoted strings for numbers, so every plugin's
parameters are validated as strictly as the framework's own, without a hand-written walk over
the config.
"""

from __future__ import annotations

import json
import types
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, ConfigDict, model_validator
from pydantic_core import PydanticCustomError

_NUMBERS = (int, float)
#: error type of hydrosph's own checks, whose context names the field (``ctx["field"]``, a
#: dotted path below the model that raised it): config.py puts it into the error's location
FIELD_ERROR = "hydrosph_field"


def _numeric(annotation: Any) -> bool:
    """True when an annotation admits numbers but not booleans (``float``, ``int | None``)."""
    if annotation is bool:
        return False
    if annotation in _NUMBERS:
        return True
    origin = get_origin(annotation)
    if origin is Literal:
        return False
    if origin is Annotated:
        return _numeric(get_args(annotation)[0])
    args = [a for a in get_args(annotation) if a is not type(None)]
    if origin in (Union, types.UnionType):
        return bool not in args and any(_numeric(a) for a in args)
    return False


def _numeric_items(annotation: Any) -> bool:
    """True for containers of numbers (``tuple[float, float]``, ``list[float] | None``)."""
    origin = get_origin(annotation)
    if origin in (Union, types.UnionType):
        return any(_numeric_items(a) for a in get_args(annotation))
    if origin in (list, tuple):
        args = [a for a in get_args(annotation) if a is not Ellipsis]
        return bool(args) and all(_numeric(a) for a in args)
    return False


def _stringy(annotation: Any) -> bool:
    """True when strings are a valid choice too (``float | str``, a Literal of strings)."""
    if annotation is str:
        return True
    origin = get_origin(annotation)
    if origin is Literal:
        return any(isinstance(a, str) for a in get_args(annotation))
    if origin in (Union, types.UnionType, Annotated):
        return any(_stringy(a) for a in get_args(annotation))
    return False


def _boolean(annotation: Any) -> bool:
    """``bool`` or ``bool | None``."""
    if annotation is bool:
        return True
    args = [a for a in get_args(annotation) if a is not type(None)]
    return get_origin(annotation) in (Union, types.UnionType) and args == [bool]


def _mistyped(annotation: Any, value: Any) -> str | None:
    """What the value should have been, when YAML gave a boolean for a number or a number or
    string for a boolean (pydantic's lax mode would convert them); None when it is fine."""
    if value is None:
        return None
    if _boolean(annotation):
        return None if isinstance(value, bool) else "true or false"
    if isinstance(value, bool) and _numeric(annotation):
        return "a number (true/false is not a number)"
    if isinstance(value, str) and _numeric(annotation) and not _stringy(annotation):
        return "a number, not a quoted string"
    if isinstance(value, (list, tuple)) and any(isinstance(v, bool) for v in value) \
            and _numeric_items(annotation):
        return "numbers (true/false is not a number)"
    return None


class Params(BaseModel):
    """Frozen, unknown keys rejected, finite numbers only, booleans and numbers kept apart.

    Subclass it for a plugin's parameters (terms subclass :class:`hydrosph.terms.TermParams`,
    which derives from it); give every field a ``description`` with its units in brackets.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _strict_numbers_and_booleans(cls, data: Any) -> Any:
        # a model validator, not a field one: a discriminator field (``type``) may not have a
        # before-validator; the error names the field through its context (config.py)
        if not isinstance(data, dict):
            return data
        for name, field in cls.model_fields.items():
            value = data.get(field.alias or name, data.get(name))
            problem = _mistyped(field.annotation, value)
            if problem:
                raise PydanticCustomError(FIELD_ERROR, "expected {what}, got {value}",
                                          {"field": name, "value": json.dumps(value),
                                           "what": problem})
        return data


def field_error(field: str, message: str) -> PydanticCustomError:
    """An error of a model validator located at ``field`` (dotted, below the model)."""
    return PydanticCustomError(FIELD_ERROR, "{message}", {"field": field, "message": message})
