"""Typed settings: one frozen dataclass per config section, and the JSON schema made from them.

Every tunable of the pipeline is declared once, as a field of a frozen dataclass made with
:func:`setting` (its default, unit, one-line documentation and value constraints).
``config/config.yaml`` gives its value (with a comment); ``workflow/schemas/config.schema.json``
is generated from the dataclasses (:func:`json_schema`, ``sightline config-schema``); a test
checks that the three agree key by key. Code receives a section as its dataclass
(:meth:`Section.from_mapping`), never as a loose dict.

Type annotations map to JSON schema as follows: ``bool``/``int``/``float``/``str`` to
boolean/integer/number/string, ``Literal[...]`` to ``enum``, ``X | None`` to ``[X, null]``,
``tuple[X, X]`` to an array of exactly that length, ``tuple[X, ...]`` to an array, a nested
``Section`` to an object with every key required and no others. Extra constraints (minimum,
uniqueItems, ...) come from :func:`setting`'s keywords; ``items=`` constrains array items.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, Union, get_args, get_origin, get_type_hints

from sightline.errors import ConfigError

_UNIT = "unit"
_DOC = "doc"
_SCHEMA = "schema"
_REQUIRED = "required"


def setting(default: Any, unit: str, doc: str, *, required: bool = True, **schema: Any) -> Any:
    """A dataclass field that is one config key.

    Parameters
    ----------
    default : any
        The shipped value (lists are stored as tuples; a ``Section`` subclass means its own
        defaults).
    unit : str
        Unit of the value (``m``, ``deg``, ``s``, ``Hz``, ``-`` for dimensionless, ``count``,
        ``bool``, ``path`` ...).
    doc : str
        One-line documentation (what the value controls).
    required : bool
        Whether the key must appear in the config (optional keys are left out as ``None``).
    **schema
        Extra JSON-schema keywords (``minimum``, ``exclusiveMaximum``, ``uniqueItems``,
        ``pattern``, ``items={...}`` for array items, ...).
    """
    meta = {_UNIT: unit, _DOC: doc, _SCHEMA: schema, _REQUIRED: required}
    if isinstance(default, type) and issubclass(default, Section):
        return dataclasses.field(default_factory=default, metadata=meta)
    return dataclasses.field(default=_frozen(default), metadata=meta)


def _frozen(value: Any) -> Any:
    """Lists (recursively) as tuples, so that defaults are immutable."""
    if isinstance(value, list | tuple):
        return tuple(_frozen(v) for v in value)
    return value


@dataclasses.dataclass(frozen=True)
class Section:
    """Base of every config section: construction from the config mapping, and back."""

    #: Description of the section in the generated schema.
    DESCRIPTION: ClassVar[str] = ""

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None, where: str = "") -> typing.Self:
        """The section from its config mapping (keys left out take their defaults).

        Raises ``ConfigError`` naming the key for a key the section does not have.
        """
        values = dict(values or {})
        hints = get_type_hints(cls)
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ConfigError(
                f"config {where or cls.__name__}: unknown key(s) {unknown}; "
                f"expected some of {sorted(names)}"
            )
        kwargs = {
            name: _convert(hints[name], value, f"{where}.{name}" if where else name)
            for name, value in values.items()
        }
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """The section as plain config values (tuples as lists), key order as declared."""
        return {
            f.name: _plain(getattr(self, f.name))
            for f in dataclasses.fields(self)
            if f.metadata.get(_REQUIRED, True) or getattr(self, f.name) is not None
        }


def _plain(value: Any) -> Any:
    if isinstance(value, Section):
        return value.to_dict()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def _convert(tp: Any, value: Any, where: str) -> Any:
    """A config value as the annotated type (nested sections built, lists as tuples)."""
    if value is None:
        return None
    tp = _strip_optional(tp)
    if isinstance(tp, type) and issubclass(tp, Section):
        return tp.from_mapping(value, where)
    if get_origin(tp) is tuple and isinstance(value, list | tuple):
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        return tuple(
            _convert(a, v, f"{where}[{i}]")
            for i, (a, v) in enumerate(zip(args, value, strict=False))
        )
    return value


def _strip_optional(tp: Any) -> Any:
    if _is_union(tp):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return tp


def _is_union(tp: Any) -> bool:
    return get_origin(tp) in (Union, types.UnionType)


# ------------------------------------------------------------------------- schema generation
_SCALARS = {bool: "boolean", int: "integer", float: "number", str: "string"}


def _type_schema(tp: Any) -> dict[str, Any]:
    """JSON schema of one annotation (without the field's extra keywords)."""
    if tp in _SCALARS:
        return {"type": _SCALARS[tp]}
    if isinstance(tp, type) and issubclass(tp, Section):
        return section_schema(tp)
    origin, args = get_origin(tp), get_args(tp)
    if origin is Literal:
        return {"enum": list(args)}
    if _is_union(tp):
        parts = [a for a in args if a is not type(None)]
        nullable = len(parts) < len(args)
        if len(parts) == 1 and parts[0] in _SCALARS and nullable:
            return {"type": [_SCALARS[parts[0]], "null"]}
        alts = [_type_schema(a) for a in parts] + ([{"type": "null"}] if nullable else [])
        return {"oneOf": alts}
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return {"type": "array", "items": _type_schema(args[0])}
        items = {_key(a) for a in args}
        if len(items) != 1:
            raise TypeError(f"tuple annotation {tp}: items of different types are not supported")
        return {
            "type": "array",
            "items": _type_schema(args[0]),
            "minItems": len(args),
            "maxItems": len(args),
        }
    raise TypeError(f"no JSON schema for the annotation {tp!r}")


def _key(tp: Any) -> str:
    return repr(tp)


def _field_schema(f: dataclasses.Field, tp: Any) -> dict[str, Any]:
    if not f.metadata.get(_REQUIRED, True):
        tp = _strip_optional(tp)  # an optional key is left out, not null
    schema = _type_schema(tp)
    extra = dict(f.metadata.get(_SCHEMA, {}))
    schema = _merged(schema, extra)
    unit = f.metadata.get(_UNIT)
    doc = f.metadata.get(_DOC)
    if doc:
        schema = {"description": f"{doc} ({unit})" if unit else doc, **schema}
    return schema


def _merged(base: dict[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``extra`` merged in, recursively for nested mappings (``items``)."""
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def section_schema(cls: type[Section]) -> dict[str, Any]:
    """The JSON schema (draft 2020-12 keywords) of one section class, recursively."""
    hints = get_type_hints(cls)
    props = {f.name: _field_schema(f, hints[f.name]) for f in dataclasses.fields(cls)}
    required = [f.name for f in dataclasses.fields(cls) if f.metadata.get(_REQUIRED, True)]
    out: dict[str, Any] = {"type": "object", "additionalProperties": False}
    if cls.DESCRIPTION:
        out = {"description": cls.DESCRIPTION, **out}
    if required:
        out["required"] = required
    out["properties"] = props
    return out


def iter_keys(cls: type[Section], prefix: str = "") -> list[tuple[str, dataclasses.Field]]:
    """Every key of a section, dotted, depth first (``("smoother.two_pass", field)``)."""
    hints = get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        tp = _strip_optional(hints[f.name])
        if isinstance(tp, type) and issubclass(tp, Section):
            out += iter_keys(tp, f"{name}.")
        else:
            out.append((name, f))
    return out
