"""Shared settings: the committed scenes of this checkout, whatever the working directory."""

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
SCENES = REPO / "scenes"
MODELS = REPO / "models"

os.environ.setdefault("SASAVAN_SCENES", str(SCENES))


@pytest.fixture(scope="session")
def scenes_root() -> str:
    return str(SCENES)
