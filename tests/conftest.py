"""Shared test fixtures: location of the real captures, small twin defaults."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REALDATA = Path(os.environ.get("SLGUI_REALDATA", ROOT.parent / "shared" / "realdata"))


@pytest.fixture(scope="session")
def realdata() -> Path:
    """Folder of the real captures (``../shared/realdata``); tests fail loudly if missing."""
    if not REALDATA.is_dir():
        pytest.fail(f"real data folder missing: {REALDATA} (set SLGUI_REALDATA)")
    return REALDATA
