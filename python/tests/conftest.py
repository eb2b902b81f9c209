"""Shared fixtures: the padface binary (PADFACE_BIN) and the shared data root.

Data tests skip when the data is missing, and fail instead when
PADFACE_REQUIRE_DATA=1 (as .ci/run sets), like the C++ tests.
"""

import os
import shutil

import pytest


def data_root():
    return os.environ.get("PADFACE_DATA") or os.environ.get("PADFACE_DATA_ROOT", "")


def data_path(*parts):
    path = os.path.join(data_root(), *parts)
    if not os.path.exists(path):
        message = f"{path} is missing (set PADFACE_DATA to the shared data root)"
        if os.environ.get("PADFACE_REQUIRE_DATA") == "1":
            pytest.fail(message)
        pytest.skip(message)
    return path


@pytest.fixture(scope="session")
def padface_bin():
    path = os.environ.get("PADFACE_BIN") or shutil.which("padface")
    if not path or not os.path.exists(path):
        pytest.fail("PADFACE_BIN is not set to the padface binary")
    return path


@pytest.fixture(scope="session")
def crema_clips():
    folder = data_path("videos", "crema-d")
    clips = sorted(os.path.join(folder, f) for f in os.listdir(folder) if f.endswith(".flv"))
    assert len(clips) == 6, clips
    return clips
