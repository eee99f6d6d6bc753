"""The reproduction notebook executes end to end at its quick size."""

import os

import nbformat
import pytest

from racooper_sumo.scenario import BUNDLED_NET

NOTEBOOK = BUNDLED_NET.parents[2] / "notebooks" / "reproduce_paper.ipynb"


@pytest.mark.slow
def test_reproduce_paper_notebook_runs_quick(tmp_path, monkeypatch):
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("RACOOPER_NOTEBOOK_QUICK", "1")
    monkeypatch.setenv("RACOOPER_NOTEBOOK_OUT", str(tmp_path))
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3").execute(cwd=str(tmp_path))
    for name in ("ap.csv", "bandwidth.png", "period.png", "case_study_bev.png"):
        assert (tmp_path / name).is_file(), name
    assert os.path.getsize(tmp_path / "bandwidth.png") > 1000
