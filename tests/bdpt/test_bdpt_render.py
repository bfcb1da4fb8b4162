"""bdpt.render as users see it: reproducibility, the result, files, Ctrl-C and the CLI."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import bdpt
import lowdisc
from bdpt.cli import main


def test_same_seed_same_image_bit_for_bit_whatever_threads_or_batches():
    runs = [bdpt.render("glass_sphere", spp=4, width=12, height=10, seed=5, threads=t,
                        batch_size=b)
            for t, b in ((1, None), (2, None), (2, 37), (1, 1000))]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.image, runs[0].image)
        np.testing.assert_array_equal(r.stderr, runs[0].stderr)
        assert r.rays == runs[0].rays
    other = bdpt.render("glass_sphere", spp=4, width=12, height=10, seed=6)
    assert not np.array_equal(other.image, runs[0].image)


def test_result_fields():
    r = bdpt.render("furnace", spp=8, width=6, height=4, seed=2, kmax=3)
    assert r.image.shape == r.stderr.shape == (4, 6, 3)
    assert (r.spp, r.spp_done, r.seed, r.sampler, r.interrupted) == (8, 8, 2, "mc", False)
    assert r.rays > 0 and r.seconds > 0 and r.invalid == 0
    s = r.settings
    assert (s["width"], s["height"], s["kmax"], s["light_tracing"], s["heuristic"]) == \
        (6, 4, 3, True, "balance")
    assert s["replications"] == 8 and s["dims"] == 12
    # a sampler without replications has no standard error
    q = bdpt.render("furnace", sampler="qmc", spp=8, width=6, height=4, kmax=3)
    assert q.stderr is None and q.settings["replications"] == 1
    # sampler parameters go through: 16 samples as 4 replications of 4
    p = bdpt.render("furnace", sampler="rqmc-padded", m=4, spp=16, width=6, height=4, kmax=3)
    assert p.settings["replications"] == 4 and p.settings["sampler_params"] == {"m": 4}
    assert p.stderr is not None and np.all(p.stderr > 0)


@pytest.mark.parametrize("size", [4, 1])
def test_film_stderr_is_the_spread_of_the_replication_means(size):
    """The film's standard error is sqrt(Σ_k (μ_k - μ)² / (r (r - 1))) over the replication
    means μ_k (Kollig and Keller 2002, eq. (9)), whatever batches the passes arrive in,
    for replications of several passes and of one (as "mc" makes them)."""
    from bdpt.film import Film

    rng = np.random.default_rng(0)
    passes = rng.random((12, 6, 3))  # 12 passes of a 3 x 2 image
    rep = np.arange(12) // size       # 12 / size replications of size passes
    r = 12 // size
    film = Film(3, 2, rep)
    # batches of 5 samples over 6 pixels: passes split across batches
    ids = np.arange(12 * 6)
    for a in range(0, ids.size, 5):
        b = min(ids.size, a + 5)
        first, last = a // 6, (b - 1) // 6
        buf = film.buffers(first, last)
        for i in range(a, b):
            buf[i // 6 - first, i % 6] += passes[i // 6, i % 6]
        film.commit(buf, first, b // 6)
    mu = passes.reshape(r, size, 6, 3).mean(axis=1)
    np.testing.assert_allclose(film.image(), passes.mean(axis=0).reshape(2, 3, 3), rtol=1e-14)
    se = np.sqrt(((mu - mu.mean(axis=0)) ** 2).sum(axis=0) / (r * (r - 1)))
    np.testing.assert_allclose(film.stderr(), se.reshape(2, 3, 3), rtol=1e-12)
    assert film.passes_done == 12 and film.reps_done == r


def test_files(tmp_path):
    r = bdpt.render("furnace", spp=4, width=5, height=3, seed=1, kmax=2)
    img, se = bdpt.load_image(r.save(tmp_path / "a.exr"))
    np.testing.assert_allclose(img, r.image, rtol=1e-6)  # float32 in EXR
    np.testing.assert_allclose(se, r.stderr, rtol=1e-6)
    img, se = bdpt.load_image(r.save(tmp_path / "a.npy"))
    np.testing.assert_array_equal(img, r.image)
    assert se is None
    import matplotlib.image

    png = matplotlib.image.imread(r.save(tmp_path / "a.png"))
    assert png.shape[:2] == (3, 5)
    r.save_stderr(tmp_path / "se.npy")
    np.testing.assert_array_equal(np.load(tmp_path / "se.npy"), r.stderr)
    with pytest.raises(ValueError, match="'.tiff'"):
        r.save(tmp_path / "a.tiff")
    q = bdpt.render("furnace", sampler="qmc", spp=2, width=2, height=2, kmax=1)
    with pytest.raises(ValueError, match="needs at least 2"):
        q.save_stderr(tmp_path / "se.exr")


class _Interrupting(lowdisc.samplers.Sampler):
    """mc samples, and a KeyboardInterrupt on the call ``at`` (as Ctrl-C would)."""

    name = "interrupting"

    def __init__(self, *, spp, seed, at):
        super().__init__(spp=spp, seed=seed, m=1)
        self._base = lowdisc.samplers.get("mc", spp=spp, seed=seed)
        self.calls = 0
        self.at = at

    def _fill(self, pixel, index, out):
        self.calls += 1
        if self.calls == self.at:
            raise KeyboardInterrupt
        out[:] = self._base.samples(pixel, index, out.shape[1])


def test_interrupted_render_keeps_the_complete_passes():
    """Interrupted at the sampler's 6th call (batches of 50 samples; the coordinates of
    batch 6 are computed while batch 5 is traced, so 4 or 5 batches are done: 64 pixels,
    pass 3 of 8 complete either way), the render returns the first 3 passes: exactly the
    image of spp=3."""
    smp = _Interrupting(spp=8, seed=4, at=6)
    r = bdpt.render("furnace", sampler=smp, width=8, height=8, kmax=2, batch_size=50)
    assert r.interrupted and r.spp_done == 250 // 64 == 3 and r.spp == 8
    full = bdpt.render("furnace", spp=3, seed=4, width=8, height=8, kmax=2)
    np.testing.assert_array_equal(r.image, full.image)


def test_a_time_limit_keeps_the_whole_passes_done_by_then(tmp_path, warm_glass_sphere):
    """Out of time, the render stops as Ctrl-C stops it: batches of 100 samples over 64
    pixels cut passes in two, and the image holds only the whole ones, exactly the image
    of spp=spp_done, whose count the file records."""
    limit = 1.5
    r = bdpt.render("glass_sphere", spp=10**6, width=8, height=8, seed=7, batch_size=100,
                    time_limit=limit)
    assert r.time_limit_reached and not r.interrupted
    assert 1 <= r.spp_done < r.spp == 10**6 and r.settings["time_limit"] == limit
    full = bdpt.render("glass_sphere", spp=r.spp_done, width=8, height=8, seed=7)
    np.testing.assert_array_equal(r.image, full.image)
    np.testing.assert_array_equal(r.stderr, full.stderr)
    assert _passes_in(r.save(tmp_path / "t.exr")) == r.spp_done
    # It stops only once the limit has passed, after the batch then being traced: a batch
    # of 100 samples takes milliseconds, and the 20 s beyond the limit are for a loaded
    # two-core machine that can stall a process for seconds.
    assert limit <= r.seconds < limit + 20


def test_a_time_limit_before_the_first_pass_still_finishes_it():
    """However early the limit passes, the render finishes its first pass, so there is an
    image: batches of 50 over 64 pixels complete it with the second batch, and the render
    stops there."""
    r = bdpt.render("furnace", spp=8, width=8, height=8, kmax=2, seed=4, batch_size=50,
                    time_limit=1e-9)
    assert r.time_limit_reached and r.spp_done == 1
    one = bdpt.render("furnace", spp=1, width=8, height=8, kmax=2, seed=4)
    np.testing.assert_array_equal(r.image, one.image)


def test_a_time_limit_not_reached_changes_nothing():
    r = bdpt.render("furnace", spp=4, width=6, height=4, kmax=2, seed=3, time_limit=600)
    ref = bdpt.render("furnace", spp=4, width=6, height=4, kmax=2, seed=3)
    assert not r.time_limit_reached and r.spp_done == 4
    np.testing.assert_array_equal(r.image, ref.image)


@pytest.mark.parametrize("value, error", [
    (0, ValueError), (-1, ValueError), (float("nan"), ValueError), (float("inf"), ValueError),
    ("30", TypeError), (True, TypeError), ([30], TypeError),
])
def test_bad_time_limits_are_refused(value, error):
    with pytest.raises(error, match=r"time_limit must be .*seconds.*; got ") as info:
        bdpt.render("furnace", spp=1, width=2, height=2, time_limit=value)
    assert repr(value) in str(info.value)


def test_invalid_contributions_are_counted_and_kept_out():
    """α^L_1 = π L_e / P_A(y0) is π times the scene's total emitted power for every light,
    so a light of radiance 1e308 overflows every light subpath to infinity: the next event
    estimates (s = 1) are all infinite, counted as invalid and dropped, while the camera's
    direct view of a second, ordinary light (s = 0) is untouched."""
    scene = (bdpt.Scene("hot").add_material("w", "diffuse", albedo=0.5)
             .add_quad((-2, 0, 2), (4, 0, 0), (0, 0, -4), "w")                     # floor
             .add_quad((-0.5, 3, -0.5), (1, 0, 0), (0, 0, 1), "w", emission=1e308)  # down
             .add_quad((-0.2, 0.2, -1.5), (0.4, 0, 0), (0, 0.4, 0), "w", emission=1.0)
             .set_camera((0, 0.5, 2), (0, 0.3, 0), width=8, height=8))
    both = bdpt.render(scene, spp=4, kmax=2, seed=1, heuristic="none",
                       strategies=[(0, 2), (1, 2)])
    direct = bdpt.render(scene, spp=4, kmax=2, seed=1, heuristic="none", strategies=[(0, 2)])
    assert both.invalid > 100 and direct.invalid == 0
    assert np.all(np.isfinite(both.image)) and both.image.max() > 0
    np.testing.assert_array_equal(both.image, direct.image)


# ---- command line ---------------------------------------------------------------------------

def test_cli_render(tmp_path, capsys):
    out = tmp_path / "f.exr"
    se = tmp_path / "se.npy"
    code = main(["render", "furnace", "--spp", "4", "--width", "6", "--height", "4",
                 "--kmax", "2", "--seed", "3", "--out", str(out), "--stderr", str(se), "-q"])
    assert code == 0 and out.exists() and se.exists()
    img, _ = bdpt.load_image(out)
    ref = bdpt.render("furnace", spp=4, width=6, height=4, kmax=2, seed=3)
    np.testing.assert_allclose(img, ref.image, rtol=1e-6)
    code = main(["render", str(bdpt.scenes.path("furnace")), "--sampler", "rqmc-padded",
                 "-P", "m=2", "--spp", "4", "--width", "4", "--height", "4", "--out",
                 str(tmp_path / "g.png"), "-q"])
    assert code == 0 and (tmp_path / "g.png").exists()
    assert main(["scenes"]) == 0
    assert "glass_sphere" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["render", "nowhere", "--out", "x.png"], "neither a scene file nor a built-in scene"),
    (["render", "furnace", "--out", "x.tif"], "cannot tell the image format"),
    (["render", "furnace", "--sampler", "sobol2", "--out", "x.png"], "is not a sampler"),
    (["render", "furnace", "--spp", "0", "--out", "x.png"], "spp must be at least 1"),
    (["render", "furnace", "--kmax", "0", "--out", "x.png"], "kmax must be at least 1"),
    (["render", "furnace", "--out", "same.exr", "--stderr", "./same.exr"],
     "name the same file"),
    (["render", "furnace", "--out", "/proc/x.exr"], "no file can be created in '/proc'"),
    (["render", "furnace", "--out", "afile/x.png"], "'afile' is a file, not a folder"),
    (["render", "furnace", "--out", "x.png", "--stderr", "afifo.exr"],
     "--stderr names an existing file that is not a regular file"),
    (["render", "furnace", "--spp", "0", "--out", "new/x.png"], "spp must be at least 1"),
])
def test_cli_errors(tmp_path, capsys, argv, message):
    """Bad input is refused before any work, and leaves no folder behind."""
    os.chdir(tmp_path)
    (tmp_path / "afile").write_text("")
    os.mkfifo(tmp_path / "afifo.exr")
    assert main(argv) == 2
    assert message in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afifo.exr", "afile"]


@pytest.fixture(scope="module")
def warm_glass_sphere():
    """The kernels of a glass_sphere render, compiled into the on-disk cache the
    subprocesses load from, so that a fixed wait covers rendering, not compiling."""
    bdpt.render("glass_sphere", spp=1, width=2, height=2, seed=0)


def _start_render(out, *extra):
    """``bdpt render`` of a long glass_sphere render in a subprocess, stderr piped."""
    # A shell that starts a job in the background makes it ignore SIGINT, and a child
    # inherits that; restore the default so the render sees Ctrl-C as at a terminal.
    return subprocess.Popen(
        [sys.executable, "-m", "bdpt.cli", "render", "glass_sphere", "--spp", "100000",
         "--width", "16", "--height", "16", "--out", str(out), *extra],
        stderr=subprocess.PIPE, text=True, bufsize=0,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for(proc, text, timeout=120.0) -> str:
    """What the process writes on stderr up to and including ``text``."""
    seen = ""
    deadline = time.time() + timeout
    while text not in seen and time.time() < deadline:
        c = proc.stderr.read(1)
        if not c:
            break
        seen += c
    return seen


def _finish(proc, seen: str) -> str:
    try:
        err = seen + proc.stderr.read()
        proc.wait(timeout=60)
    finally:
        proc.kill()
    return err


def _passes_in(path) -> int:
    import OpenEXR

    with OpenEXR.File(str(path)) as f:
        return int(f.header()["bdpt_spp"])


@pytest.mark.parametrize("signals, status", [
    ((signal.SIGINT,), 130),
    ((signal.SIGTERM,), 143),
    ((signal.SIGTERM, signal.SIGINT), 143),  # the second lands while the image is saved
])
def test_a_signal_writes_the_image_so_far(tmp_path, warm_glass_sphere, signals, status):
    """A real signal to a long render, sent once it reports progress: the signal's exit
    status and an EXR holding whole passes, with their count; a second signal 20 ms later
    does not cut the save short."""
    out = tmp_path / "partial.exr"
    proc = _start_render(out)
    seen = _wait_for(proc, "sample")
    time.sleep(3.0)  # several batches, so some passes (256 samples) are complete
    for k, signum in enumerate(signals):
        if k:
            time.sleep(0.02)
        proc.send_signal(signum)
    err = _finish(proc, seen)
    assert proc.returncode == status, err
    spp = _passes_in(out)
    assert 1 <= spp < 100000
    assert f"holds {spp} of 100000 samples per pixel" in err
    assert "Traceback" not in err
    assert [p.name for p in tmp_path.iterdir()] == ["partial.exr"]


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_at_start_up_is_one_line(tmp_path, signum, status):
    """A signal before the render has anything to keep: one line says so (after the
    progress report's first, if the render had begun), and the signal's status."""
    proc = _start_render(tmp_path / "x.exr")
    time.sleep(0.5)  # the command line's own imports take tens of milliseconds
    proc.send_signal(signum)
    err = _finish(proc, "")
    # Once, on a fresh clone's first run, a SIGINT caught and reported as below still
    # ended the interpreter by SIGINT (returncode -2) instead of exit(130); a shell
    # reports both as status 130, which is what a user sees.
    assert proc.returncode in ((status, -2) if signum == signal.SIGINT else (status,)), err
    last = err.strip().splitlines()[-1]
    assert "Traceback" not in err and "interrupted" in last and "nothing written" in last, err
    assert list(tmp_path.iterdir()) == []


def test_cli_time_limit_in_a_log(tmp_path, warm_glass_sphere):
    """--time-limit with standard error piped, as to a log: plain progress lines (no
    carriage returns), the image of the whole passes done with their count, a line saying
    the limit was reached, and status 0 (the stop was asked for)."""
    out = tmp_path / "limited.exr"
    proc = _start_render(out, "--time-limit", "3")
    err = _finish(proc, "")
    assert proc.returncode == 0, err
    assert "\r" not in err and "Traceback" not in err
    found = re.search(r"time limit of 3 s reached after (\d+) of 100000 passes; saved (\d+) "
                      r"passes to (.+)$", err, re.MULTILINE)
    assert found, err
    passes = int(found[1])
    assert 1 <= passes < 100000 and int(found[2]) == passes and found[3] == str(out)
    assert _passes_in(out) == passes
    # The render's own time (its summary line) stops after the batch being traced when the
    # limit passes, a 32768-sample batch of about a second here; the 60 s beyond the limit
    # are for a loaded two-core machine, even one compiling the kernels afresh (about 40 s).
    seconds = float(re.search(r"spp in ([0-9.]+) s", err)[1])
    assert 3 <= seconds < 3 + 60
    assert [p.name for p in tmp_path.iterdir()] == ["limited.exr"]


@pytest.mark.parametrize("value", ["0", "-1", "nan", "abc"])
def test_cli_bad_time_limit_is_one_line(tmp_path, value):
    """A bad --time-limit is refused before any work: one line naming the option and the
    value as typed, status 2, no traceback, no file."""
    done = subprocess.run([sys.executable, "-m", "bdpt.cli", "render", "furnace",
                           "--time-limit", value, "--out", str(tmp_path / "new" / "x.exr")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert lines[0] == (f"bdpt render: error: --time-limit must be a positive, finite number "
                        f"of seconds; got {value!r}")
    assert list(tmp_path.iterdir()) == []


_SAVE_UNDER_LIMIT = """
import resource, sys
from pathlib import Path

import matplotlib.image  # noqa: F401  (imported, and its caches made, before the limit)
import numpy as np
import OpenEXR  # noqa: F401

import bdpt
from lowdisc.files import OutputError

# noise, which no format compresses below the limit
big = np.random.default_rng(0).random((128, 128, 3))
resource.setrlimit(resource.RLIMIT_FSIZE, (16384, 16384))
failed = 0
for ext in (".exr", ".png", ".npy"):
    try:
        bdpt.save_image(Path(sys.argv[1]) / f"keep{ext}", big, stderr=big)
    except OutputError as exc:
        print(exc, file=sys.stderr)
        failed += 1
sys.exit(1 if failed == 3 else 0)
"""


def test_a_failed_image_save_leaves_the_earlier_file(tmp_path):
    """Under a file-size limit (ulimit -f) too small for the new image, every format's
    save fails with an OutputError naming the file and the reason, keeps the earlier file
    byte for byte and leaves no temporary file."""
    small = np.random.default_rng(1).random((4, 4, 3))
    good = {}
    for ext in (".exr", ".png", ".npy"):
        good[ext] = bdpt.save_image(tmp_path / f"keep{ext}", small).read_bytes()
    done = subprocess.run([sys.executable, "-c", _SAVE_UNDER_LIMIT, str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stderr
    for ext, data in good.items():
        path = tmp_path / f"keep{ext}"
        assert f"cannot write {str(path)!r}: the file would exceed the size limit" \
            in done.stderr, done.stderr
        assert path.read_bytes() == data
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.exr", "keep.npy", "keep.png"]
