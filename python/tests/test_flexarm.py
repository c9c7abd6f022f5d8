"""The Python package against the `flexarm` CLI it must agree with (issue 14)."""
import csv
import json
import math
import sys
import threading
import time

import numpy as np
import pytest

import flexarm


def read_csv(path):
    """A CSV of numbers as {column: float64 array}, every cell parsed exactly (the CLI writes
    shortest round-trip numbers, which `float` reads back to the same double)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {h: [r[j] for r in body] for j, h in enumerate(header)}


def as_floats(cells):
    return np.array([float(c) if c != "" else math.nan for c in cells])


# --- simulate: bit for bit the CLI's response.csv and metrics.json ---------------------------

@pytest.mark.parametrize(
    "name",
    [
        "fig04-spline-none.toml",
        "fig08-quintic-full.toml",
        "fig11-double-lead.toml",
        "fig13-pd-forward.toml",
        "beam-payload.toml",
        "hw-double-lead-board.toml",
        "hw-pd-forward-12bit.toml",
        "table/table-full.toml",
        "table/table-simple-zv.toml",
    ],
)
def test_simulate_equals_the_cli_bit_for_bit(name, cli, example, tmp_path):
    cli("simulate", example(name), "--out", tmp_path)
    ours = flexarm.simulate(flexarm.Scenario.from_file(example(name)))
    theirs = read_csv(tmp_path / "response.csv")
    csv_columns = [c for c in ours.columns if c != "saturated"]
    assert csv_columns == list(theirs), "the same columns in the same order"
    for c in csv_columns:
        a, b = ours.columns[c], as_floats(theirs[c])
        if c == "fault":  # the fault codes, an integer column
            assert a.dtype == np.int64 and np.array_equal(a, b), c
            continue
        assert a.dtype == np.float64 and a.shape == b.shape, c
        # Exact equality, bit for bit (no tolerance): the same engine, the same conversion.
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), c
    assert ours.metrics == json.loads((tmp_path / "metrics.json").read_text())
    assert ours.sampled == name.startswith("hw-")


def test_simulate_paper_matches_the_library_docs():
    sim = flexarm.simulate(flexarm.paper())
    assert len(sim) == 5001 and sim.t_s[-1] == 5.0
    assert abs(sim.metrics["velocity_lag_deg"] - 8.745) < 1e-3
    assert set(sim.metrics) >= {"overshoot_deg", "residual_vibration_deg", "settling_time_s"}


def test_to_pandas():
    pd = pytest.importorskip("pandas")
    df = flexarm.simulate(flexarm.paper()).to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["command_deg", "corrected_command_deg", "servo_deg", "arm_deg"]
    assert df.index.name == "t_s" and len(df) == 5001


def test_conversions_say_what_to_install(monkeypatch, example):
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        flexarm.simulate(flexarm.paper()).to_pandas()
    with pytest.raises(ImportError, match="pip install control"):
        flexarm.analyze(flexarm.Scenario.from_file(example("fig11-double-lead.toml"))).to_control()


# --- scenarios: errors with key and line; dicts as TOML --------------------------------------

BAD = """name = "bad"
[arm]
stiffness_n_per_m = 33.0
mass_kg = -0.6
"""


def test_errors_carry_key_line_and_the_cli_message(cli, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD)
    with pytest.raises(flexarm.ScenarioError) as info:
        flexarm.Scenario.from_file(path)
    e = info.value
    assert (e.key, e.line, e.column) == ("arm.mass_kg", 4, 11)
    assert e.file == str(path)
    assert "must be positive" in e.reason
    # The message is what the CLI prints on stderr, the rendered diagnostic with its caret.
    o = cli("params", path, check=False)
    assert o.returncode == 1
    assert str(e) == o.stderr.strip()
    assert "^" in str(e)
    assert isinstance(e, flexarm.Error) and isinstance(e, ValueError)


def test_toml_syntax_and_unknown_keys_are_located():
    with pytest.raises(flexarm.ScenarioError) as info:
        flexarm.Scenario.from_toml("[arm]\nmass_kg = 0.6\nmas_kg = 1\n")
    assert info.value.key == "arm.mas_kg" and info.value.line == 3
    assert "mass_kg" in (info.value.help or "")
    with pytest.raises(flexarm.ScenarioError) as info:
        flexarm.Scenario.from_toml("[arm\n")
    assert info.value.line == 1 and info.value.key == ""


def test_from_dict_equals_from_toml(example):
    text = example("fig08-quintic-full.toml").read_text()
    d = {
        "name": "Quintic polynomial, full correction (Fig. 8)",
        "command": {"profile": "quintic", "distance_deg": 45.0, "duration_s": 1.75},
        "feedforward": {"correction": "full"},
        "simulation": {"duration_s": 5, "step_s": np.float64(0.001)},
    }
    a = flexarm.simulate(flexarm.Scenario.from_dict(d))
    b = flexarm.simulate(flexarm.Scenario.from_toml(text))
    for c in a.columns:
        assert np.array_equal(a.columns[c], b.columns[c]), c
    assert a.metrics == b.metrics
    assert flexarm.params(d) == flexarm.params(flexarm.Scenario.from_toml(text))
    # The same parser, so the same checks: the error names the key.
    with pytest.raises(flexarm.ScenarioError) as info:
        flexarm.Scenario.from_dict({"arm": {"mass_kg": -1.0}})
    assert info.value.key == "arm.mass_kg" and info.value.line >= 1
    with pytest.raises(TypeError, match="arm.mass_kg"):
        flexarm.Scenario.from_dict({"arm": {"mass_kg": object()}})


def test_paper_is_the_clis_default(cli):
    assert flexarm.params() == json.loads(cli("params", "--json").stdout)
    assert flexarm.paper().name == "Quadratic spline, no correction (Fig. 4)"


def test_params_equal_the_cli(cli, example):
    for name in ["beam-payload.toml", "fig08-quintic-full-model-error.toml"]:
        s = flexarm.Scenario.from_file(example(name))
        assert flexarm.params(s) == json.loads(cli("params", example(name), "--json").stdout)


# --- analyze: the CLI's JSON; python-control agrees on the margins ---------------------------

@pytest.mark.parametrize(
    "name", ["fig09-uncompensated.toml", "fig11-double-lead.toml", "fig13-pd-forward.toml",
             "hw-double-lead-board.toml"]
)
def test_analyze_equals_the_cli_json(name, cli, example):
    ours = flexarm.analyze(flexarm.Scenario.from_file(example(name)))
    assert dict(ours) == json.loads(cli("analyze", example(name), "--json").stdout)
    assert ("sampled" in ours) == name.startswith("hw-")


def test_analyze_without_feedback_is_the_servo_position_loop():
    # Issue 13: without [feedback] the loop is the servo's position loop G/(s(1 + tau s)):
    # its crossover solves G^2 = w^2 (1 + w^2 tau^2), its phase margin is 90 deg - atan(w tau).
    a = flexarm.analyze(flexarm.paper())
    assert a["loop"] == "servo_position"
    g, tau = 3.4, 0.005
    w = math.sqrt((math.sqrt(1.0 + 4.0 * g * g * tau * tau) - 1.0) / (2.0 * tau * tau))
    assert a["gain_crossovers_rad_s"] == pytest.approx([w], rel=1e-9)
    assert a["phase_margins_deg"] == pytest.approx([90.0 - math.degrees(math.atan(w * tau))], rel=1e-9)
    assert a["command_to_tip"]["dc_gain"] == pytest.approx(1.0)


@pytest.mark.parametrize("name", ["fig09-uncompensated.toml", "fig11-double-lead.toml"])
def test_python_control_margins_agree(name, example):
    control = pytest.importorskip("control")
    a = flexarm.analyze(flexarm.Scenario.from_file(example(name)))
    L = a.to_control()
    assert isinstance(L, control.TransferFunction)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
    # python-control reports the smallest margins; ours lists every crossover.
    rel = 1e-6  # python-control finds crossovers by polynomial roots; ours by a bracketed solve
    if a["phase_margins_deg"]:
        i = int(np.argmin(np.abs(a["phase_margins_deg"])))
        assert pm == pytest.approx(a["phase_margins_deg"][i], rel=rel, abs=1e-9)
        assert wgc == pytest.approx(a["gain_crossovers_rad_s"][i], rel=rel)
    if a["gain_margins"]:
        i = int(np.argmin([abs(math.log(g)) for g in a["gain_margins"]]))
        assert gm == pytest.approx(a["gain_margins"][i], rel=rel)
        assert wpc == pytest.approx(a["phase_crossovers_rad_s"][i], rel=rel)
    assert a.open_loop.num.tolist() == a["open_loop"]["num"]


# --- sweeps: the CLI's rows; shards together are the whole ----------------------------------

VARY = {
    "arm.mass_kg": {"from": 0.4, "to": 1.0, "steps": 4},
    "feedforward.correction": ["none", "simple", "full"],
}


def test_sweep_equals_the_cli(cli, example, tmp_path):
    base = tmp_path / "base.toml"
    base.write_text(example("fig08-quintic-full.toml").read_text())
    (tmp_path / "s.toml").write_text(
        'base = "base.toml"\n[vary]\n"arm.mass_kg" = { from = 0.4, to = 1.0, steps = 4 }\n'
        '"feedforward.correction" = ["none", "simple", "full"]\n'
    )
    cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "out")
    theirs = read_csv(tmp_path / "out" / "sweep.csv")
    ours = flexarm.sweep(flexarm.Scenario.from_file(base), VARY)
    assert list(ours) == list(theirs)
    for c, cells in theirs.items():
        if c == "feedforward.correction":
            assert ours[c].tolist() == cells
        elif c == "stable":
            assert ours[c].tolist() == [x == "true" for x in cells]
        else:
            assert np.array_equal(ours[c], as_floats(cells), equal_nan=True), c


def test_command_table_is_read_beside_the_file_and_refused_without_one(cli, example, tmp_path):
    # A base with `[command] profile = "table"` read from its file: its table is read from
    # the file's directory, for the scenario and for a sweep over it, as the CLI does.
    base = example("table/table-full.toml")
    vary = {"servo.gain_per_s": [3.0, 3.4]}
    (tmp_path / "s.toml").write_text(
        f'base = "{base}"\n[vary]\n"servo.gain_per_s" = [3.0, 3.4]\n'
    )
    cli("sweep", tmp_path / "s.toml", "--out", tmp_path / "out")
    theirs = read_csv(tmp_path / "out" / "sweep.csv")
    ours = flexarm.sweep(flexarm.Scenario.from_file(base), vary)
    assert list(ours) == list(theirs)
    assert np.array_equal(
        ours["settling_time_s"], as_floats(theirs["settling_time_s"]), equal_nan=True
    )
    # The same text without a directory names the key and says why.
    with pytest.raises(flexarm.ScenarioError) as e:
        flexarm.Scenario.from_toml(base.read_text())
    assert e.value.key == "command.file"


def test_sweep_shards_together_are_the_whole_sweep(example):
    base = flexarm.Scenario.from_file(example("fig08-quintic-full.toml"))
    whole = flexarm.sweep(base, VARY)
    assert whole["combination"].tolist() == list(range(12))
    assert flexarm.sweep_len(VARY) == 12
    parts = [flexarm.sweep(base, VARY, shard=(k, 5)) for k in range(5)]
    for k, p in enumerate(parts):
        assert p["combination"].tolist() == list(range(k, 12, 5))
    order = np.argsort(np.concatenate([p["combination"] for p in parts]))
    for c in whole:
        joined = np.concatenate([p[c] for p in parts])[order]
        if joined.dtype.kind == "f":
            assert np.array_equal(joined, whole[c], equal_nan=True), c
        else:
            assert joined.tolist() == whole[c].tolist(), c


def test_sweep_zip_and_bad_arguments(example):
    base = flexarm.Scenario.from_file(example("fig11-double-lead.toml"))
    z = flexarm.sweep(base, {"servo.gain_per_s": [1.0, 3.4], "arm.mass_kg": [0.6, 0.7]}, combine="zip")
    assert z["combination"].tolist() == [0, 1] and z["stable"].dtype == np.bool_
    for shard in [(2, 2), (0, 0)]:
        with pytest.raises(flexarm.Error, match="shard"):
            flexarm.sweep(base, VARY, shard=shard)
    with pytest.raises(flexarm.ScenarioError) as info:
        flexarm.sweep(base, {"arm.mass_kg": [0.6, -1.0]})
    assert info.value.key == "vary.arm.mass_kg"
    with pytest.raises(flexarm.ScenarioError, match="combine"):
        flexarm.sweep(base, VARY, combine="product")


def test_sweep_releases_the_gil(example):
    """While a sweep runs in one thread, another Python thread keeps running."""
    base = flexarm.Scenario.from_file(example("fig08-quintic-full.toml"))
    vary = {"arm.mass_kg": {"from": 0.3, "to": 1.2, "steps": 3000}}  # ~0.3 s on 2 cores
    done = threading.Event()
    ticks = 0

    def run():
        flexarm.sweep(base, vary)
        done.set()

    t = threading.Thread(target=run)
    start = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    # With the GIL held for the whole sweep the loop would tick about once.
    assert elapsed > 0.05 and ticks > 10, (elapsed, ticks)


# --- identify and shapers --------------------------------------------------------------------

def test_identify_recovers_the_paper_plant():
    sim = flexarm.simulate(flexarm.paper())
    rad = np.deg2rad
    id_ = flexarm.identify(
        t_s=sim.t_s,
        command_rad=rad(sim.corrected_command_deg),
        servo_rad=rad(sim.servo_deg),
        arm_rad=rad(sim.arm_deg),
    )
    assert id_["gain_per_s"]["value"] == pytest.approx(3.4, rel=1e-4)
    assert id_["omega_a_rad_s"]["value"] == pytest.approx(math.sqrt(33.0 / 0.6), rel=1e-4)
    assert id_["channels"]["servo"]["fitted_rad"].shape == sim.t_s.shape
    with pytest.raises(flexarm.Error):
        flexarm.identify(t_s=[0.0, 1.0], command_rad=[0.0, 0.0], servo_rad=[0.0, 0.0])


def test_identify_a_csv_log(example, tmp_path):
    logs = sorted((example("identify")).glob("*.csv"))
    assert logs, "examples/identify has a log"
    # The rig's backlash and friction are model error: the fit is refused (issue 23), and
    # returned marked with allow_poor_fit.
    with pytest.raises(flexarm.Error, match="model error"):
        flexarm.identify(logs[0])
    r = flexarm.identify(logs[0], allow_poor_fit=True)
    assert r["gain_per_s"]["value"] > 0 and r["samples"] > 8
    assert r["gain_per_s"]["identified"] is False and r["gain_per_s"]["ci95"] is None
    assert r["not_identified"]


def test_shapers():
    w, z = math.sqrt(33.0 / 0.6), 0.01
    t, a = flexarm.design_shaper("zvd", w, z)
    assert len(t) == 3 and a.sum() == pytest.approx(1.0, abs=1e-15)
    assert flexarm.residual_vibration(t, a, w, z) < 1e-12
    assert flexarm.residual_vibration([0.0], [1.0], w, z) == pytest.approx(1.0)
    with pytest.raises(flexarm.Error, match="damping_ratio"):
        flexarm.design_shaper("zv", w, 1.5)
    with pytest.raises(ValueError, match="unknown shaper"):
        flexarm.design_shaper("zzz", w, z)
