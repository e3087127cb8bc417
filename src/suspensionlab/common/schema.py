"""Field-by-field checks of a parsed JSON document against a small declarative schema.

A reader (`common.reading.read_json`) proves a file is JSON; a schema proves it has the
types its user reads, so that a document of the right kind with a wrong field (a list
where a table is read, a metric given as a string, a settling array shorter than its
humps) is one line naming the file and the field, not a traceback deep in a renderer::

    SCENARIO = Obj({"label": Opt(STR), "speed": Opt(NUM)})
    check(doc, Obj({"scenarios": MapOf(SCENARIO)}, required=("scenarios",)), "ev.json")
    # InputError: ev.json: scenarios.hump.speed = 'fast': must be a number or null

Keys a schema does not name are allowed (a newer writer may add some). `Obj` takes an
optional `extra` check of the whole object for rules that tie fields together.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from .validation import InputError

__all__ = ["ANY", "BOOL", "INT", "NUM", "STR", "ListOf", "MapOf", "Obj", "Opt", "check",
           "depth"]


@dataclass(frozen=True)
class Type:
    """A leaf: a test of the value and what it must be, for the message."""

    test: Callable[[Any], bool]
    allowed: str


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


ANY = Type(lambda v: True, "anything")
STR = Type(lambda v: isinstance(v, str), "a string")
BOOL = Type(lambda v: isinstance(v, bool), "true or false")
INT = Type(lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer")
NUM = Type(_is_number, "a number")


@dataclass(frozen=True)
class Opt:
    """The inner schema, or null."""

    inner: Any


@dataclass(frozen=True)
class ListOf:
    """A list whose every item has the inner schema."""

    inner: Any


@dataclass(frozen=True)
class MapOf:
    """An object whose every value has the inner schema (keys are any strings)."""

    inner: Any


@dataclass(frozen=True)
class Obj:
    """An object with these fields (each optional unless in `required`)."""

    fields: Mapping[str, Any]
    required: tuple[str, ...] = ()
    extra: Callable[[dict, str], str | None] | None = field(default=None)
    """Called with the object and its path after its fields passed: a message (``"x.y =
    ...: must be ..."``) for a rule that ties fields together, or None."""


@dataclass(frozen=True)
class _Extra:
    rule: Callable[[dict, str], str | None]


def _shown(value: object) -> str:
    if isinstance(value, (dict, list)):
        return f"<a JSON {'object' if isinstance(value, dict) else 'list'}>"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _allowed(schema: Any) -> str:
    if isinstance(schema, Type):
        return schema.allowed
    if isinstance(schema, Opt):
        return f"{_allowed(schema.inner)} or null"
    if isinstance(schema, ListOf):
        return "a list"
    return "an object"


def _fail(path: str, value: object, schema: Any) -> str:
    return f"{path or 'the document'} = {_shown(value)}: must be {_allowed(schema)}"


def _check(value: Any, schema: Any, path: str) -> str | None:
    """The first problem as ``"path = value: must be ..."``, or None."""
    stack: list[tuple[Any, Any, str]] = [(value, schema, path)]
    while stack:
        value, schema, path = stack.pop()
        if isinstance(schema, _Extra):
            problem = schema.rule(value, path)
            if problem:
                return problem
            continue
        if isinstance(schema, Opt):
            if value is not None:
                stack.append((value, schema.inner, path))
            continue
        if isinstance(schema, Type):
            if not schema.test(value):
                return _fail(path, value, schema)
            continue
        if isinstance(schema, ListOf):
            if not isinstance(value, list):
                return _fail(path, value, schema)
            stack.extend((v, schema.inner, f"{path}[{i}]")
                         for i, v in reversed(list(enumerate(value))))
            continue
        if not isinstance(value, dict):
            return _fail(path, value, schema)
        prefix = f"{path}." if path else ""
        if isinstance(schema, MapOf):
            stack.extend((v, schema.inner, f"{prefix}{k}") for k, v in reversed(value.items()))
            continue
        for key in schema.required:
            if key not in value:
                return f"{prefix}{key}: missing; must be {_allowed(schema.fields[key])}"
        if schema.extra is not None:         # popped after the fields below
            stack.append((value, _Extra(schema.extra), path))
        stack.extend((value[k], s, f"{prefix}{k}") for k, s in reversed(schema.fields.items())
                     if k in value)
    return None


def check(doc: Any, schema: Any, source: str) -> Any:
    """Return `doc` if it has `schema`, else raise `InputError`:
    ``"<source>: <field> = <value>: must be <allowed>"``."""
    problem = _check(doc, schema, "")
    if problem:
        raise InputError(f"{source}: {problem}")
    return doc


def depth(doc: Any) -> int:
    """How deeply lists and objects nest in `doc` (a scalar: 0), counted without recursion."""
    deepest, stack = 0, [(doc, 0)]
    while stack:
        value, d = stack.pop()
        if isinstance(value, dict):
            stack.extend((v, d + 1) for v in value.values())
        elif isinstance(value, list):
            stack.extend((v, d + 1) for v in value)
        else:
            continue
        deepest = max(deepest, d + 1)
    return deepest
