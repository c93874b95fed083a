"""Turn pydantic validation errors into lines ``dotted.path: value=<v>: <rule>``.

One line per fault, all faults at once: the field's dotted path in the scenario, the value
given, and the rule it breaks, in words a user of the CLI can act on (a gain that fails every
accepted form is reported once, not once per form; the paper's cross-field conditions are
reported against the field they name).

Examples
--------
>>> from pydantic import ValidationError
>>> from aeroguide.params import Scenario
>>> try:
...     Scenario.model_validate({"human": {"m_h": 0}, "cable": {"k_c": "stiff"}})
... except ValidationError as e:
...     for line in format_validation_error(e):
...         print(line)
human.m_h: value=0: must be > 0
cable.k_c: value='stiff': must be a number
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Any, get_args, get_origin

from pydantic import BaseModel, ValidationError

from aeroguide.params import Scenario

__all__ = ["closest_key", "dotted_keys", "fmt_value", "format_validation_error"]

_MODEL_MSG = re.compile(
    r"^(?P<name>[A-Za-z_][\w.]*) = (?P<value>\([^)]*\)|\[[^\]]*\]|\S+) (?P<rule>.*)$", re.S
)


def fmt_value(v: Any, limit: int = 80) -> str:
    """Short, TOML-like rendering of an input value for messages."""
    if isinstance(v, str):
        s = repr(v)
    elif isinstance(v, bool):
        s = str(v).lower()
    elif isinstance(v, float):
        s = "nan" if math.isnan(v) else ("inf" if v == math.inf else repr(v))
        s = "-inf" if v == -math.inf else s
    elif isinstance(v, list | tuple):
        s = "[" + ", ".join(fmt_value(x, limit) for x in v) + "]"
    elif isinstance(v, dict):
        s = "{" + ", ".join(f"{k} = {fmt_value(x, limit)}" for k, x in v.items()) + "}"
    else:
        s = str(v)
    return s if len(s) <= limit else s[: limit - 3] + "..."


def _field_model(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model class behind a field annotation, if any (``X`` or ``X | None``)."""
    models = _field_models(annotation)
    return models[0] if len(models) == 1 else None


def _field_models(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic model classes of a field annotation: ``[X]`` for ``X`` or ``X | None``,
    the members of a union of models (the estimator spec, discriminated by ``method``)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    if get_origin(annotation) is not None:
        models = [m for a in get_args(annotation) for m in _field_models(a)]
        if len(models) == 1 or all(len(_field_models(a)) == 1 for a in get_args(annotation)):
            return models
    return []


def _tagged_member(field: Any, tag: Any) -> type[BaseModel] | None:
    """The member of a discriminated-union field whose tag is ``tag`` (a loc part), if any."""
    if not isinstance(tag, str) or not field.discriminator:
        return None
    for m in _field_models(field.annotation):
        if m.model_fields[field.discriminator].default == tag:
            return m
    return None


def dotted_keys(model: type[BaseModel], sections: bool = False) -> list[str]:
    """Every dotted path that can be set in ``model``: its fields, through nested models.

    Parameters
    ----------
    model : type of pydantic.BaseModel
    sections : bool
        Also list the paths of the nested models themselves (``human``, ``realism.tracking``).

    Examples
    --------
    >>> dotted_keys(Scenario)[:3]
    ['name', 'human.m_h', 'human.b_h']
    >>> "human" in dotted_keys(Scenario), "human" in dotted_keys(Scenario, sections=True)
    (False, True)
    """
    out: list[str] = []
    for name, field in model.model_fields.items():
        subs = _field_models(field.annotation)
        if not subs:
            out.append(name)
        else:
            out += [name] if sections else []
            keys = [f"{name}.{key}" for sub in subs for key in dotted_keys(sub, sections)]
            out += list(dict.fromkeys(keys))  # a union's members share keys (``method``)
    return out


def closest_key(key: str, model: type[BaseModel]) -> str | None:
    """The valid dotted path of ``model`` that an unknown ``key`` most likely meant.

    First a path that ends with the whole key (a section left out: ``human.b_h`` for
    ``scenario.human.b_h``), then the closest name in the same section, then the closest
    full path (ratio ≥ 0.6) among those with a similar last name (ratio ≥ 0.75), the
    ratios of :class:`difflib.SequenceMatcher`; ``None`` when nothing is close.

    Examples
    --------
    >>> closest_key("human.b_hh", Scenario), closest_key("humann.b_h", Scenario)
    ('human.b_h', 'human.b_h')
    >>> closest_key("duration", Scenario), closest_key("sim.durationn", Scenario)
    ('sim.duration', 'sim.duration')
    >>> closest_key("zzz", Scenario), closest_key("foo.bar", Scenario)
    (None, None)
    """
    keys = dotted_keys(model, sections=True)
    if key in keys:
        return None
    tails = [k for k in keys if k.endswith("." + key)]
    if tails:
        return min(tails, key=len)
    parent, _, leaf = key.rpartition(".")
    siblings = {k.rpartition(".")[2]: k for k in keys if k.rpartition(".")[0] == parent}
    close = difflib.get_close_matches(leaf, list(siblings), n=1, cutoff=0.6)
    if close:
        return siblings[close[0]]
    similar = [k for k in keys if _ratio(leaf, k.rpartition(".")[2]) >= 0.75]
    close = difflib.get_close_matches(key, similar, n=1, cutoff=0.6)
    return close[0] if close else None


def _ratio(a: str, b: str) -> float:
    return difflib.SequenceMatcher(None, a, b).ratio()


def _flatten(path: str, value: Any) -> list[tuple[str, Any]]:
    """``(dotted path, value)`` of each leaf of a (nested) dict of settings, in order
    (iterative: a key of any depth, e.g. from ``--set a.a.a…=1``, is fine)."""
    out, todo = [], [(path, value)]
    while todo:
        p, v = todo.pop()
        if isinstance(v, dict) and v:
            todo += [(f"{p}.{k}", x) for k, x in reversed(v.items())]
        else:
            out.append((p, v))
    return out


def _unknown_key_lines(
    path: str, value: Any, model: type[BaseModel] | None, note: str = ""
) -> list[str]:
    """``key: value=<v>: unknown key[note]; did you mean <closest>?`` for each leaf given."""
    lines = []
    for key, v in _flatten(path, value):
        hint = closest_key(key, model) if model is not None else None
        lines.append(
            f"{key}: value={fmt_value(v)}: unknown key{note}"
            + (f"; did you mean {hint}?" if hint else "")
        )
    return lines


def _member_note(loc: tuple[Any, ...], root: type[BaseModel] | None) -> str:
    """For an unknown key inside a member of a discriminated union: which member, and its
    keys (``estimator.window`` is a key of ``method = "savgol"``, not of ``"kalman"``)."""
    model = root
    for i, part in enumerate(loc[:-1]):
        if model is None or not isinstance(part, str) or part not in model.model_fields:
            return ""
        field = model.model_fields[part]
        member = _tagged_member(field, loc[i + 1])
        if member is not None:
            keys = ", ".join(k for k in member.model_fields if k != field.discriminator)
            return f" for {field.discriminator} = {loc[i + 1]!r} (its keys: {keys or 'none'})"
        model = _field_model(field.annotation)
    return ""


def _split_loc(
    loc: tuple[Any, ...], root: type[BaseModel] | None = Scenario
) -> tuple[str, bool, tuple[Any, ...]]:
    """Split a pydantic ``loc`` into (dotted path, whether a union branch is named, rest).

    Model field names and tuple indices make the path; a string that is neither (a union
    member tag such as ``'float'``) marks a union branch, and everything after it is dropped.
    Without a ``root`` model every part is a name of the path.
    """
    model: type[BaseModel] | None = root
    path = ""
    skip = -1
    for i, part in enumerate(loc):
        if i == skip:
            continue
        if isinstance(part, int):
            path += f"[{part}]"
            continue
        if root is None:
            path += ("." if path else "") + str(part)
            continue
        if model is not None and part not in model.model_fields and i == len(loc) - 1:
            path += ("." if path else "") + part  # an unknown key
            return path, False, ()
        if model is not None and part in model.model_fields:
            path += ("." if path else "") + part
            field = model.model_fields[part]
            model = _field_model(field.annotation)
            member = _tagged_member(field, loc[i + 1]) if i + 1 < len(loc) else None
            if member is not None:  # a discriminated union: its tag is not part of the path
                model, skip = member, i + 1
            continue
        return path, True, loc[i:]
    return path, False, ()


_UNION_TAGS = {
    "float": "a number",
    "int": "an integer",
    "str": "a string",
    "tuple[float, float, float]": "a list of 3 numbers",
    "tuple[tuple[float, float, float], tuple[float, float, float], "
    "tuple[float, float, float]]": "a 3×3 matrix (3 lists of 3 numbers)",
}


def _rule(err: dict[str, Any]) -> str:
    """Human-readable rule for one pydantic error."""
    kind, ctx = err["type"], err.get("ctx") or {}
    bounds = {"greater_than": (">", "gt"), "greater_than_equal": (">=", "ge")}
    bounds |= {"less_than": ("<", "lt"), "less_than_equal": ("<=", "le")}
    if kind in bounds:
        op, name = bounds[kind]
        return f"must be {op} {ctx[name]:g}"
    if kind == "finite_number":
        return "must be a finite number (not NaN or inf)"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected', '?')}"
    if kind in ("float_type", "float_parsing"):
        return "must be a number"
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return "must be an integer"
    if kind in ("string_type",):
        return "must be a string"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return "must be a table (a section of keys)"
    if kind in ("tuple_type", "list_type"):
        return "must be a list"
    if kind == "too_long":
        return f"must have at most {ctx.get('max_length', '?')} entries"
    if kind == "too_short":
        return f"must have at least {ctx.get('min_length', '?')} entries"
    if kind == "missing":
        return "required"
    msg = str(err["msg"])
    for prefix in ("Value error, ", "Assertion failed, "):
        msg = msg.removeprefix(prefix)
    return msg


def format_validation_error(
    exc: ValidationError, model: type[BaseModel] | None = Scenario
) -> list[str]:
    """One line ``dotted.path: value=<v>: <rule>`` per fault of a validation of ``model``.

    ``model`` is the validated class (default the scenario; ``None``: paths as pydantic gives
    them). An unknown key gets the closest valid one (:func:`closest_key`), and an unknown
    section is reported key by key. Errors of the alternatives of a union field (a gain given as scalar, diagonal or matrix)
    are merged into one line per field; errors of the model-level checks of
    :mod:`aeroguide.params` (``0 < f_z < m_H g``, ``control_dt`` a multiple of ``dt``) are
    attributed to the field they name.

    Examples
    --------
    >>> try:
    ...     Scenario.model_validate({"human": {"b_h": "soft"}, "sim": {"control_dt": 0.0015}})
    ... except ValidationError as e:
    ...     print("\\n".join(format_validation_error(e)))
    human.b_h: value='soft': must be a number, a list of 3 numbers or a 3×3 matrix (3 lists of 3 numbers)
    sim.control_dt: value=0.0015: must be an integer multiple (≥ 1) of dt = 0.001; the ratio is 1.5
    """  # noqa: E501
    lines: list[str] = []
    unions: dict[str, list[tuple[str, dict[str, Any]]]] = {}
    order: list[tuple[str, str]] = []  # ("line", text) or ("union", path)
    for err in exc.errors():
        loc = tuple(err["loc"])
        path, in_union, rest = _split_loc(loc, model)
        if err["type"] == "extra_forbidden":
            note = _member_note(loc, model)
            order += [("line", x) for x in _unknown_key_lines(path, err.get("input"), model, note)]
            continue
        if in_union:
            if path not in unions:
                unions[path] = []
                order.append(("union", path))
            unions[path].append((str(rest[0]), err))
            continue
        value = err.get("input")
        if err["type"] in ("value_error", "assertion_error") and isinstance(value, dict):
            # a model-level check: its message names the field and value itself
            m = _MODEL_MSG.match(_rule(err))
            if m:
                name = m["name"]
                full = name if "." in name or not path else f"{path}.{name}"
                order.append(("line", f"{full}: value={m['value']}: {m['rule']}"))
            else:
                order.append(("line", f"{path or 'scenario'}: {_rule(err)}"))
            continue
        if err["type"] == "missing" and loc and isinstance(loc[-1], int):
            # a too-short vector: report the vector, not the missing entry
            path = path[: path.rfind("[")]
            text = f"{path}: value={fmt_value(value)}: must have 3 entries"
        else:
            text = f"{path or 'scenario'}: value={fmt_value(value)}: {_rule(err)}"
        order.append(("line", text))
    for kind, item in order:
        if kind == "line":
            text = item
        else:
            branches = unions[item]
            value = branches[0][1].get("input")
            if any(e["type"] == "finite_number" for _, e in branches):
                rule = "must be a finite number (not NaN or inf)"
            else:
                names = list(dict.fromkeys(_UNION_TAGS.get(tag, tag) for tag, _ in branches))
                rule = "must be " + (
                    names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]
                )
            text = f"{item}: value={fmt_value(value)}: {rule}"
        if text not in lines:
            lines.append(text)
    return lines


# ------------------------------------------------------------------------- load / dump
