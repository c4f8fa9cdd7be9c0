"""Loading and validating the YAML case tables in ``decks/``.

Every user-edited table is checked against a JSON schema (``post/schemas/``) and a few
cross-references before any simulation starts. An error names the file, the case and the
field, for example::

    decks/restitution.yaml: case 'sand': field 'material': unknown material 'sandd'
    (known: rubber, sand, wall)

YAML 1.1 (PyYAML) loads ``1e7`` as the STRING "1e7"; the loader here resolves such plain
scalars as floats, as YAML 1.2 does. A number written in quotes ("1e7") stays a string and
is rejected by the schema: a quoted value is a user's explicit choice of a string.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import yaml

__all__ = ["TableError", "load_yaml", "load_table", "case_ids", "require_known"]


class TableError(ValueError):
    """A case table is malformed; the message names the file, the case and the field."""


# YAML 1.2 float syntax: also matches 1e7, 5.0e6, 1e-5 (YAML 1.1 requires a dot and a sign).
_FLOAT_RE = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class _Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats and an error on duplicated mapping keys."""


_Loader.yaml_implicit_resolvers = {
    key: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:float"]
    for key, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_RE, list("-+0123456789."))


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    keys = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in keys:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicated key {key!r}", key_node.start_mark
            )
        keys.add(key)
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file with YAML 1.2 number rules; raise `TableError` naming the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise TableError(f"{path}: cannot read: {err.strerror}") from None
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise TableError(f"{path}: YAML syntax error{where}: {problem}") from None


def schema(name: str) -> dict:
    """The schema ``post/schemas/<name>.schema.yaml`` as a mapping."""
    return _schema(name)


def _schema(name: str) -> dict:
    text = resources.files("post.schemas").joinpath(f"{name}.schema.yaml").read_text()
    return yaml.load(text, Loader=_Loader)


def _case_of(instance: Any, path: list) -> tuple[str | None, str]:
    """The id of the innermost list item with an ``id`` on ``path``, and the field path below it."""
    case, below, node = None, [], instance
    for step in path:
        below.append(step)
        try:
            node = node[step]
        except (KeyError, IndexError, TypeError):
            break  # a missing or unknown field: it names the end of the path
        if isinstance(step, int) and isinstance(node, dict) and "id" in node:
            case, below = str(node["id"]), []
        elif isinstance(step, int) and isinstance(node, dict) and isinstance(node.get("between"), list):
            case, below = "-".join(map(str, node["between"])), []  # a pair is named by its materials
    return case, ".".join(str(p) for p in below)


def _describe(error: jsonschema.ValidationError, instance: Any) -> str:
    path = list(error.absolute_path)
    if error.validator == "additionalProperties":
        extra = sorted(set(error.instance) - set(error.schema.get("properties", {})))
        path = path + [extra[0]] if extra else path
        message = "unknown field (a typo?); allowed: " + ", ".join(sorted(error.schema["properties"]))
    elif error.validator == "required":
        missing = [f for f in error.validator_value if f not in error.instance]
        path = path + [missing[0]] if missing else path
        message = "required field is missing"
    elif error.validator == "type" and isinstance(error.instance, str):
        message = f"{error.instance!r} is a string, expected {error.validator_value}"
        if _FLOAT_RE.match(error.instance.strip()) or error.instance.strip().lstrip("-+").isdigit():
            message += " (remove the quotes to write a number)"
    else:
        message = error.message
    case, field = _case_of(instance, path)
    where = f"case {case!r}: " if case is not None else ""
    return f"{where}field {field or '(top level)'!r}: {message}"


def load_table(path: str | Path, schema: str) -> dict:
    """Load a case table and validate it against ``post/schemas/<schema>.schema.yaml``.

    Schema defaults are NOT filled in: a table states its values. All schema errors are
    reported at once, one per line.
    """
    path = Path(path)
    data = load_yaml(path)
    validator = jsonschema.Draft202012Validator(_schema(schema))
    errors = sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        raise TableError("\n".join(f"{path}: {_describe(e, data)}" for e in errors))
    return data


def case_ids(path: str | Path, cases: list[dict], what: str = "case") -> list[str]:
    """The ids of ``cases``; a duplicated id is an error naming it."""
    seen: set[str] = set()
    for case in cases:
        if case["id"] in seen:
            raise TableError(f"{path}: {what} {case['id']!r}: field 'id': duplicated id")
        seen.add(case["id"])
    return [c["id"] for c in cases]


def require_known(path: str | Path, case: str, field: str, value: str, known) -> None:
    """Raise `TableError` when ``value`` is not one of ``known``."""
    if value not in known:
        raise TableError(
            f"{path}: case {case!r}: field {field!r}: unknown {field.split('.')[-1]} "
            f"{value!r} (known: {', '.join(sorted(known))})"
        )
