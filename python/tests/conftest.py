"""Paths of the pytest suite. ctest passes them in the environment (run_pytest.cmake); run by
hand, they default to the release build: PYTHONPATH=build/release/python
build/venv/bin/python -m pytest python/tests"""

import os
import pathlib
import sys
import threading
import time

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
BAG_DIR = _path("NAVMAP_BAG_DIR", BUILD / "test" / "bags")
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


def ticks_while(work):
    """Runs work() in another thread and counts how often this thread ran meanwhile. The
    switch interval is made long, so the GIL changes hands only when a thread releases it:
    this thread after each tick, the worker only inside a call that releases it."""
    ticks = 0
    interval = sys.getswitchinterval()
    sys.setswitchinterval(5.0)
    try:
        worker = threading.Thread(target=work)
        worker.start()
        while worker.is_alive():
            ticks += 1
            time.sleep(0)  # hands the GIL back to the worker
        worker.join()
    finally:
        sys.setswitchinterval(interval)
    return ticks
