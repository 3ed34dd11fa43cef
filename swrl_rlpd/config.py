"""Dataclass configs <-> command-line flags, so every CLI exposes the same fields; and the JSON a run
saves of them."""

from __future__ import annotations

import argparse
import dataclasses
import json
import typing
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _sequence_type(hint):
    """`hint` itself when it is a tuple or list type, the sequence inside Optional[...] of one, else None."""
    if typing.get_origin(hint) in (tuple, list):
        return hint
    if typing.get_origin(hint) is typing.Union:
        return next((a for a in typing.get_args(hint) if typing.get_origin(a) in (tuple, list)), None)
    return None


def _is_tuple(hint) -> bool:
    return typing.get_origin(_sequence_type(hint)) is tuple


def add_dataclass_args(parser: argparse.ArgumentParser, cls: type, prefix: str = "") -> None:
    """Add one flag per field of `cls` (scalars, tuples/lists of scalars, bools as --x/--no-x)."""
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        if not field.init:
            continue
        typ = hints[field.name]
        dest = prefix + field.name
        default = (
            field.default
            if field.default is not dataclasses.MISSING
            else field.default_factory()  # type: ignore[misc]
        )
        help_text = field.metadata.get("help", "") + f" (default: {default})"
        origin = typing.get_origin(typ)
        args = typing.get_args(typ)
        inner = next((a for a in args if a is not type(None)), None) if origin is typing.Union else None
        if typ is bool or (inner is bool and type(None) in args):  # bool or Optional[bool]: --x / --no-x
            parser.add_argument(
                _flag(dest), dest=dest, action=argparse.BooleanOptionalAction, default=None, help=help_text
            )
        elif _sequence_type(typ):  # tuple/list, or Optional of one: --x A B ...
            elem = (typing.get_args(_sequence_type(typ)) or (str,))[0]
            parser.add_argument(_flag(dest), dest=dest, type=elem, nargs="+", default=None, help=help_text)
        elif origin is typing.Union and type(None) in args:  # Optional[X]
            parser.add_argument(_flag(dest), dest=dest, type=inner, default=None, help=help_text)
        else:
            parser.add_argument(_flag(dest), dest=dest, type=typ, default=None, help=help_text)


def dataclass_from_args(cls: type[T], args: argparse.Namespace, prefix: str = "", **overrides: Any) -> T:
    """Build `cls` from parsed flags: flags that were not given keep the dataclass default."""
    values: dict[str, Any] = {}
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        value = getattr(args, prefix + field.name, None)
        if value is None:
            continue
        if _is_tuple(hints[field.name]):
            value = tuple(value)
        values[field.name] = value
    values.update(overrides)
    return cls(**values)


def save_config(config: Any, path: str | Path) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(dataclasses.asdict(config), indent=2, default=str) + "\n")

