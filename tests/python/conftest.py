"""Fixtures of the Python module's tests (docs/python.md): the CLI's outputs of one small run, computed
once per session into a scratch folder given by the suite (MILLVIZ_PY_SCRATCH), with a private cache."""
import os
import pathlib
import shutil
import subprocess

import pytest

HERE = pathlib.Path(__file__).resolve().parent


@pytest.fixture(scope="session")
def scratch():
    d = pathlib.Path(os.environ.get("MILLVIZ_PY_SCRATCH", "/tmp/millviz_py_scratch"))
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    os.environ["MILLVIZ_CACHE_DIR"] = str(d / "cache")  # the module's and the CLI's runs: a private cache
    return d


@pytest.fixture(scope="session")
def cli():
    return os.environ.get("MILLVIZ_BIN", "millviz")


@pytest.fixture(scope="session")
def cli_run(scratch, cli):
    """`millviz run small.toml` by the CLI: its run folder."""
    out = scratch / "cli_small"
    subprocess.run([cli, "run", str(HERE / "small.toml"), "--out", str(out), "--no-progress"], check=True,
                   env=dict(os.environ), stdout=subprocess.DEVNULL)
    return out
