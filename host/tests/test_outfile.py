"""Output files: complete or not at all, and a device or FIFO is written, never replaced."""
from __future__ import annotations

import configparser
import os
import stat
import subprocess
import sys
import threading

import pytest

from wetclutch.errors import InputError
from wetclutch.outfile import open_output, staged_path
from wetclutch.studies.fit import write_ini_atomic


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.fixture
def null_device(tmp_path):
    """A character device like /dev/null. As root a private one (a regression would replace
    it, not the system's); without root /dev/null itself, which a rename cannot replace."""
    if os.geteuid() != 0:
        return "/dev/null"
    dev = tmp_path / "null"
    os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    return str(dev)


def test_a_new_file_appears_complete_with_the_usual_mode(tmp_path):
    out = tmp_path / "results.csv"
    with open_output(out, newline="") as fh:
        fh.write("a,b\r\n1,2\r\n")
        assert not out.exists()            # nothing at the name until it is complete
    assert out.read_bytes() == b"a,b\r\n1,2\r\n"
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~_umask()
    assert [p.name for p in tmp_path.iterdir()] == ["results.csv"]


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, exc):
    out = tmp_path / "fitted.ini"
    out.write_text("old\n")
    out.chmod(0o640)
    with pytest.raises(exc):
        with open_output(out) as fh:
            fh.write("half of the new")
            raise exc()
    assert out.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["fitted.ini"]
    with open_output(out) as fh:
        fh.write("new\n")
    assert out.read_text() == "new\n"
    assert stat.S_IMODE(out.stat().st_mode) == 0o640   # a replaced file keeps its mode


def test_a_writer_that_takes_a_path_keeps_the_suffix(tmp_path):
    out = tmp_path / "plot.png"
    with staged_path(out) as p:
        assert p.parent == tmp_path and p.suffix == ".png" and p != out
        p.write_bytes(b"\x89PNG")
    assert out.read_bytes() == b"\x89PNG"


def test_a_character_device_is_written_in_place(null_device):
    cfg = configparser.ConfigParser()
    cfg["friction"] = {"mu_kinetic": "0.13"}
    write_ini_atomic(cfg, null_device, "fitted")      # `wetclutch fit --out /dev/null`
    assert stat.S_ISCHR(os.stat(null_device).st_mode)
    with staged_path(null_device) as p:
        assert str(p) == null_device


def test_a_fifo_is_written_in_place(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    with open_output(fifo) as fh:
        fh.write("t_s,mu\n0,0.13\n")
    reader.join(10)
    assert got == [b"t_s,mu\n0,0.13\n"]
    assert stat.S_ISFIFO(fifo.stat().st_mode)


def test_what_is_not_a_file_or_has_no_directory_is_refused(tmp_path):
    with pytest.raises(InputError, match="it is a directory"):
        with open_output(tmp_path):
            pass
    with pytest.raises(InputError, match="directory .*missing.* does not exist"):
        with open_output(tmp_path / "missing" / "x.csv"):
            pass
    assert [p.name for p in tmp_path.iterdir()] == []


def test_a_link_stays_a_link_and_its_target_is_replaced(tmp_path):
    (tmp_path / "real").mkdir()
    real = tmp_path / "real" / "run.csv"
    real.write_text("old\n")
    link = tmp_path / "run.csv"
    link.symlink_to(real)
    with open_output(link) as fh:
        fh.write("new\n")
    assert link.is_symlink() and real.read_text() == "new\n"
    (tmp_path / "dangling.csv").symlink_to(tmp_path / "nowhere.csv")
    with pytest.raises(InputError, match="dangling link"):
        with open_output(tmp_path / "dangling.csv"):
            pass
    assert not (tmp_path / "nowhere.csv").exists()


def _cli(*args):
    env = {k: v for k, v in os.environ.items() if not k.startswith("CAN_")}
    return subprocess.run([sys.executable, "-m", "wetclutch.cli", *map(str, args)], capture_output=True,
                          text=True, env=env, timeout=120)


def test_outputs_are_checked_before_the_work(tmp_path):
    # argparse refuses them while parsing: no fit is run, no bus is opened, nothing is written
    log = tmp_path / "log.csv"
    log.write_text("t_s,torque_Nm\n0,1\n")
    cases = [
        (["fit", log, "-o", tmp_path / "missing" / "fitted.ini"], "argument -o/--out: cannot write",
         "does not exist"),
        (["fit", log, "--plots", log], "argument --plots:", "exists and is not a directory"),
        (["engage", "-i", "virtual", "-c", "none", "--profile", "step:100", "--speed-rpm", "100",
          "--results", tmp_path], "argument --results: cannot write", "it is a directory"),
        (["decode", log, "-o", tmp_path / "dangling.csv"], "argument -o/--out: cannot write",
         "dangling link"),
    ]
    (tmp_path / "dangling.csv").symlink_to(tmp_path / "nowhere.csv")
    for args, *fragments in cases:
        p = _cli(*args)
        assert p.returncode == 2, (args, p.returncode, p.stderr)
        last = p.stderr.strip().splitlines()[-1]
        assert all(f in last for f in fragments), (args, p.stderr)
        assert "Traceback" not in p.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["dangling.csv", "log.csv"]
