"""Fuzzing the node's configuration (docs/fuzzing.md): ``--node-set KEY=VALUE`` items over
every :class:`NodeConfig` field with random values (every type, NaN, inf, huge and tiny
numbers). Property: a ``ValidationError``/``ValueError`` naming the field, or a config whose
node builds, steps and guides on a clean feed with finite set-points."""

from __future__ import annotations

from typing import get_args

import numpy as np
import pytest
from hypothesis import event, example, given
from hypothesis import strategies as st
from pydantic import BaseModel, ValidationError

from aeroguide import Scenario
from aeroguide.io.scenario_file import parse_override
from aeroguide.runtime import GuidanceNode, NodeConfig


def _keys(model: type[BaseModel], prefix: str = "") -> list[str]:
    out = []
    for name, field in model.model_fields.items():
        sub = field.annotation
        members = get_args(sub) if field.discriminator else (sub,)  # the estimator union
        if all(isinstance(m, type) and issubclass(m, BaseModel) for m in members):
            for m in members:
                out += [k for k in _keys(m, f"{prefix}{name}.") if k not in out]
        else:
            out.append(prefix + name)
    return out


KEYS = _keys(NodeConfig)
GAMMA_H = Scenario().with_updates({"controller.law": "gamma_h"})  # the law that reads v_H
numbers = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
    [5e-324, 1e-300, 1e-9, 0.5, 2.0, 1e9, 1e300, 1e308, 0, -1, 3, 10**5, 10**19, 10**400]
)
values = numbers.map(repr) | st.sampled_from(
    [
        "true",
        '"kalman"',
        '"measured"',
        '"finite_difference"',
        '"gait_ekf"',
        '"ca"',
        "[1, 2, 3]",
        "{}",
        "x",
        "[-1e308, 0, 0]",
    ]
)
items = st.tuples(st.sampled_from(KEYS), values).map("=".join)


def _feed_and_step(node: GuidanceNode) -> None:
    node.start(0.0)
    for k in range(40):
        t = k / 800
        node.on_wrench(t, (0.0, 0.0, -5.0))
        node.on_odometry(t, (0.0, 0.0, 1.51), (0.0, 0.0, 0.0))
        node.on_handle_pose(t, (0.0, 0.0, 0.0))
        node.on_handle_velocity(t, (0.0, 0.0, 0.0))
        sp = node.step(t)
        assert np.isfinite(sp.u_a).all() and np.isfinite(sp.gamma).all()
        assert sp.valid and np.isfinite(sp.a).all()
    node.diagnostics.to_dict()


@given(node_set=st.lists(items, min_size=1, max_size=3))
@example(node_set=["estimator.window=100000", "estimator.order=2"])
@example(node_set=["rate_hz=5e-324"])
@example(node_set=["rate_hz=1e308"])
def test_node_config_is_refused_or_runs(node_set):
    try:
        config = NodeConfig().with_updates(dict(parse_override(s) for s in node_set))
    except ValidationError as exc:
        assert exc.errors()
        event("refused")
        return
    except ValueError as exc:
        assert str(exc)
        event("refused")
        return
    event("valid config: node built and stepped")
    _feed_and_step(GuidanceNode(GAMMA_H, config))


@pytest.mark.parametrize(
    ("item", "needle"),
    [
        ("estimator.window=100000", "less than or equal to 1001"),
        ("rate_hz=5e-324", "period 1/rate_hz is not finite"),
        ("rate_hz=1e308", "less than or equal to 1000000000"),
        ("handle_rate_hz=5e-324", "estimator settings for 'savgol'"),
    ],
)
def test_regression_configs_that_broke_the_node(item, needle):
    """Found by fuzzing: a 10⁵ window asked numpy for 75 GiB (MemoryError), rate_hz = 5e-324
    gave an infinite period, 1e308 a period no step time resolves, handle_rate_hz = 5e-324
    an estimator error only when the node was built."""
    with pytest.raises(ValidationError, match=needle):
        NodeConfig().with_updates(dict([parse_override(item)]))
