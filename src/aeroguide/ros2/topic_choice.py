"""Which topic of a bag plays which role, for bags of any origin (``aeroguide evaluate``).

:func:`choose_topics` resolves each role :func:`~aeroguide.ros2.evaluate.evaluate_bag`
reads, in this order:

1. **given**: a role whose name in the :class:`~aeroguide.ros2.topics.TopicMap` differs
   from the default must exist with the role's type (else :class:`BagError`);
   (a ``lazy`` role, the odometry, only where it is used);
2. **default name**: the default topic, if the bag has it with the role's type (a topic of that
   name with another type is an error that names both types);
3. **by type**: roles that may be found by type (``wrench``, ``handle_pose``,
   ``robot_odometry``) take the only topic of their type that is neither taken by another
   role nor named as one of the other roles of the map (e.g. ``/aeroguide/ground_truth/…``).
   Two or more candidates: :class:`AmbiguousTopicError`, which lists them.

The desired force ``guidance_force`` is never chosen by type: any other ``WrenchStamped`` topic
(a second sensor, a command) would silently change the force error; it is used when given or
present under its default name. A role that is optional and not found is reported as absent.

Examples
--------
>>> from aeroguide.ros2.topics import POSE_STAMPED, WRENCH_STAMPED
>>> have = {"/drone/cable_wrench": WRENCH_STAMPED, "/human/handle_pose": POSE_STAMPED}
>>> tm, chosen = choose_topics(have, TopicMap(), EVALUATE_ROLES)
>>> tm.wrench, chosen["wrench"].how
('/drone/cable_wrench', 'by type: the only WrenchStamped topic')
>>> chosen["guidance_force"].topic is None
True
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from aeroguide.ros2.bag import BagError
from aeroguide.ros2.topics import ODOMETRY, POSE_STAMPED, WRENCH_STAMPED, TopicMap

__all__ = [
    "EVALUATE_ROLES",
    "AmbiguousTopicError",
    "Chosen",
    "RoleSpec",
    "choose_topics",
]


@dataclass(frozen=True)
class RoleSpec:
    """A role to resolve: message type, what it is (for messages), whether it is required,
    whether it may be chosen by type, whether a given name is checked only where the topic is
    used (``lazy``), and a hint for the error of a given name that is missing."""

    msgtype: str
    what: str
    required: bool = True
    by_type: bool = True
    lazy: bool = False
    hint: str = ""


EVALUATE_ROLES: dict[str, RoleSpec] = {
    "wrench": RoleSpec(WRENCH_STAMPED, "wrench"),
    "handle_pose": RoleSpec(POSE_STAMPED, "handle pose"),
    "guidance_force": RoleSpec(
        WRENCH_STAMPED,
        "guidance force",
        required=False,
        by_type=False,
        hint=" (give gamma_max, and direction, for a bag without the desired force)",
    ),
    "robot_odometry": RoleSpec(ODOMETRY, "robot odometry", required=False, lazy=True),
}
"""The roles :func:`~aeroguide.ros2.evaluate.evaluate_bag` reads."""


@dataclass(frozen=True)
class Chosen:
    """The topic chosen for a role (``None``: absent) and how it was chosen (or why none)."""

    topic: str | None
    how: str

    def to_dict(self) -> dict[str, str | None]:
        """JSON-ready form."""
        return {"topic": self.topic, "chosen": self.how}


class AmbiguousTopicError(BagError):
    """Several topics of a role's type could play the role (``candidates``, sorted)."""

    def __init__(self, role: str, spec: RoleSpec, candidates: list[str]) -> None:
        self.role, self.msgtype, self.candidates = role, spec.msgtype, candidates
        self.summary = (
            f"{len(candidates)} {spec.msgtype} topics could be the {spec.what}: "
            + ", ".join(candidates)
        )
        super().__init__(f"{self.summary} (name one for the role {role!r} in the TopicMap)")


def _describe(have: Mapping[str, str], counts: Mapping[str, int]) -> str:
    return (
        "\n".join(
            f"  {t} ({m}" + (f", {counts[t]} msgs)" if t in counts else ")")
            for t, m in sorted(have.items())
        )
        or "  (no topics)"
    )


def choose_topics(
    have: Mapping[str, str],
    topics: TopicMap,
    roles: Mapping[str, RoleSpec],
    counts: Mapping[str, int] | None = None,
) -> tuple[TopicMap, dict[str, Chosen]]:
    """Resolve ``roles`` against a bag's topics (see the module notes).

    Parameters
    ----------
    have : mapping of str to str
        The bag's topics and their message types (:attr:`BagInfo.topics`).
    topics : TopicMap
        Names given by the user; roles at their default name count as not given.
    roles : mapping of role to RoleSpec
    counts : mapping of str to int, optional
        Message counts per topic, shown in error messages.

    Returns
    -------
    TopicMap
        ``topics`` with every role found by type renamed to its topic.
    dict of role to Chosen

    Raises
    ------
    BagError
        A given topic missing or of another type, a default-named topic of another type, a
        required role without candidate.
    AmbiguousTopicError
        Several candidates of a role's type.
    """
    default = TopicMap()
    counts = counts or {}
    chosen: dict[str, Chosen] = {}
    pending = []
    for role, spec in roles.items():
        name = getattr(topics, role)
        given = name != getattr(default, role)
        if name in have and have[name] != spec.msgtype:
            raise BagError(
                f"{spec.what} topic {name!r} has type {have[name]!r}, expected "
                f"{spec.msgtype!r}{'' if given else ' (its default name)'}"
            )
        if name in have:
            chosen[role] = Chosen(name, "given" if given else "default name")
        elif given and spec.lazy:
            chosen[role] = Chosen(None, f"given {name!r}, not in the bag")
        elif given:
            raise BagError(
                f"no {spec.what} topic {name!r} in the bag{spec.hint}; it has:\n"
                + _describe(have, counts)
            )
        else:
            pending.append(role)
    taken = {c.topic for c in chosen.values()}
    named = {getattr(topics, r) for r in type(topics).model_fields if r not in pending}
    updates = {}
    for role in pending:
        spec = roles[role]
        if not spec.by_type:
            chosen[role] = Chosen(None, f"no topic {getattr(topics, role)!r}")
            continue
        cands = sorted(
            t for t, m in have.items() if m == spec.msgtype and t not in taken and t not in named
        )
        if len(cands) > 1:
            if spec.required:
                raise AmbiguousTopicError(role, spec, cands)
            chosen[role] = Chosen(None, f"{len(cands)} candidates: {', '.join(cands)}")
        elif cands:
            short = spec.msgtype.rsplit("/", 1)[-1]
            chosen[role] = Chosen(cands[0], f"by type: the only {short} topic")
            taken.add(cands[0])
            updates[role] = cands[0]
        elif spec.required:
            raise BagError(
                f"no {spec.msgtype} topic for the {spec.what} (none named "
                f"{getattr(topics, role)!r} and none of that type); the bag has:\n"
                f"{_describe(have, counts)}"
            )
        else:
            chosen[role] = Chosen(None, f"no {spec.msgtype} topic")
    tm = topics.model_copy(update=updates) if updates else topics
    return tm, chosen
