"""``--set dotted.key=value`` overrides of a file's data, checked against its schema before it is validated.

One implementation serves ``isot run``, ``isot compare`` and the grid keys of a sweep:

* :func:`parse_key` reads ``levels[0].tasks[1].gain`` as ``('levels', 0, 'tasks', 1, 'gain')``;
* :func:`check_key` checks a key against a model's schema, with or without the file's data (a sweep checks its
  grid keys before it has any value);
* :func:`apply_overrides` writes the values (parsed as YAML) into a copy of a :class:`Source`;
* :func:`validate_overridden` validates the result and reports a problem at or below an overridden key against
  ``--set`` rather than against a line of the file.

A key must name something the file has: an existing mapping key or list item. It may also create a key the schema
has and the file leaves out (an optional field: ``states.grasp.retries``); it never creates a mapping key that is
a name (a state) nor a list item. A key that names nothing is a problem that names the nearest key.
"""

from __future__ import annotations

import copy
import re
import types
import typing
from collections.abc import Iterable
from typing import Any, NamedTuple

import yaml
from pydantic import BaseModel

from isot_cli.config.experiment import TaskFile
from isot_cli.config.source import Loc, Source, did_you_mean, dotted
from isot_cli.config.validation import M, validate
from isot_cli.errors import InputError, Problem

#: The "file" of a problem in an override.
ORIGIN = "--set"

_KEY = re.compile(r"[^.\[\]=\s]+(\[\d+\])*(\.[^.\[\]=\s]+(\[\d+\])*)*")
_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")
_ABSENT = object()  # the file has no value at this key (the override creates it)
_UNKNOWN = object()  # no data to check against: the schema only


class Override(NamedTuple):
    """One ``key=value`` override."""

    key: Loc
    value: Any
    text: str  #: as given on the command line


def parse_key(key: str) -> Loc:
    """``levels[0].tasks[1].gain`` -> ``('levels', 0, 'tasks', 1, 'gain')``; a malformed key raises
    :class:`InputError`."""
    if not _KEY.fullmatch(key):
        raise InputError(
            [Problem(ORIGIN, None, key, "not a dotted key (e.g. states.grasp.retries or transitions[3].when[0].for)")]
        )
    return tuple(int(index) if index else name for name, index in _PART.findall(key))


def parse_override(text: str) -> Override:
    """``dotted.key=value``, the value parsed as YAML."""
    key, sep, raw = text.partition("=")
    if not sep:
        raise InputError([Problem(ORIGIN, None, text, "expected dotted.key=value")])
    loc = parse_key(key.strip())
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise InputError(
            [Problem(ORIGIN, None, dotted(loc), f"value is not YAML: {' '.join(str(exc).split())}")]
        ) from None
    return Override(loc, value, text)


def _members(annotation: Any) -> list[Any]:
    """The types a value of ``annotation`` may have (``Annotated`` stripped, unions split)."""
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return [m for arg in typing.get_args(annotation) for m in _members(arg)]
    return [annotation]


def _is_model(member: Any) -> bool:
    return isinstance(member, type) and issubclass(member, BaseModel)


def _fields(member: type[BaseModel]) -> dict[str, Any]:
    """A model's keys as they are written in a file (aliases) -> their types."""
    return {field.alias or name: field.annotation for name, field in member.model_fields.items()}


def _models(annotation: Any, node: Any) -> list[type[BaseModel]]:
    """The models ``node`` may be: of a tagged union, the members whose ``type`` is the node's."""
    models = [m for m in _members(annotation) if _is_model(m)]
    tag = node.get("type") if isinstance(node, dict) else None
    tagged = [
        m
        for m in models
        if tag is not None and "type" in m.model_fields and tag in typing.get_args(m.model_fields["type"].annotation)
    ]
    return tagged or models


def _child(annotation: Any, part: str | int, node: Any) -> tuple[bool, bool, Any]:
    """(the schema has ``part`` below a value of ``annotation``, it is a model field, the part's type); an unknown
    type (``None``) allows nothing."""
    for member in _members(annotation):
        if member is Any:
            return True, False, Any
        origin, args = typing.get_origin(member), typing.get_args(member)
        if isinstance(part, int) and origin in (list, tuple):
            return True, False, (args[0] if origin is list or args[-1] is Ellipsis or part >= len(args) else args[part])
        if isinstance(part, str) and origin is dict:
            return True, False, args[1]
    if isinstance(part, str):
        for model in _models(annotation, node):
            if part in _fields(model):
                return True, True, _fields(model)[part]
    return False, False, None


def _key_problem(loc: Loc, model: type[BaseModel], data: Any) -> tuple[Loc, str] | None:
    """Where ``loc`` stops naming a key of ``data`` or one the schema lets an override create, and why."""
    node, annotation = data, model
    for depth, part in enumerate(loc):
        where = dotted(loc[:depth]) or "the file"
        allowed, is_field, child = _child(annotation, part, node)
        if isinstance(part, int):
            if node is _ABSENT:
                return loc[: depth + 1], f"{where} is not in the file: no item {part} to set"
            if (node is _UNKNOWN and not allowed) or (node is not _UNKNOWN and not isinstance(node, list)):
                return loc[: depth + 1], f"{where} is not a list"
            if isinstance(node, list) and part >= len(node):
                return loc[: depth + 1], f"index {part} out of range ({where} has {len(node)} items)"
            node = node[part] if isinstance(node, list) else _UNKNOWN
        else:
            if node is not _ABSENT and node is not _UNKNOWN and not isinstance(node, dict):
                return loc[: depth + 1], f"{where} is not a mapping"
            if isinstance(node, dict) and part in node:
                node = node[part]
            elif is_field or (allowed and node is _UNKNOWN):
                node = _UNKNOWN if node is _UNKNOWN else _ABSENT
            else:
                names = sorted(
                    (set(node) if isinstance(node, dict) else set())
                    | {k for m in _models(annotation, node) for k in _fields(m)}
                )
                hint = did_you_mean(part, names)
                valid = f" (valid keys: {', '.join(names)})" if names and not hint else ""
                return loc[: depth + 1], f"unknown key{hint}{valid}"
        annotation = child
    return None


def check_key(key: str, model: type[BaseModel] = TaskFile, data: Any = None) -> Loc:
    """The parsed ``key`` if ``model``'s schema has it (and, given the file's ``data``, the file has it or the
    schema lets an override create it); otherwise :class:`InputError` naming the nearest key."""
    loc = parse_key(key)
    problem = _key_problem(loc, model, _UNKNOWN if data is None else data)
    if problem is not None:
        raise InputError([Problem(ORIGIN, None, dotted(problem[0]), problem[1])])
    return loc


def _assign(data: Any, loc: Loc, value: Any) -> None:
    node = data
    for part in loc[:-1]:
        node = node[part] if isinstance(part, int) else node.setdefault(part, {})
    node[loc[-1]] = value


def apply_overrides(source: Source, overrides: Iterable[str], model: type[BaseModel] = TaskFile) -> Source:
    """A copy of ``source`` with every ``dotted.key=value`` applied in order; every bad override is a problem
    (:class:`InputError` lists them all)."""
    data = copy.deepcopy(source.data)
    problems = []
    for text in overrides:
        try:
            override = parse_override(text)
        except InputError as exc:
            problems += exc.problems
            continue
        problem = _key_problem(override.key, model, data)
        if problem is not None:
            problems.append(Problem(ORIGIN, None, dotted(problem[0]), problem[1]))
            continue
        _assign(data, override.key, override.value)
    if problems:
        raise InputError(problems)
    return Source(source.path, data, source.lines)


def _under(key: str, prefix: str) -> bool:
    return key == prefix or key.startswith((prefix + ".", prefix + "["))


def validate_overridden(cls: type[M], source: Source, overrides: Iterable[str] = ()) -> M:
    """``validate(cls, apply_overrides(source, overrides, cls))``; a problem at or below an overridden key is
    reported against ``--set``."""
    overrides = list(overrides)
    overridden = source if not overrides else apply_overrides(source, overrides, cls)
    keys = [dotted(parse_override(text).key) for text in overrides]
    try:
        return validate(cls, overridden)
    except InputError as exc:
        raise InputError(
            [
                Problem(ORIGIN, None, p.key, p.message) if any(_under(p.key, k) for k in keys) else p
                for p in exc.problems
            ]
        ) from None
