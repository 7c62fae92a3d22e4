"""The Python module against the command line: the same runs, tunings and messages.

Run by ctest (tests/CMakeLists.txt) with PYTHONPATH at the build's python/ folder,
SMCTUNE_SOURCE_DIR at the repository and SMCTUNE_BIN at the smctune executable.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import smctune

SOURCE = os.environ["SMCTUNE_SOURCE_DIR"]
BIN = os.environ["SMCTUNE_BIN"]
ROBOT = os.path.join(SOURCE, "configs", "robot_2dof_intsmc_tracking.ini")
DUFFING = os.path.join(SOURCE, "configs", "duffing.tune.ini")
# A small tuning: one search of 40 global evaluations, every other budget scaled alike.
SMALL = {"tune.searches": 1, "tune.threads": 2}
SHORT = {"scenario.horizon_s": 1.0, "metrics.window_end_s": 1.0}


def cli(*args):
    return subprocess.run([BIN, *args], capture_output=True, text=True)


def test_simulate_equals_the_command_lines_summary_to_the_bit(tmp_path):
    r = smctune.simulate(ROBOT)
    assert r.ok and r.status == "ok"
    done = cli("simulate", ROBOT, "--out", str(tmp_path), "--quiet")
    assert done.returncode == 0, done.stderr
    stored = json.loads((tmp_path / "summary.json").read_text())
    ours = json.loads(r.summary_json())
    # Everything but the wall time (not reproducible): metrics, status, gains, steps.
    for doc in (stored, ours):
        doc.pop("timing")
    assert ours == stored
    # The metrics dict holds the same numbers, with units.
    rmse = r.metrics["rmse"]
    assert rmse["e_q1"]["unit"] == "rad"
    assert rmse["e_q1"]["value"] == pytest.approx(0.211, abs=5e-4)


def test_trajectory_arrays_are_read_only_views_with_named_columns():
    r = smctune.simulate(ROBOT, overrides={"scenario.horizon_s": 2.0, "metrics.window_end_s": 2.0})
    n = 2001  # 0..2 s on the 1 ms grid
    assert r.t.shape == (n,) and r.t.dtype == np.float64
    assert r.t[0] == 0 and r.t[-1] == pytest.approx(2.0)
    shapes = {"states": 6, "reference": 2, "errors": 4, "u": 2, "u_cmd": 2, "sliding": 2}
    for name, columns in shapes.items():
        a = getattr(r, name)
        assert a.shape == (n, columns), name
        assert not a.flags.writeable and not a.flags.owndata, name
        assert len(r.columns[name]) == columns, name
    assert r.columns["t"] == ("t", "s")
    assert r.columns["states"][0] == ("q1", "rad")
    assert r.columns["u"] == [("tau1", "N*m"), ("tau2", "N*m")]
    assert r.columns["errors"][1] == ("de_q1", "rad/s")
    # e = y - y_d: the first error column is q1 minus its reference.
    np.testing.assert_allclose(r.errors[:, 0], r.states[:, 0] - r.reference[:, 0], atol=1e-12)
    # A view keeps its run alive.
    u = r.u
    del r
    assert np.isfinite(u).all()


def test_gains_as_a_dict_and_from_a_gains_json(tmp_path):
    base = smctune.simulate(ROBOT, overrides=SHORT)
    stiffer = smctune.simulate(ROBOT, gains={"K": 100}, overrides=SHORT)
    assert stiffer.metrics["rmse"]["e_q1"]["value"] != base.metrics["rmse"]["e_q1"]["value"]
    # The report's nominal case of a committed tuning's winner, as `simulate --gains` runs it.
    gains = os.path.join(SOURCE, "results", "robot_2dof", "gains.json")
    winner = smctune.simulate(gains=gains)
    done = cli("simulate", "--gains", gains, "--quiet", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    stored = json.loads((tmp_path / "summary.json").read_text())
    assert json.loads(winner.summary_json())["metrics"] == stored["metrics"]
    result = smctune.load_gains(gains)
    assert result.gain_set().name == "tuned_intsmc"
    assert result.gain_set("published_ntsmc").controller == "ntsmc"
    # A GainSet runs with its own controller and gains.
    tuned = smctune.simulate(ROBOT, gains=result.gain_set("tuned_intsmc"), overrides=SHORT)
    assert tuned.ok
    assert json.loads(tuned.summary_json())["gains"] == result.gain_set("tuned_intsmc").gains


def test_a_run_that_fails_is_a_status_or_on_request_an_exception():
    short = {**SHORT, "simulation.max_num_steps": 20}
    r = smctune.simulate(ROBOT, overrides=short)
    assert not r.ok and r.status == "too_much_work"
    assert r.t.shape[0] < 1001  # up to where it stopped
    with pytest.raises(smctune.SimulationError, match="too_much_work"):
        smctune.simulate(ROBOT, overrides=short, raise_on_failure=True)


def test_a_bad_key_raises_the_command_lines_message(tmp_path):
    with pytest.raises(ValueError) as e:
        smctune.load_config(DUFFING, {"global.max_evaluations": 0})
    done = cli("tune", DUFFING, "--set", "global.max_evaluations=0", "--out", str(tmp_path / "x"))
    assert done.returncode == 2
    assert str(e.value) in done.stderr
    assert "global.max_evaluations = 0 violates" in str(e.value)
    assert isinstance(e.value, smctune.ConfigError)
    with pytest.raises(ValueError, match="a value is a str, bool, int, float or a list"):
        smctune.load_config(DUFFING, {"global.max_evaluations": {"a": 1}})
    with pytest.raises(ValueError, match="no_such.key"):
        smctune.simulate(ROBOT, overrides={"no_such.key": 1})


def test_a_small_tune_equals_the_command_lines_gains_json(tmp_path):
    events = []
    config = smctune.load_config(DUFFING, SMALL, budget=40)
    assert config.effective["global.max_evaluations"] == "40"
    result = smctune.tune(config, observer=events.append)
    assert not result.interrupted
    done = cli("tune", DUFFING, "--budget", "40", "--set", "tune.searches=1", "--set",
               "tune.threads=2", "--no-report", "--quiet", "--out", str(tmp_path / "cli"))
    assert done.returncode == 0, done.stderr
    stored = smctune.load_gains(str(tmp_path / "cli" / "gains.json"))
    assert [g.name for g in result.gain_sets] == [g.name for g in stored.gain_sets]
    for ours, theirs in zip(result.gain_sets, stored.gain_sets):
        assert ours.gains == theirs.gains, ours.name
        assert ours.robust_objective == theirs.robust_objective, ours.name
    kinds = {e["event"] for e in events}
    assert kinds == {"stage", "evaluation", "best"}
    # Each new best is the best cost the next evaluation event reports.
    for k, e in enumerate(events):
        if e["event"] == "best":
            assert len(e["gains"]) >= 3
            assert events[k + 1] == {"event": "evaluation", "evaluations": events[k + 1]["evaluations"],
                                     "best_cost": e["best_cost"]}
    # The winner on the report's nominal case, as `simulate --gains` runs the CLI's.
    ours = smctune.simulate(gains=result.gain_set())
    done = cli("simulate", "--gains", str(tmp_path / "cli" / "gains.json"), "--quiet", "--out",
               str(tmp_path / "winner"))
    assert done.returncode == 0, done.stderr
    stored = json.loads((tmp_path / "winner" / "summary.json").read_text())
    assert json.loads(ours.summary_json())["metrics"] == stored["metrics"]
    # Saved, it is the command's gains.json but for where it ran from and the wall times.
    result.save(str(tmp_path / "py"))
    ours, theirs = (json.loads((tmp_path / d / "gains.json").read_text()) for d in ("py", "cli"))
    for doc in (ours, theirs):
        for key in ("timing", "config_source", "effective_config"):
            doc.pop(key)
    assert ours == theirs
    tuned = result.gain_set("tuned_intsmc")
    assert tuned.stages["global"]["evaluations"] > 0 and tuned.stages["local"]["run"]
    assert set(tuned.sensitivity["log_sensitivity"]) == set(tuned.gains)
    assert result.pareto == []  # the Duffing config sweeps no front
    # Saved, the result reports like a command-line tuning.
    report = smctune.report(str(tmp_path / "py"))
    assert os.path.exists(report)
    assert smctune.load_gains(str(tmp_path / "py" / "gains.json")).gain_set().gains == \
        result.gain_set().gains


def test_ctrl_c_stops_a_tune_with_the_best_so_far_and_python_threads_run_beside_it():
    config = smctune.load_config(DUFFING, {"tune.searches": 1, "tune.threads": 1}, budget=3000)
    ticks = [0]
    running = threading.Event()

    def count():  # runs only if tune() released the GIL
        running.set()
        while ticks[0] >= 0:
            ticks[0] += 1
            time.sleep(0.001)

    counter = threading.Thread(target=count, daemon=True)
    counter.start()
    running.wait()
    timer = threading.Timer(1.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    start = time.time()
    result = smctune.tune(config)
    elapsed = time.time() - start
    seen = ticks[0]
    ticks[0] = -1
    counter.join()
    assert result.interrupted
    assert elapsed < 30
    assert seen > 100, "the Python thread did not run while tune() did"
    tuned = [g for g in result.gain_sets if g.tuned]
    assert tuned and all(np.isfinite(g.robust_objective) for g in tuned)


def test_an_observer_that_raises_stops_the_tune_and_its_exception_is_raised():
    config = smctune.load_config(DUFFING, SMALL, budget=40)

    def fail(event):
        if event["event"] == "evaluation" and event["evaluations"] >= 5:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        smctune.tune(config, observer=fail)


def test_resume_report_and_check_plant_run_the_command_lines_code(tmp_path):
    folder = str(tmp_path / "run")
    done = cli("tune", DUFFING, "--budget", "30", "--set", "tune.searches=1", "--no-report",
               "--quiet", "--out", folder)
    assert done.returncode == 0, done.stderr
    first = smctune.load_gains(folder + "/gains.json")
    resumed = smctune.resume(folder)
    assert [g.gains for g in resumed.gain_sets] == [g.gains for g in first.gain_sets]
    with pytest.raises(ValueError, match="journal"):
        smctune.resume(str(tmp_path / "nothing"))
    check = smctune.check_plant(os.path.join(SOURCE, "problems", "duffing.plant.ini"))
    assert check["ok"], check["text"]
    with pytest.raises(ValueError):
        smctune.check_plant(str(tmp_path / "missing.plant.ini"))


def test_plants_and_controllers_are_listed():
    names = {p["name"]: p for p in smctune.plants()}
    assert names["robot_2dof"]["kind"] == "built-in"
    assert names["duffing"]["kind"] == "plant file"
    assert {"intsmc", "ntsmc"} <= {c["name"] for c in smctune.controllers()}
    keys = {k["key"]: k for k in smctune.load_config(DUFFING).keys()}
    assert keys["global.max_evaluations"]["unit"] == "1"


def test_the_example_runs(tmp_path):
    example = os.path.join(SOURCE, "src", "python", "examples", "tune_new_plant.py")
    done = subprocess.run([sys.executable, example, "duffing", "30"], capture_output=True,
                          text=True, cwd=tmp_path, env={**os.environ, "MPLBACKEND": "Agg"})
    assert done.returncode == 0, done.stderr
    assert "tuned_intsmc       J = " in done.stdout
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return
    assert (tmp_path / "tune_new_plant.png").stat().st_size > 10000



def test_the_readmes_example_runs_as_written():
    readme = open(os.path.join(SOURCE, "README.md")).read()
    blocks = readme.split("```python\n")
    assert len(blocks) == 2, "one Python example in the README"
    code = blocks[1].split("```")[0]
    assert len(code.strip().splitlines()) <= 10
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=SOURCE)
    assert done.returncode == 0, done.stderr
    assert "tuned_intsmc" in done.stdout and "'unit': 'm'" in done.stdout
