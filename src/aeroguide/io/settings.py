"""``KEY=VALUE`` overrides of any settings model, and its settings as commented TOML.

The scenario has its own loader (:mod:`aeroguide.io.scenario_file`, with files); the other
frozen pydantic settings of the package (``aeroguide reproduce --set`` on
:class:`~aeroguide.experiments.reproduce.ReproduceConfig`, ``aeroguide node --node-set`` on
:class:`~aeroguide.runtime.NodeConfig`) are changed with :func:`apply_overrides`, whose
:class:`SettingsError` carries one line per fault in the scenario's format,
``dotted.path: value=<v>: <rule>``, with the closest valid key for an unknown one.
:func:`settings_toml` prints a model's settings as TOML with each field's description.

Examples
--------
>>> from aeroguide.params import Scenario
>>> apply_overrides(Scenario(), ["sim.duration=2"]).sim.duration
2.0
>>> try:
...     apply_overrides(Scenario(), ["sim.durations=2", "sim.dt"], "--x", "sim.dt=0.01")
... except SettingsError as e:
...     print("\\n".join(e.errors))
--x 'sim.dt': expected KEY=VALUE (e.g. --x sim.dt=0.01)
sim.durations: value=2: unknown key; did you mean sim.duration?
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Sequence
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from aeroguide.io.scenario_file import _toml_literal, parse_override
from aeroguide.io.validation_errors import _field_models, format_validation_error
from aeroguide.params import with_dotted_updates

__all__ = ["SettingsError", "apply_overrides", "settings_toml"]

M = TypeVar("M", bound=BaseModel)

COMMENT_WIDTH = 80
"""Width of the comment lines of :func:`settings_toml` (they are wrapped, keys are not)."""


class SettingsError(ValueError):
    """Invalid ``KEY=VALUE`` overrides: one message per fault, all found in one pass.

    Examples
    --------
    >>> SettingsError(["a: value=1: must be > 2"]).errors
    ['a: value=1: must be > 2']
    """

    def __init__(self, errors: Sequence[str]) -> None:
        self.errors: list[str] = list(errors)
        super().__init__("\n".join(self.errors))


def apply_overrides(
    model: M, texts: Iterable[str], option: str = "--set", example: str = "human.b_h=15"
) -> M:
    """A validated copy of ``model`` with each ``KEY=VALUE`` of ``texts`` applied.

    Parameters
    ----------
    model : pydantic.BaseModel
        Settings with nested sections, e.g. a ``ReproduceConfig()``.
    texts : iterable of str
        ``KEY=VALUE`` items (:func:`~aeroguide.io.scenario_file.parse_override`).
    option, example : str
        The command-line option and an example item of it, for the messages.

    Raises
    ------
    SettingsError
        With every malformed item, unknown key (and the closest valid one) and invalid value.
    """
    errors: list[str] = []
    updates: dict[str, Any] = {}
    for text in texts:
        try:
            key, value = parse_override(text, option, example)
            updates[key] = value
        except ValueError as exc:
            errors.append(str(exc))
    try:
        result = with_dotted_updates(model, updates)
    except ValidationError as exc:
        errors += format_validation_error(exc, type(model))
    except ValueError as exc:  # a path through a plain value
        errors.append(f"{option} {exc}")
    if errors:
        raise SettingsError(errors)
    return result


def settings_toml(model: BaseModel, head: Sequence[str] = ()) -> str:
    """``model`` as TOML, each key preceded by its field's description as a comment.

    Sections (nested models) become tables; a ``None`` value (not set) is a comment
    ``# key = (not set)``. ``head`` lines come first, as comments; descriptions are wrapped to
    :data:`COMMENT_WIDTH` columns.

    Examples
    --------
    >>> from aeroguide.params import Scenario
    >>> text = settings_toml(Scenario(), ["the defaults"])
    >>> print(text[: text.index("[robot]")].split("[cable]")[1].strip())
    # elastic coefficient k_c [N/m] (assumption)
    k_c = 500.0
    # rest length l̄_c [m] (paper: 1.5 m)
    l_c = 1.5
    >>> import tomllib
    >>> Scenario.model_validate(tomllib.loads(text)) == Scenario()
    True
    """
    lines = [f"# {h}" if h else "" for h in head]
    lines += _table(model, "")
    return "\n".join(lines).strip("\n") + "\n"


def _table(model: BaseModel, name: str) -> list[str]:
    lines: list[str] = []
    sections = []
    data = model.model_dump(mode="json")
    for key, field in type(model).model_fields.items():
        value = getattr(model, key)
        if isinstance(value, BaseModel) and _field_models(field.annotation):
            sections.append((key, value))
            continue
        if field.description:
            lines += [f"# {ln}" for ln in textwrap.wrap(field.description, COMMENT_WIDTH - 2)]
        unset = data[key] is None  # TOML has no null: shown as a comment
        lines.append(f"# {key} = (not set)" if unset else f"{key} = {_toml_literal(data[key])}")
    if lines and name:  # a section with no keys of its own needs no header
        lines = ["", f"[{name}]", *lines]
    for key, value in sections:
        lines += _table(value, f"{name}.{key}" if name else key)
    return lines
