"""The package itself: version, exceptions, stubs."""

import re
from pathlib import Path

import numpy as np
import pytest

import flexinv
from conftest import ROOT


def test_version_is_the_one_of_version_hpp():
    text = (ROOT / "include" / "flexinv" / "version.hpp").read_text()
    want = re.search(r'#define FLEXINV_VERSION_STRING "([0-9.]+)"', text).group(1)
    assert flexinv.__version__ == want


def test_exception_classes_mirror_error_hpp():
    assert issubclass(flexinv.InvalidArgument, flexinv.Error)
    assert issubclass(flexinv.InvalidArgument, ValueError)
    assert issubclass(flexinv.DimensionError, flexinv.InvalidArgument)
    assert issubclass(flexinv.Infeasible, flexinv.InvalidArgument)  # bounds inconsistent on their face (lo > hi)
    for name in ("NotApplicable", "SolverError", "ScenarioError"):
        cls = getattr(flexinv, name)
        assert issubclass(cls, flexinv.Error) and not issubclass(cls, flexinv.InvalidArgument)
    assert issubclass(flexinv.Error, RuntimeError)


def plant():
    return flexinv.ZpkPlant.with_dc_gain(np.array([9.31, -6.93], complex),
                                         np.array([-1.16 + 2.99j, -1.16 - 2.99j]), 0.1 / 0.083)


def test_invalid_argument_keeps_the_cpp_message():
    e = flexinv.InverseExpansion.from_plant(plant())
    with pytest.raises(flexinv.InvalidArgument) as info:
        flexinv.minimum_time(e, 2, 0.1, flexinv.HubLimits(-1e-3, 0.084, -1.0, 2.0))
    assert str(info.value) == "theta_dot_max must be > 0 (got -1)"


def test_dimension_error():
    with pytest.raises(flexinv.DimensionError, match="B must have 2 rows like A"):
        flexinv.StateSpace(np.eye(2), np.ones((3, 1)), np.ones((1, 2)), np.zeros((1, 1)))


def test_not_applicable_names_the_method_that_applies():
    # a zero on the imaginary axis: the analytic inversion does not apply
    g = flexinv.ZpkPlant(np.array([5j, -5j]), np.array([-1.0, -2.0, -3.0 + 1j, -3.0 - 1j], complex), 1.0)
    with pytest.raises(flexinv.NotApplicable, match="imaginary axis"):
        flexinv.InverseExpansion.from_plant(g)


def test_scenario_error():
    with pytest.raises(flexinv.ScenarioError):
        flexinv.read_compare_scenario(str(ROOT / "no-such-file.json"))


def test_stubs_are_installed_next_to_the_extension():
    pkg = Path(flexinv.__file__).parent
    stub = pkg / "_flexinv.pyi"
    assert stub.exists(), "stubgen output missing"
    text = stub.read_text()
    assert "def minimum_time(" in text and "class PseudoInverter" in text
    assert (pkg / "py.typed").exists()
