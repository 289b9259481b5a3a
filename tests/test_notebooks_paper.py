"""The notebooks of the paper's tests execute top to bottom (each asserts its own
comparison with the reference)."""

import pytest
from conftest import NOTEBOOKS, PAPER_TESTS, execute_notebook

PAPER = [p for p in NOTEBOOKS if p.stem in PAPER_TESTS]


@pytest.mark.parametrize("path", PAPER, ids=[p.name for p in PAPER])
def test_notebook_runs(path):
    execute_notebook(path)
