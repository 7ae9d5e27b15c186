"""The core's polynomial coefficients (``crates/nonholo/src/elementary.rs``) are the fits that
``tools/minimax.py`` derives, to the bit; their accuracy is tested in the core."""

import importlib.util
import re

import pytest
from conftest import ROOT

pytest.importorskip("mpmath")


def test_the_cores_coefficients_are_the_minimax_tools_fits():
    spec = importlib.util.spec_from_file_location("minimax", ROOT / "tools" / "minimax.py")
    assert spec is not None and spec.loader is not None
    minimax = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(minimax)
    source = (ROOT / "crates" / "nonholo" / "src" / "elementary.rs").read_text()
    fits = minimax.coefficients()
    for name, values in fits.items():
        found = re.search(rf"const {name}: \[f64; (\d+)\] = \[(.*?)\];", source, re.S)
        assert found, f"elementary.rs has no {name}"
        core = [float(c) for c in found.group(2).replace("\n", " ").split(",") if c.strip()]
        assert int(found.group(1)) == len(core) == len(values) and core == values, (name, core, values)
