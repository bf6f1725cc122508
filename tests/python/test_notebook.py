"""examples/notebooks/kobuki_questions.ipynb runs from top to bottom (as
`jupyter nbconvert --to notebook --execute` runs it, into a temporary folder)
and its heading question's predictions follow the true returns rolled out
from snapshots: the correlation it prints was 0.990 when measured (seed 3),
and a learner or a snapshot that went wrong drops it far below 0.9."""
import json
import os
import pathlib
import re
import shutil
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
NOTEBOOK = REPO / "examples" / "notebooks" / "kobuki_questions.ipynb"


def printed(notebook):
    text = []
    for cell in notebook["cells"]:
        for out in cell.get("outputs", []):
            if out.get("name") == "stdout":
                text.append("".join(out["text"]))
    return "".join(text)


def test_the_kobuki_notebook_runs_and_its_answers_follow_the_returns(tmp_path):
    pytest.importorskip("nbconvert")
    pytest.importorskip("ipykernel")
    jupyter = shutil.which("jupyter-nbconvert") or shutil.which("jupyter")
    if jupyter is None:
        pytest.skip("jupyter-nbconvert is not installed (scripts/install-deps.sh)")
    command = [jupyter] if jupyter.endswith("nbconvert") else [jupyter, "nbconvert"]
    env = dict(os.environ, PYDEVD_DISABLE_FILE_VALIDATION="1", MPLBACKEND="Agg")
    run = subprocess.run(command + ["--to", "notebook", "--execute", str(NOTEBOOK),
                                    "--output-dir", str(tmp_path),
                                    "--ExecutePreprocessor.timeout=120"],
                         env=env, capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr[-3000:]
    out = printed(json.loads((tmp_path / NOTEBOOK.name).read_text()))
    assert "6000 steps learned, 120 test states" in out, out
    r = {name: float(value) for name, value in re.findall(r"(\w+): correlation (-?[\d.]+|nan)", out)}
    assert set(r) == {"heading_ahead", "steps_to_bump"}, out
    assert r["heading_ahead"] > 0.9, out
    assert r["steps_to_bump"] > 0.2, out  # measured 0.49: the harder question
