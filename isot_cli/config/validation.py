"""Turn pydantic validation errors into :class:`~isot_cli.errors.Problem` lines with did-you-mean suggestions."""

from __future__ import annotations

import types
import typing
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, PrivateAttr, ValidationError
from pydantic_core import ErrorDetails

from isot_cli.config.source import Loc, Source, did_you_mean, load_yaml
from isot_cli.errors import InputError, Problem


class StrictModel(BaseModel):
    """Base of every config model: unknown keys are errors, values are validated on assignment too."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)


#: The path of the :class:`Source` of a model that was not loaded from a file.
MEMORY = "<memory>"


class FileModel(StrictModel):
    """A model loaded from a file; remembers its :class:`Source` for later (compile-time) error messages, and the
    files its references resolved to (see :mod:`isot_cli.config.references`)."""

    _source: Source | None = PrivateAttr(default=None)
    _resolved: dict = PrivateAttr(default_factory=dict)

    @property
    def source(self) -> Source:
        return self._source or Source(MEMORY, None, {})

    @property
    def resolved(self) -> dict:
        """The files the model was read from and its references resolved to, each ``{"reference", "path",
        "sha256"}``, as a run manifest records them (``files``); empty until resolved."""
        return self._resolved


M = TypeVar("M", bound=FileModel)


def _unwrap(annotation: Any) -> Any:
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    return annotation


def _union_members(annotation: Any) -> tuple[Any, ...]:
    annotation = _unwrap(annotation)
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return tuple(_unwrap(a) for a in typing.get_args(annotation))
    return ()


def _tag_of(cls: Any) -> str | None:
    if isinstance(cls, type) and issubclass(cls, BaseModel) and "type" in cls.model_fields:
        args = typing.get_args(cls.model_fields["type"].annotation)
        return args[0] if args else None
    return None


def _walk(root: type[BaseModel], loc: Loc) -> tuple[Loc, Any]:
    """Strip pydantic's union-tag parts from ``loc``; also return the type that holds the last part."""
    clean: list[str | int] = []
    current: Any = root
    holder: Any = root
    for part in loc:
        current = _unwrap(current)
        members = _union_members(current)
        if members and isinstance(part, str):
            tagged = {_tag_of(m): m for m in members}
            if part in tagged:
                current = tagged[part]
                continue
            current = next(
                (m for m in members if isinstance(m, type) and issubclass(m, BaseModel) and part in m.model_fields),
                current,
            )
        holder = current
        clean.append(part)
        if isinstance(current, type) and issubclass(current, BaseModel) and isinstance(part, str):
            field = current.model_fields.get(part)
            current = field.annotation if field is not None else None
        elif typing.get_origin(current) in (list, tuple) and isinstance(part, int):
            current = typing.get_args(current)[0]
        elif typing.get_origin(current) is dict:
            current = typing.get_args(current)[1]
        else:
            current = None
    return tuple(clean), holder


def _message(error: ErrorDetails, holder: Any, loc: Loc) -> str:
    kind, ctx = error["type"], error.get("ctx", {})
    if kind == "extra_forbidden":
        valid = sorted(holder.model_fields) if isinstance(holder, type) and issubclass(holder, BaseModel) else []
        hint = did_you_mean(loc[-1], valid)
        return f"unknown key{hint}" + (f" (valid keys: {', '.join(valid)})" if valid and not hint else "")
    if kind == "missing":
        return "required key is missing"
    if kind == "union_tag_invalid":
        expected = [t.strip(" '") for t in str(ctx.get("expected_tags", "")).split(",")]
        tag = ctx.get("tag")
        return (
            f"unknown {ctx.get('discriminator', 'type').strip(chr(39))} {tag!r}{did_you_mean(tag, expected)}"
            f" (valid: {', '.join(expected)})"
        )
    if kind == "union_tag_not_found":
        return f"required key {str(ctx.get('discriminator', 'type')).strip(chr(39))!r} is missing"
    if kind in ("literal_error", "enum"):
        expected = [t.strip(" '\"") for t in str(ctx.get("expected", "")).replace(" or ", ",").split(",") if t.strip()]
        value = error.get("input")
        return f"{value!r} is not valid{did_you_mean(value, expected)} (valid: {', '.join(expected)})"
    msg = error["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    return msg[0].lower() + msg[1:] if msg else kind


def problems_from(exc: ValidationError, root: type[BaseModel], source: Source, prefix: Loc = ()) -> list[Problem]:
    problems = []
    for error in exc.errors():
        loc, holder = _walk(root, tuple(error["loc"]))
        problems.append(source.problem(prefix + loc, _message(error, holder, loc)))
    return problems


def validate(cls: type[M], source: Source) -> M:
    """Validate ``source.data`` as ``cls``; raises :class:`InputError` listing every problem."""
    if not isinstance(source.data, dict):
        raise InputError(
            [Problem(source.path, 1, "", f"expected a mapping at the top level, got {type(source.data).__name__}")]
        )
    try:
        model = cls.model_validate(source.data)
    except ValidationError as exc:
        raise InputError(problems_from(exc, cls, source)) from None
    model._source = source
    return model


def load(cls: type[M], path) -> M:
    """Load and validate a YAML file as ``cls``."""
    return validate(cls, load_yaml(path))
