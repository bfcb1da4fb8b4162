"""The render grid end to end on a real LocalCluster: stored results, report, resume."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from bdpt.experiments.cli import main
from bdpt.experiments.grid import SETTINGS, Setting
from bdpt.experiments.pipeline import reproduce
from bdpt.experiments.plan import make_plan
from bdpt.experiments.store import ResultStore
from bdpt.experiments.tasks import code_version

HERE = Path(__file__).parent

# A few pixels, two samplers, two n, two seeds, both scenes; masters of 64 samples in 4
# replications (far below the real >= 1024: these tests check the machinery, not errors).
TINY = dict(width=6, height=4, n_max=8, seeds=2, master_spp=64, master_replications=4)
ARGS = ["--scenes", "office", "--samplers", "mc", "--size", "6x4", "--n-max", "2",
        "--seeds", "1", "--no-progress"]


def _setting():
    from bdpt.experiments.grid import SamplerVariant

    variants = (SamplerVariant.of("mc"), SamplerVariant.of("rqmc-padded", m=4))
    return Setting("tiny", variants=variants, figure_spp=4, **TINY)


def _results(out):
    store = ResultStore(out / "store")
    return {k: store.load(k)["result"] for k in store.keys("render")}


def test_tiny_grid_kill_resume_identical(tmp_path, client):
    setting = _setting()
    plan = make_plan(setting, code_version())
    assert len(plan.grid) == 2 * (4 * 2 + 3 * 2)  # scenes x (mc: 4 n, m=4: 3 n) x 2 seeds
    grid = plan.grid

    # An uninterrupted run, after the constructions report (as make demo writes it).
    (tmp_path / "full" / "lowdisc").mkdir(parents=True)
    (tmp_path / "full" / "lowdisc" / "report.md").write_text("# constructions\n")
    full = reproduce(setting, tmp_path / "full", client=client, progress=False, log=None)
    assert full.report.exists() and (tmp_path / "full" / "results.csv").exists()
    text = full.report.read_text()
    assert "[constructions report](lowdisc/report.md)" in text
    for term in ("*samples per pixel and technique* (n)", "*master*", "*replication*"):
        assert term in text, term
    assert "Samples needed" in text and "glass_sphere" in text and "office" in text
    assert set(full.grid.computed) == {t.key for t in plan.tasks}
    # The report's table of results holds exactly the stored records of the grid.
    with open(tmp_path / "full" / "results.csv") as f:
        rows = list(csv.DictReader(f))
    store = ResultStore(tmp_path / "full" / "store")
    assert sorted(r["key"] for r in rows) == sorted(t.key for t in grid)
    assert all(float(r["mse"]) == store.load(r["key"])["result"]["mse"] for r in rows)

    # The same run killed (with its cluster) once some images are stored, then resumed.
    out = tmp_path / "killed"
    script = (f"import sys; sys.path.insert(0, {str(HERE)!r}); "
              "from bdpt.experiments.pipeline import reproduce; "
              "from test_reproduce import _setting; "
              f"reproduce(_setting(), {str(out)!r}, progress=False, log=None)")
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300  # guards a hung child; not a speed check
        while time.monotonic() < deadline and proc.poll() is None:
            if len(list((out / "store" / "render").glob("*.json"))) >= 4:
                break
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    before = set(ResultStore(out / "store").keys("render"))
    assert 4 <= len(before) < len(grid), "the kill must land midway"

    resumed = reproduce(setting, out, client=client, progress=False, log=None)
    assert set(resumed.grid.skipped) == before
    assert set(resumed.grid.computed) == {t.key for t in plan.tasks} - before
    assert _results(out) == _results(tmp_path / "full")  # bit for bit
    # no constructions report beside this one: no link to a missing page
    assert "constructions report" not in resumed.report.read_text()
    assert resumed.masters.keys() == full.masters.keys()
    for key, m in resumed.masters.items():
        np.testing.assert_array_equal(m.mean, full.masters[key].mean)
        np.testing.assert_array_equal(m.var, full.masters[key].var)


def test_unknown_names_list_the_valid_ones(capsys):
    assert main(["--samplers", "mc,halton7", "--out", "unused"]) == 2
    err = capsys.readouterr().err
    assert "'halton7'" in err and "mc, lhs, qmc" in err
    assert main(["--scenes", "kitchen", "--out", "unused"]) == 2
    err = capsys.readouterr().err
    assert "'kitchen'" in err and "glass_sphere, office" in err


def test_unreachable_scheduler_from_the_command_line(capsys, tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    code = main([*ARGS, "--out", str(tmp_path), "--scheduler", f"tcp://127.0.0.1:{port}",
                 "--timeout", "1"])
    assert code == 2
    assert "could not reach the Dask scheduler" in capsys.readouterr().err


def test_settings_are_consistent():
    from bdpt.experiments.master import figure_setting

    for s in SETTINGS.values():
        assert s.master_spp >= 1024 and s.master_spp % s.master_replications == 0
        assert s.master_replications >= 2
        f = figure_setting(s)
        assert f.master_spp % f.master_replications == 0 and f.master_replications >= 2


@pytest.mark.parametrize("bad", [["--workers", "0"], ["--size", "6by4"], ["--quick", "--full"]])
def test_bad_arguments_exit_with_usage(bad):
    with pytest.raises(SystemExit) as e:
        main(bad)
    assert e.value.code == 2


def test_sigterm_keeps_the_finished_images_and_says_the_run_resumes(tmp_path):
    """A real SIGTERM to the command line once an image is stored: status 143, one message
    saying the same command resumes from the stored images, which stay (that a rerun skips
    them is the kill test's above)."""
    out = tmp_path / "run"
    # the command line's main, run on the tiny grid (its own local cluster, one worker)
    script = (f"import sys; sys.path.insert(0, {str(HERE)!r}); "
              "import bdpt.experiments.cli as cli; from test_reproduce import _setting; "
              "cli.setting_of = lambda args: _setting(); "
              f"sys.exit(cli.main(['--out', {str(out)!r}, '--workers', '1', '--no-progress']))")
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300  # guards a hung child; not a speed check
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "store").exists() and ResultStore(out / "store").keys("render"):
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        err = proc.communicate(timeout=120)[1]
    finally:
        proc.kill()
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "resumes from them" in err, err
    stored = ResultStore(out / "store").keys("render")
    assert 1 <= len(stored) < len(make_plan(_setting(), code_version()).grid)
    assert all(ResultStore(out / "store").load(k)["result"]["mse"] >= 0 for k in stored)
