"""The shipped Foxglove layout is the generated one and shows only what the view publishes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

pytest.importorskip("foxglove")

from aeroguide.io.foxglove.layout import layout_json
from aeroguide.io.foxglove.live import TOPICS
from aeroguide.io.foxglove.scene import SIGNAL_SCHEMA

SHIPPED = Path(__file__).resolve().parents[3] / "docs" / "foxglove" / "aeroguide.json"


def test_shipped_layout_is_the_generated_one():
    assert json.loads(SHIPPED.read_text("utf-8")) == json.loads(layout_json()), (
        "regenerate docs/foxglove/aeroguide.json (see aeroguide.io.foxglove.layout)"
    )


def test_layout_refers_only_to_published_topics_and_signals():
    text = SHIPPED.read_text("utf-8")
    paths = set(re.findall(r'"(/aeroguide/[a-z_]+)(?:\.([a-z_]+))?"', text))
    assert {t for t, _ in paths} == set(TOPICS.values())  # scene, signals, diagnostics all shown
    fields = {f for t, f in paths if t == TOPICS["signals"] and f}
    assert fields and fields <= set(SIGNAL_SCHEMA["properties"])
