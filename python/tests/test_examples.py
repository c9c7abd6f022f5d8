"""The examples run (small) and do what they say."""
import importlib.util
import pathlib
import subprocess
import sys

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
