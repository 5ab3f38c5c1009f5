"""Shared fixtures: the repository, the scenarios and the C++ apps of the build
(FLEXINV_BUILD_DIR, default build/release), run once per session."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


def build_dir() -> Path:
    return Path(os.environ.get("FLEXINV_BUILD_DIR", ROOT / "build" / "release"))


@pytest.fixture(scope="session")
def scenarios() -> Path:
    return SCENARIOS


@pytest.fixture(scope="session")
def app_summary(tmp_path_factory):
    """app_summary(app, scenario) -> the summary.json the C++ app writes for it."""
    cache = {}

    def run(app: str, scenario: str) -> dict:
        key = (app, scenario)
        if key not in cache:
            exe = build_dir() / "apps" / app
            if not exe.exists():
                pytest.skip(f"{exe} not built (build the apps, or set FLEXINV_BUILD_DIR)")
            out = tmp_path_factory.mktemp(app)
            subprocess.run([str(exe), str(SCENARIOS / scenario), "--out", str(out)], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            cache[key] = json.loads((out / "summary.json").read_text())
        return cache[key]

    return run


def rel(a: float, b: float) -> float:
    """|a − b| / max(|a|, |b|), 0 when both are 0."""
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0 else abs(a - b) / scale
