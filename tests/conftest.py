"""Shared fixtures: the paper's robots and samples, computed once per session."""

from __future__ import annotations

import os
import signal

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session", autouse=True)
def _ctrl_c_as_in_a_terminal():
    """A shell that starts the suite in the background (``pytest &``, a non-interactive script) hands it SIGINT
    ignored, and Python then installs no KeyboardInterrupt; every process a test starts inherits the ignored
    signal. The tests of Ctrl-C (tests/test_output_safety.py, the sweeps') need what a terminal gives: Python's
    own handler here, the default action in the children (both measured: six of them failed under ``&``)."""
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield


@pytest.fixture(scope="session", autouse=True)
def _lagrange_cache_folder(tmp_path_factory):
    """The lagrange reference's generated code goes to a folder of this test session (hermetic, cold),
    not to the user's ~/.cache/dynval, signed with a key of this session (XDG_CONFIG_HOME), not the
    user's; set DYNVAL_CACHE yourself to reuse a warm one (then with your own key)."""
    if "DYNVAL_CACHE" not in os.environ:
        os.environ["DYNVAL_CACHE"] = str(tmp_path_factory.mktemp("dynval-cache"))
        os.environ["XDG_CONFIG_HOME"] = str(tmp_path_factory.mktemp("config"))


@pytest.fixture(scope="session", params=["literal", "uniform"])
def paper_robot(request):
    from dynval.robots import load_robot

    return load_robot("paper-2r", model=request.param)


@pytest.fixture(scope="session", params=["literal", "uniform"])
def sixr2t_robot(request):
    """The paper's closed-loop 6R2T arm (URDF spanning tree + closure file), both models."""
    from dynval.robots import load_robot

    return load_robot("paper-6r2t", model=request.param)


@pytest.fixture(scope="session")
def paper_samples():
    from dynval.paper.path import paper_path

    return {s: paper_path(sampling=s) for s in ("paper-fd", "exact")}
