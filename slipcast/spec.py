"""Validated, hashable run specifications.

A spec is a frozen dataclass.  It is built from a plain dict (JSON) by
:meth:`Spec.from_dict`, which rejects unknown keys, wrong types and non-finite
numbers, then calls the subclass's ``check()`` for physical ranges.  Every
error is a :class:`SpecError` whose message names the field and the source
file, in one line.

The identity of a run is ``spec.hash``: the first 12 hex digits of the
SHA-256 of the canonical JSON (sorted keys, floats rounded to 12 significant
digits so that 0.1+0.2 and 0.3 hash alike; see signac issue #21 for why).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import typing

from .errors import SpecError

#: significant digits kept when floats are canonicalised for hashing
CANONICAL_DIGITS = 12
#: bump when the meaning of existing fields changes, so old caches are not reused
SCHEMA_VERSION = 1


def _canon(value):
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        return float(f"{value:.{CANONICAL_DIGITS}g}")
    if isinstance(value, dict):
        return {k: _canon(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_canon(v) for v in value]
    raise TypeError(f"cannot canonicalise {type(value).__name__}")


def canonical_json(data) -> str:
    return json.dumps(_canon(data), sort_keys=True, separators=(",", ":"))


@dataclasses.dataclass(frozen=True)
class Spec:
    """Base class; subclasses are frozen dataclasses with typed fields."""

    #: short name of the kind of spec; part of the hash
    KIND: typing.ClassVar[str] = "spec"
    #: fields added after runs of this kind already existed: left out of the
    #: identity while at their default, so those runs keep their hash (and cache)
    LATER_FIELDS: typing.ClassVar[tuple] = ()
    #: bumped when a code fix changes the results of existing specs of this kind
    #: (their cached runs must not be reused); part of the identity when > 1
    KIND_VERSION: typing.ClassVar[int] = 1

    # ------------------------------------------------------------ building
    @classmethod
    def from_dict(cls, data: dict, source: str = "<spec>", prefix: str = ""):
        if not isinstance(data, dict):
            raise SpecError(f"{source}: {prefix or cls.KIND} must be a JSON object")
        hints = typing.get_type_hints(cls)
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise SpecError(f"{source}: unknown field '{prefix}{unknown[0]}' "
                            f"(allowed: {', '.join(names)})")
        kwargs = {}
        for f in dataclasses.fields(cls):
            if f.name not in data:
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                    raise SpecError(f"{source}: missing field '{prefix}{f.name}'")
                continue
            kwargs[f.name] = _coerce(hints[f.name], data[f.name], source, prefix + f.name)
        try:
            obj = cls(**kwargs)
        except SpecError as exc:  # raised by __post_init__
            raise SpecError(f"{source}: {exc}", exc.field, exc.reason) from None
        return obj

    @classmethod
    def load(cls, path):
        from .io import load_json_file
        return cls.from_dict(load_json_file(path, "spec file"), source=str(path))

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise SpecError(f"field '{f.name}' must be finite (got {v})", f.name, f"must be finite (got {v})")
        self.check()

    def check(self):
        """Physical range checks; raise SpecError naming the field."""

    def requires(self) -> tuple:
        """Specs whose complete runs this run reads (the launcher builds them first, so no
        YADE process starts another): by default its ``packing`` field, if it has one."""
        pk = getattr(self, "packing", None)
        return (pk,) if isinstance(pk, Spec) else ()

    # ------------------------------------------------------------ identity
    def to_dict(self) -> dict:
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.to_dict() if isinstance(v, Spec) else v
        return out

    def identity_dict(self) -> dict:
        """to_dict() less the LATER_FIELDS still at their default (recursively)."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in self.LATER_FIELDS and v == f.default:
                continue
            out[f.name] = v.identity_dict() if isinstance(v, Spec) else v
        return out

    def canonical(self) -> str:
        ident = {"kind": self.KIND, "schema": SCHEMA_VERSION, "spec": self.identity_dict()}
        if self.KIND_VERSION > 1:
            ident["kind_version"] = self.KIND_VERSION
        return canonical_json(ident)

    @property
    def hash(self) -> str:
        return hashlib.sha256(self.canonical().encode()).hexdigest()[:12]

    def replace(self, **changes):
        """A copy with some fields changed, validated again."""
        return self.from_dict({**self.to_dict(), **{k: (v.to_dict() if isinstance(v, Spec) else v)
                                                    for k, v in changes.items()}},
                              source=f"<{self.KIND}.replace>")


def _coerce(tp, value, source, name):
    origin = typing.get_origin(tp)
    if origin is typing.Union:  # Optional[X]
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        return _coerce(args[0], value, source, name)
    if isinstance(tp, type) and issubclass(tp, Spec):
        return tp.from_dict(value, source=source, prefix=name + ".")
    if tp is bool:
        if not isinstance(value, bool):
            raise SpecError(f"{source}: field '{name}' must be true/false (got {value!r})")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SpecError(f"{source}: field '{name}' must be an integer (got {value!r})")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SpecError(f"{source}: field '{name}' must be a number (got {value!r})")
        value = float(value)
        if not math.isfinite(value):
            raise SpecError(f"{source}: field '{name}' must be finite (got {value})")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise SpecError(f"{source}: field '{name}' must be a string (got {value!r})")
        return value
    raise TypeError(f"unsupported field type {tp} for {name}")


def require(cond: bool, field: str, message: str):
    """Raise a SpecError for *field* unless *cond* holds."""
    if not cond:
        raise SpecError(f"field '{field}' {message}", field, message)
