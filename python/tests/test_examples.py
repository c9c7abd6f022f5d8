"""The examples run (small) and do what they say."""
import importlib.util
import pathlib
import subprocess
import sys

import numpy as np
import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def test_paper_example_draws_fig8(tmp_path):
    o = subprocess.run([sys.executable, str(EXAMPLES / "paper.py"), str(tmp_path)],
                       capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    assert "Fig. 8" in o.stdout and "jumps by" in o.stdout
    if importlib.util.find_spec("matplotlib") is not None:
        png = tmp_path / "fig08.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_dask_sweep_on_a_local_cluster():
    pytest.importorskip("dask.distributed")
    spec = importlib.util.spec_from_file_location("dask_sweep", EXAMPLES / "dask_sweep.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    # 3 x 3 x 3 = 27 combinations in 4 shards on 2 worker processes, checked against the whole.
    table = mod.main(["--steps", "3", "--shards", "4", "--workers", "2", "--check"])
    assert len(table["combination"]) == 27
    # The design model is pinned to the paper's Table: the full correction meets model error
    # wherever the plant differs from it (unpinned, it would be redesigned for every plant and
    # leave no residual vibration at all).
    full = table["feedforward.correction"] == "full"
    assert np.nanmax(table["residual_vibration_deg"][full]) > 0.5


def test_the_paper_notebook_runs():
    """examples/paper.ipynb executed top to bottom (nbclient), every cell without error."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    nb = nbformat.read(EXAMPLES / "paper.ipynb", as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(EXAMPLES)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "command_to_tip vs the simulation" in text
    pngs = [o for o in outputs if o.output_type == "display_data" and "image/png" in o.data]
    assert len(pngs) >= 4, "the notebook draws Figs. 4, 8, the Bode plot and the heatmap"


def test_examples_pass_mypy_strict(tmp_path):
    """The stubs (py.typed, _flexarm.pyi) type the examples under `mypy --strict`. matplotlib,
    dask and pandas are not followed (their own types are not what is tested, and they take
    most of mypy's time)."""
    pytest.importorskip("mypy")
    config = tmp_path / "mypy.ini"
    config.write_text(
        "[mypy]\nstrict = True\nignore_missing_imports = True\n"
        "[mypy-matplotlib.*,dask.*,distributed.*,pandas.*]\nfollow_imports = skip\n"
    )
    o = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(config),
                        "--no-incremental", "--cache-dir", str(tmp_path / "cache"),
                        str(EXAMPLES / "paper.py"), str(EXAMPLES / "dask_sweep.py")],
                       capture_output=True, text=True)
    assert o.returncode == 0, o.stdout + o.stderr
    assert "Success" in o.stdout
