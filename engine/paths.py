"""Parameter paths: one grammar for ``--set``, ``--param`` and every request's ``path``.

A path names one scalar of a scenario: ``group.field`` (``gait.d``, ``body.M4``) or, for the
tuple fields, ``group.field.index`` (``body.motor_masses.3``, ``body.com_fractions.2``; indices
from 0 in the field's own order, e.g. eq. (1) for the motor masses). ``parse_path`` checks a
path against the scenario's fields; ``set_path`` writes a value into a (partial) scenario dict
as ``scenario_from_dict`` reads it, ``get_path`` reads one from a ``Scenario``.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

from .errors import ParameterError
from .params import Scenario, scenario_to_dict

_DEFAULT = scenario_to_dict(Scenario())


@dataclass(frozen=True)
class Path:
    """A checked path: ``group``, ``field`` and the element ``index`` of a tuple field."""

    group: str
    field: str
    index: int | None = None

    def __str__(self) -> str:
        base = f"{self.group}.{self.field}"
        return base if self.index is None else f"{base}.{self.index}"


def split_path(text: str, where: str = "path") -> Path:
    """The syntax alone: ``"body.motor_masses.3"`` → ``Path("body", "motor_masses", 3)``,
    ``"gait.d"`` → ``Path("gait", "d")``; names are not checked (``parse_path`` does)."""
    if not isinstance(text, str):
        raise ParameterError(where, f"must be a string like gait.d, got {text!r}")
    parts = text.strip().split(".")
    if len(parts) not in (2, 3) or not all(parts) or (len(parts) == 3 and not parts[2].isdigit()):
        raise ParameterError(
            where,
            f"{text!r}: expected GROUP.FIELD or GROUP.FIELD.INDEX, "
            "e.g. gait.d or body.motor_masses.3",
        )
    return Path(parts[0], parts[1], int(parts[2]) if len(parts) == 3 else None)


def parse_path(text: str, where: str = "path") -> Path:
    """``split_path`` and a check against the scenario's fields: unknown groups or fields, a
    missing or out-of-range index, or an index on a scalar field raise ``ParameterError`` at
    ``where`` naming what is known."""
    if not isinstance(text, str):
        raise ParameterError(where, f"must be a string like gait.d, got {text!r}")
    parts = text.strip().split(".")
    if len(parts) not in (2, 3) or not all(parts):
        raise ParameterError(
            where,
            f"{text!r}: expected GROUP.FIELD or GROUP.FIELD.INDEX, "
            "e.g. gait.d or body.motor_masses.3",
        )
    group, name = parts[0], parts[1]
    if group not in _DEFAULT:
        raise ParameterError(
            where, f"{text!r}: unknown group {group!r}; known: {', '.join(_DEFAULT)}"
        )
    fields = _DEFAULT[group]
    if name not in fields:
        raise ParameterError(
            where,
            f"{text!r}: unknown field {name!r} of {group}; known: {', '.join(sorted(fields))}",
        )
    default = fields[name]
    if isinstance(default, list):
        if len(parts) != 3 or not parts[2].isdigit() or int(parts[2]) >= len(default):
            raise ParameterError(
                where,
                f"{text!r}: {group}.{name} has {len(default)} values; "
                f"name one as {group}.{name}.INDEX with INDEX in "
                f"0..{len(default) - 1}",
            )
        return Path(group, name, int(parts[2]))
    if len(parts) == 3:
        raise ParameterError(where, f"{text!r}: {group}.{name} is a single value, not a list")
    return Path(group, name)


def set_path(
    data: dict[str, Any], path: Path, value: Any, base: Scenario | None = None
) -> dict[str, Any]:
    """A copy of the partial scenario ``data`` with ``path`` set to ``value``; an element of a
    tuple field is set within the field's values in ``data``, else those of ``base`` (default:
    the paper's scenario)."""
    out = copy.deepcopy(data)
    if path.index is not None and path.field not in _DEFAULT.get(path.group, {}):
        raise ParameterError(f"{path.group}.{path.field}", "unknown field")
    group = out.setdefault(path.group, {})
    if not isinstance(group, dict):
        raise ParameterError(path.group, "must be an object of fields")
    if path.index is None:
        group[path.field] = value
        return out
    values = group.get(path.field)
    if values is None:
        values = list(getattr(getattr(base or Scenario(), path.group), path.field))
    if not isinstance(values, (list, tuple)):
        raise ParameterError(f"{path.group}.{path.field}", "must be a list of numbers")
    values = list(values)
    if path.index >= len(values):
        raise ParameterError(str(path), f"index {path.index} out of range for {len(values)} values")
    values[path.index] = value
    group[path.field] = values
    return out


def get_path(sc: Scenario, path: Path) -> Any:
    """The value at ``path`` in the scenario ``sc``."""
    value = getattr(getattr(sc, path.group), path.field)
    return value if path.index is None else value[path.index]


def known_paths() -> list[str]:
    """Every path of a scalar (numbers, switches), tuple elements included."""
    out = []
    for group, fields in _DEFAULT.items():
        for name, default in fields.items():
            if isinstance(default, list):
                out.extend(f"{group}.{name}.{i}" for i in range(len(default)))
            else:
                out.append(f"{group}.{name}")
    return out


__all__ = ["Path", "get_path", "known_paths", "parse_path", "set_path", "split_path"]
