"""The runnable examples in the docstrings of the public API."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "skyroute",
    "skyroute._core",
    "skyroute.api",
    "skyroute.cli",
    "skyroute.errors",
    "skyroute.grid",
    "skyroute.plan",
    "skyroute.plot",
    "skyroute.scenario",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
