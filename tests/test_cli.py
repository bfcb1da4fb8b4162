"""The lowdisc command line: outputs equal the Python API's, mistakes are one clean line
with exit status 2, every option is explained by --help."""

from __future__ import annotations

import json
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import lowdisc
import lowdisc.discrepancy as disc
from lowdisc import cli
from lowdisc.cli import main


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _points(tmp_path, capsys, *argv, name="x.npy"):
    path = tmp_path / name
    code, _, err = _run(capsys, "points", *argv, "--out", path)
    assert code == 0, err
    return np.load(path) if name.endswith(".npy") else np.loadtxt(path, delimiter=",",
                                                                   ndmin=2)


EXPECTED = [
    (["halton", "-n", 100, "-d", 5], lambda: lowdisc.halton(100, 5)),
    (["halton", "-n", 50, "-d", 3, "--start", 1000, "--scramble", "faure"],
     lambda: lowdisc.halton(50, 3, start=1000, scramble="faure")),
    (["halton", "-n", 64, "-d", 4, "--scramble", "owen", "--seed", 5],
     lambda: lowdisc.halton(64, 4, scramble="owen", seed=5)),
    (["hammersley", "-n", 64, "-d", 3, "--scramble", "random", "--seed", 2],
     lambda: lowdisc.hammersley(64, 3, scramble="random", seed=2)),
    (["hammersley", "-n", 16, "-d", 2, "--scramble", "none"], lambda: lowdisc.hammersley(16)),
    (["sobol", "-n", 64, "-d", 5], lambda: lowdisc.sobol(64, 5)),
    (["sobol", "-n", 40, "-d", 3, "--start", 24, "--scramble", "lms", "--seed", 4],
     lambda: lowdisc.sobol(40, 3, start=24, scramble="lms", seed=4)),
    (["sobol", "-n", 32, "-d", 2, "--scramble", "owen", "--seed", 6],
     lambda: lowdisc.sobol(32, 2, scramble="owen", seed=6)),
    (["fibonacci", "-n", 233, "-d", 2], lambda: lowdisc.fibonacci_lattice(13)),
    (["lattice", "-n", 127, "-d", 4],
     lambda: lowdisc.rank1_lattice(127, lowdisc.good_lattice_vector(127, 4))),
    (["korobov", "-n", 101, "-d", 3, "--a", 12],
     lambda: lowdisc.rank1_lattice(101, lowdisc.korobov_vector(101, 3, 12))),
    (["random", "-n", 30, "-d", 2, "--seed", 9], lambda: lowdisc.random_points(30, 2, seed=9)),
    (["lhs", "-n", 30, "-d", 3, "--seed", 9], lambda: lowdisc.latin_hypercube(30, 3, seed=9)),
]


@pytest.mark.parametrize("argv, expected", EXPECTED, ids=[a[0][0] + str(i) for i, a in
                                                          enumerate(EXPECTED)])
@pytest.mark.parametrize("suffix", [".npy", ".csv"])
def test_points_equal_the_python_api(tmp_path, capsys, argv, expected, suffix):
    x = _points(tmp_path, capsys, *argv, name="x" + suffix)
    # CSV holds 17 significant digits, so the values read back exactly.
    np.testing.assert_array_equal(x, expected())


def test_points_to_standard_output(capsys):
    code, out, err = _run(capsys, "points", "hammersley", "-n", 4, "-d", 2, "--out", "-")
    assert code == 0 and err == ""
    assert out.splitlines() == ["0,0", "0.25,0.5", "0.5,0.25", "0.75,0.75"]


def _child(seed):
    return np.random.SeedSequence(seed).spawn(1)[0]


@pytest.mark.parametrize("kind", ["cranley-patterson", "digital-shift", "owen"])
def test_randomize_uses_an_independent_child_seed(tmp_path, capsys, kind):
    x = _points(tmp_path, capsys, "lattice", "-n", 61, "-d", 3, "--randomize", kind,
                "--seed", 4)
    base = lowdisc.rank1_lattice(61, lowdisc.good_lattice_vector(61, 3))
    if kind == "owen":
        want = lowdisc.owen_scramble(base, seed=_child(4))
    else:
        shift = lowdisc.random_points(1, 3, seed=_child(4))[0]
        f = lowdisc.cranley_patterson if kind == "cranley-patterson" else lowdisc.digital_shift
        want = f(base, shift)
    np.testing.assert_array_equal(x, want)


@pytest.mark.parametrize("suffix", [".npy", ".csv"])
@pytest.mark.parametrize("extra", [[], ["--scramble", "owen"], ["--randomize",
                                                                "cranley-patterson"]])
def test_halton_streams_in_chunks_with_the_same_values(tmp_path, capsys, monkeypatch, suffix,
                                                       extra):
    monkeypatch.setattr(cli, "_CHUNK_VALUES", 20)  # 6 rows of 3 per chunk: 17 chunks
    x = _points(tmp_path, capsys, "halton", "-n", 100, "-d", 3, "--start", 7, "--seed", 3,
                *extra, name="x" + suffix)
    scramble = "owen" if "owen" in extra else None
    want = lowdisc.halton(100, 3, start=7, scramble=scramble, seed=3)
    if "--randomize" in extra:
        want = lowdisc.cranley_patterson(want, lowdisc.random_points(1, 3, seed=_child(3))[0])
    np.testing.assert_array_equal(x, want)


def test_a_drawn_seed_is_reported_and_reproduces(tmp_path, capsys):
    code, _, err = _run(capsys, "points", "random", "-n", 5, "-d", 2, "--out",
                        tmp_path / "a.npy")
    assert code == 0
    seed = int(re.search(r"--seed (\d+) to reproduce", err).group(1))
    b = _points(tmp_path, capsys, "random", "-n", 5, "-d", 2, "--seed", seed, name="b.npy")
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), b)
    # A deterministic construction draws no seed and says nothing.
    code, _, err = _run(capsys, "points", "halton", "-n", 5, "-d", 2, "--out",
                        tmp_path / "c.npy")
    assert code == 0 and err == ""


def test_empty_point_sets(tmp_path, capsys):
    assert _points(tmp_path, capsys, "halton", "-n", 0, "-d", 3).shape == (0, 3)


USAGE_ERRORS = [
    (["points", "niederreiter", "-n", 4, "-d", 2, "--out", "x.npy"],
     "invalid choice: 'niederreiter'"),
    (["points", "sobol", "-n", 4, "-d", 21202, "--out", "x.npy"], "at most 21201"),
    (["points", "sobol", "-n", 4, "-d", 2, "--scramble", "faure", "--out", "x.npy"],
     "--scramble faure is not a scramble of sobol; it takes one of none, shift, lms, owen"),
    (["points", "halton", "-n", 4, "-d", 2, "--scramble", "lms", "--out", "x.npy"],
     "--scramble lms is not a scramble of halton"),
    (["points", "halton", "-n", "many", "-d", 2, "--out", "x.npy"], "invalid int value"),
    (["points", "halton", "-n", 4, "-d", 2], "required: --out"),
    (["points", "halton", "-n", -1, "-d", 2, "--out", "x.npy"], "-n must be non-negative"),
    (["points", "halton", "-n", 4, "-d", 0, "--out", "x.npy"], "-d must be at least 1"),
    (["points", "halton", "-n", 4, "-d", 20000, "--out", "x.npy"], "at most 10000"),
    (["points", "halton", "-n", 4, "-d", 2, "--out", "x.txt"], "must end in .npy or .csv"),
    (["points", "halton", "-n", 4, "-d", 2, "--out", "bad.csv/x.npy"],
     "'bad.csv' is a file, not a folder"),
    (["points", "halton", "-n", 4, "-d", 2, "--out", "/proc/x.npy"],
     "no file can be created in '/proc'"),
    (["points", "halton", "-n", 4, "-d", 2, "--scramble", "sobol", "--out", "x.npy"],
     "invalid choice"),
    (["points", "lattice", "-n", 8, "-d", 2, "--scramble", "owen", "--out", "x.npy"],
     "--scramble applies to halton, hammersley and sobol"),
    (["points", "random", "-n", 8, "-d", 2, "--start", 3, "--out", "x.npy"],
     "--start applies to halton and sobol only"),
    (["points", "korobov", "-n", 8, "-d", 2, "--out", "x.npy"], "korobov needs --a"),
    (["points", "korobov", "-n", 8, "-d", 2, "--a", 4, "--out", "x.npy"], "coprime"),
    (["points", "halton", "-n", 8, "-d", 2, "--a", 4, "--out", "x.npy"], "--a applies"),
    (["points", "fibonacci", "-n", 100, "-d", 2, "--out", "x.npy"], r"nearest are \[89, 144\]"),
    (["points", "fibonacci", "-n", 89, "-d", 3, "--out", "x.npy"], "use -d 2"),
    (["points", "lattice", "-n", 1, "-d", 2, "--out", "x.npy"], "N >= 2"),
    (["points", "lattice", "-n", 100000, "-d", 2, "--out", "x.npy"], "99991, 100003"),
    (["points", "random", "-n", 8, "-d", 2, "--seed", -3, "--out", "x.npy"], "non-negative"),
    (["points", "random", "-n", 2**50, "-d", 1000, "--out", "x.npy"], "GiB"),
    (["points", "halton", "-n", 2**62, "-d", 1, "--out", "x.npy"], "GiB but only"),
    (["points", "halton", "-n", 5, "-d", 2, "--start", 2**63, "--out", "x.npy"], "2\\*\\*63"),
    (["discrepancy", "pts3.npy", "--metric", "torus"], r"^lowdisc discrepancy: error: no "
     r"metric asked for applies to 'pts3.npy': torus .* d = 2"),
    (["discrepancy", "text.npy"], r"'text.npy' is not a .npy file"),
    (["discrepancy", "missing.npy", "--metric", "l2_star"], "no such file"),
    (["discrepancy", "x.txt", "--metric", "l2_star"], "must end in .npy or .csv"),
    (["discrepancy", "pts.npy", "--metric", "nope"], "'nope' is not a valid metric"),
    (["discrepancy", "bad.csv", "--metric", "l2_star"], "not a CSV file of numbers"),
    (["discrepancy", "empty.csv", "--metric", "l2_star"], "holds no points"),
    (["discrepancy", "outside.csv", "--metric", "l2_star"], r"must lie in \[0, 1\]"),
    (["discrepancy", "object.npy", "--metric", "l2_star"], "holds Python objects, not numbers"),
    (["discrepancy", "flat.npy", "--metric", "l2_star"], "shape"),
    (["discrepancy", "pts.npy", "--metric", "star_lower_bound", "--seed", -1],
     "--seed must be a non-negative"),
    ([], "required: COMMAND"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
]


@pytest.fixture
def files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    np.save("pts.npy", lowdisc.halton(16, 2))
    Path("bad.csv").write_text("0.1,0.2\nzero,0.3\n")
    Path("empty.csv").write_text("")
    Path("outside.csv").write_text("0.1,0.2\n0.3,1.5\n")
    np.save("object.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    np.save("flat.npy", np.array([0.1, 0.2]))
    np.save("pts3.npy", lowdisc.halton(16, 3))
    Path("text.npy").write_text("0.5,0.5\n")
    return tmp_path


@pytest.mark.parametrize("argv, message", USAGE_ERRORS,
                         ids=[f"{i}-{' '.join(map(str, a[0][:2]))}" for i, a in
                              enumerate(USAGE_ERRORS)])
def test_mistakes_are_one_clean_line_with_status_2(files, capsys, argv, message):
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert re.search(message, err), err
    assert "Traceback" not in err and out == ""
    assert not Path("x.npy").exists()


@pytest.mark.parametrize("name", ["x.npy", "x.csv"])
def test_missing_folders_are_created_with_the_points(tmp_path, capsys, name):
    x = _points(tmp_path, capsys, "halton", "-n", 5, "-d", 2, name=f"a/b/{name}")
    assert x.shape == (5, 2)


def test_missing_folders_are_not_created_for_a_failed_run(tmp_path, capsys):
    code, _, _ = _run(capsys, "points", "korobov", "-n", 8, "-d", 2, "--out",
                      tmp_path / "a" / "x.npy")
    assert code == 2 and not (tmp_path / "a").exists()


def test_interrupt_is_status_130(capsys, monkeypatch):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_points", interrupted)
    code, _, err = _run(capsys, "points", "halton", "-n", 4, "-d", 2, "--out", "-")
    assert code == 130 and err.strip() == "lowdisc points: interrupted"


@pytest.mark.parametrize("signum, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_mid_write_keeps_the_earlier_file(tmp_path, signum, status):
    """A real signal while a large CSV is being written: the earlier file is left byte for
    byte, the half-written temporary file is removed, one line and the signal's status."""
    out = tmp_path / "x.csv"
    out.write_text("earlier\n")
    # 2M rows of 4 values are written in chunks, for seconds: the signal lands mid-write
    proc = subprocess.Popen(
        [str(Path(sys.executable).with_name("lowdisc")), "points", "halton", "-n", "2000000",
         "-d", "4", "--out", str(out)], stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".*.tmp")) and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)
    proc.send_signal(signum)
    try:
        err = proc.communicate(timeout=60)[1]
    finally:
        proc.kill()
    assert proc.returncode == status, err
    assert err.strip() == "lowdisc points: interrupted"
    assert out.read_text() == "earlier\n"
    assert [p.name for p in tmp_path.iterdir()] == ["x.csv"]


@pytest.mark.parametrize("suffix", [".npy", ".csv"])
def test_a_file_size_limit_keeps_the_earlier_file(tmp_path, suffix):
    """Under a file-size limit (ulimit -f, as a full disk) too small for the points: one
    line saying so in words and naming the file, status 2, the earlier file byte for byte
    and no temporary file left."""
    import resource

    out = tmp_path / f"keep{suffix}"
    out.write_bytes(b"earlier")

    def limited():
        resource.setrlimit(resource.RLIMIT_FSIZE, (16384, 16384))

    done = subprocess.run(
        [str(Path(sys.executable).with_name("lowdisc")), "points", "halton", "-n", "10000",
         "-d", "8", "--out", str(out)], capture_output=True, text=True, preexec_fn=limited,
        timeout=120)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == (f"lowdisc points: error: cannot write {str(out)!r}: the "
                                   "file would exceed the size limit for files (ulimit -f)")
    assert out.read_bytes() == b"earlier"
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_discrepancy_prints_every_metric(tmp_path, capsys):
    x = lowdisc.halton(64, 2, scramble="faure")  # two dimensions: every metric applies
    np.save(tmp_path / "x.npy", x)
    names = cli._metric_names()
    assert {"l2_star", "centered_l2"} <= set(names)
    argv = ["discrepancy", tmp_path / "x.npy"] + [a for m in names for a in ("--metric", m)]
    code, out, _ = _run(capsys, *argv)
    assert code == 0
    lines = dict(line.split() for line in out.splitlines())
    assert list(lines) == list(names)
    for name in names:
        f = getattr(disc, name)
        want = f(x, seed=0) if name == "star_lower_bound" else f(x)
        assert float(lines[name]) == want


def test_discrepancy_seed_keys_the_random_searches(tmp_path, capsys):
    x = lowdisc.random_points(30, 4, seed=2)
    np.save(tmp_path / "x.npy", x)
    for seed in (0, 5):
        argv = ["discrepancy", tmp_path / "x.npy", "--metric", "star_lower_bound", "--json"]
        code, out, _ = _run(capsys, *argv, *(["--seed", seed] if seed else []))
        assert code == 0
        assert json.loads(out)["star_lower_bound"] == disc.star_lower_bound(x, seed=seed)


def test_discrepancy_has_a_default_metric(tmp_path, capsys):
    x = lowdisc.halton(32, 3)
    np.save(tmp_path / "x.npy", x)
    code, out, _ = _run(capsys, "discrepancy", tmp_path / "x.npy", "--json")
    assert code == 0 and json.loads(out) == {"l2_star": disc.l2_star(x)}


def test_discrepancy_reports_the_metrics_that_do_not_apply_and_prints_the_rest(tmp_path,
                                                                               capsys):
    x = lowdisc.halton(32, 3)
    np.save(tmp_path / "x.npy", x)
    code, out, err = _run(capsys, "discrepancy", tmp_path / "x.npy", "--metric", "torus",
                          "--metric", "centered_l2", "--metric", "extreme", "--json")
    assert code == 0 and json.loads(out) == {"centered_l2": disc.centered_l2(x)}
    lines = err.strip().splitlines()
    assert [line.split(" does not apply")[0] for line in lines] == [
        "lowdisc discrepancy: torus", "lowdisc discrepancy: extreme"]
    assert all(repr(str(tmp_path / "x.npy")) in line for line in lines)


def test_discrepancy_json_csv_stdin_and_batches(tmp_path, capsys, monkeypatch):
    x = lowdisc.random_points(20, 2, seed=1)
    np.savetxt(tmp_path / "x.csv", x, fmt="%.17g", delimiter=",")
    code, out, _ = _run(capsys, "discrepancy", tmp_path / "x.csv", "--metric", "l2_star",
                        "--json")
    assert code == 0 and json.loads(out) == {"l2_star": disc.l2_star(x)}
    batch = lowdisc.random_shifts(lowdisc.hammersley(16), 3, seed=0)
    np.save(tmp_path / "r.npy", batch)
    code, out, _ = _run(capsys, "discrepancy", tmp_path / "r.npy", "--metric",
                        "wraparound_l2", "--json")
    assert code == 0
    assert json.loads(out)["wraparound_l2"] == disc.wraparound_l2(batch).tolist()
    monkeypatch.setattr(sys, "stdin", open(tmp_path / "x.csv"))
    code, out, _ = _run(capsys, "discrepancy", "-", "--metric", "l2_star")
    assert code == 0 and float(out.split()[1]) == disc.l2_star(x)


def test_help_explains_every_option(capsys):
    parser = cli._parser()
    subparsers = next(a for a in parser._actions if a.dest == "command").choices
    for name, sub in subparsers.items():
        for action in sub._actions:
            assert action.help and len(action.help) > 10, (name, action.dest)
        code, out, _ = _run(capsys, name, "--help")
        assert code == 0
        for action in sub._actions:
            for flag in action.option_strings:
                assert flag in out
    code, out, _ = _run(capsys, "points", "--help")
    for method in cli.METHODS:
        assert re.search(rf"^  {method}\s", out, re.M), method
    code, out, _ = _run(capsys, "--help")
    assert code == 0 and "points" in out and "discrepancy" in out
    code, out, _ = _run(capsys, "--version")
    assert code == 0 and out.strip() == f"lowdisc {lowdisc.__version__}"


def test_console_script(tmp_path):
    exe = shutil.which("lowdisc", path=str(Path(sys.executable).parent))
    assert exe, "the lowdisc console script is not installed next to the interpreter"
    ok = subprocess.run([exe, "points", "fibonacci", "-n", "5", "-d", "2", "--out", "-"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    rows = np.array([[float(v) for v in line.split(",")] for line in ok.stdout.splitlines()])
    np.testing.assert_array_equal(rows, lowdisc.fibonacci_lattice(5))
    bad = subprocess.run([exe, "points", "halton", "-n", "4", "-d", "0", "--out", "-"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.strip() == "lowdisc points: error: -d must be at least 1; got 0"
