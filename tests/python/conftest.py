"""Shared fixtures of the Python tests (run by ctest: tests/CMakeLists.txt). The tools'
folder comes from AOS_BIN_DIR and the source tree from AOS_SOURCE_DIR."""
import os
import subprocess

import pytest

SOURCE = os.environ.get("AOS_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.environ.get("AOS_BIN_DIR", os.path.join(SOURCE, "build", "bin"))


def tool(name, *args, check=True):
    """Runs an AOS tool; returns the CompletedProcess (text)."""
    result = subprocess.run([os.path.join(BIN, name), *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"{name} {' '.join(map(str, args))}: exit {result.returncode}: {result.stderr}")
    return result


@pytest.fixture(scope="session")
def tiny_benchmark(tmp_path_factory):
    """A 4-samples-per-split benchmark folder made by aos_make_benchmark."""
    folder = tmp_path_factory.mktemp("bench") / "b"
    config = folder.parent / "bench.yaml"
    config.write_text("splits:\n  train: {rooms: [1, 2], samples: 4, fixed_start: false, max_oracle_length: 60}\n"
                      "  val: {rooms: [21, 25], samples: 4}\n  test: {rooms: [26, 30], samples: 4}\n")
    tool("aos_make_benchmark", "--config", config, "--out", folder, "--threads", "2")
    return folder


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE
