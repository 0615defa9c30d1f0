"""A YAML loader without YAML 1.1's surprises, for the user's geometry files.

YAML 1.1 (PyYAML) lets the last of two equal keys win silently, reads ``5e-2`` as a
string, ``1_0`` as 10, ``010`` as 8 and ``1:30`` as 90. :func:`strict_load` refuses a
duplicate key, reads ``5e-2`` as a number, and takes plain decimal numbers only
(:data:`orthoglide_pin.numbers.PLAIN_NUMBER`; ``010`` is 10).

A module of its own so that PyYAML is imported only where a user's file is read (the
built-in prototype needs no YAML: ``orthoglide postures`` starts without it).
"""

from __future__ import annotations

import re
from typing import Any

import yaml
from yaml import YAMLError

from .numbers import PLAIN_NUMBER

_SPECIAL_FLOATS = (".inf", "+.inf", "-.inf", ".nan")


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader with duplicate keys refused and numbers read as written."""


def _mapping_without_duplicates(loader: StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    loader.flatten_mapping(node)
    seen: dict = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            first = seen.setdefault(key, key_node.start_mark.line + 1)
        except TypeError:  # an unhashable key: the base class says so
            break
        if first != key_node.start_mark.line + 1:
            raise yaml.constructor.ConstructorError(
                None, None, f"key {key!r} appears twice (lines {first} and {key_node.start_mark.line + 1})", key_node.start_mark
            )
    return loader.construct_mapping(node, deep=deep)


def _plain_number(loader: StrictLoader, node: yaml.ScalarNode) -> float | int:
    text = str(loader.construct_scalar(node)).strip()
    if text.lower() in _SPECIAL_FLOATS:
        return loader.construct_yaml_float(node)
    if not PLAIN_NUMBER.fullmatch(text):
        raise yaml.constructor.ConstructorError(
            None, None, f"{text!r} is not a plain decimal number (write e.g. 310.25, -5 or 5e-2)", node.start_mark
        )
    return int(text) if text.lstrip("+-").isdigit() else float(text)


StrictLoader.add_constructor("tag:yaml.org,2002:map", _mapping_without_duplicates)
StrictLoader.add_constructor("tag:yaml.org,2002:int", _plain_number)
StrictLoader.add_constructor("tag:yaml.org,2002:float", _plain_number)
StrictLoader.add_implicit_resolver(  # 5e-2, 5.0e2: numbers YAML 1.1 would read as strings
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)[eE][-+]?\d+$"), list("-+0123456789.")
)


def strict_load(text: str) -> Any:
    """The YAML document in ``text`` (None if empty).

    Raises:
        YAMLError: not valid YAML, a duplicate key, or a number that is not plain decimal.
    """
    return yaml.load(text, Loader=StrictLoader)  # noqa: S506 - a SafeLoader subclass


def yaml_problem(exc: YAMLError) -> str:
    """One line: where (line, column) and what."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"not valid YAML: {where}{problem}"


__all__ = ["StrictLoader", "YAMLError", "strict_load", "yaml_problem"]
