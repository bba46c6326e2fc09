"""Paths of the pytest suite. ctest passes them in the environment (run_pytest.cmake); run by
hand, they default to the release build: PYTHONPATH=build/release/python
build/venv/bin/python -m pytest python/tests"""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = ROOT / "build" / "release"


def _path(variable, default):
    return pathlib.Path(os.environ.get(variable) or default)


DATA_DIR = _path("NAVMAP_DATA_DIR", ROOT / "data")
README = _path("NAVMAP_README", ROOT / "README.md")
SEGMENT_TOOL = _path("NAVMAP_SEGMENT_TOOL", BUILD / "apps" / "navmap_segment")
REPLAY_TOOL = _path("NAVMAP_REPLAY_TOOL", BUILD / "apps" / "navmap_replay")
SEGMENT_DUMP = _path("NAVMAP_SEGMENT_DUMP", BUILD / "python" / "tests" / "navmap_python_segment_dump")
SENA_LOG = DATA_DIR / "sena_telecom_one_loop.rawlog"
SENA_SCANS = 225


@pytest.fixture(scope="session")
def sena_log():
    assert SENA_LOG.is_file(), f"the shipped log is missing: {SENA_LOG}"
    return str(SENA_LOG)


@pytest.fixture(scope="session")
def sena_scans(sena_log):
    import navmap

    scans = list(navmap.open_log(sena_log))
    assert len(scans) == SENA_SCANS
    return scans
