"""Notebooks execute top to bottom (outputs are stripped in git): here those that show
the Python API; the paper's tests' notebooks are in test_notebooks_paper.py."""

import pytest
from conftest import NOTEBOOKS, PAPER_TESTS, execute_notebook

API = [p for p in NOTEBOOKS if p.stem not in PAPER_TESTS]


def test_every_paper_test_has_its_notebook():
    assert sorted(p.stem for p in NOTEBOOKS if p.stem in PAPER_TESTS) == list(PAPER_TESTS)


@pytest.mark.parametrize("path", API, ids=[p.name for p in API])
def test_notebook_runs(path):
    execute_notebook(path)
