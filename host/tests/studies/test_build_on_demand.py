"""From a checkout the studies build what they load (make -C ROOT pylib / ecu) when it is
missing or older than its sources, saying so in one line, instead of asking the user to."""
from __future__ import annotations

import os
import time

import pytest

from wetclutch.studies import common


@pytest.fixture
def checkout(tmp_path, monkeypatch):
    root = tmp_path / "checkout"
    (root / "lib").mkdir(parents=True)
    (root / "dbc").mkdir()
    (root / "dbc" / "wetclutch.dbc").write_text("")
    (root / "lib" / "model.c").write_text("v1\n")
    (root / "Makefile").write_text(
        ".PHONY: pylib\npylib: build/lib/libwetclutch_py.so\n"
        "build/lib/libwetclutch_py.so: lib/model.c\n"
        "\tmkdir -p build/lib && cat lib/model.c >> $@\n")
    monkeypatch.setattr(common, "checkout_root", lambda: root)
    monkeypatch.delenv("WETCLUTCH_PYLIB", raising=False)
    return root


def test_a_missing_library_is_built_once(checkout, capsys):
    path = common.find_pylib()
    assert path == checkout / "build" / "lib" / "libwetclutch_py.so"
    assert path.read_text() == "v1\n"
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"wetclutch: building build/lib/libwetclutch_py.so (make -C {checkout} pylib) ..."]
    assert common.find_pylib() == path          # up to date: not built again
    assert path.read_text() == "v1\n" and capsys.readouterr().err == ""


def test_a_library_older_than_its_sources_is_rebuilt(checkout, capsys):
    path = common.find_pylib()
    later = time.time() + 5
    (checkout / "lib" / "model.c").write_text("v2\n")
    os.utime(checkout / "lib" / "model.c", (later, later))
    common.find_pylib()
    assert path.read_text() == "v1\nv2\n"


def test_a_failing_build_is_one_line(checkout):
    (checkout / "Makefile").write_text(".PHONY: pylib\npylib:\n\t@echo 'model.c:1: error: boom' >&2; false\n")
    with pytest.raises(common.StudyError, match=r"building .*libwetclutch_py.so failed \(make pylib\): "
                                                r"model.c:1: error: boom$"):
        common.find_pylib()


def test_the_real_checkout_is_up_to_date_after_make(root):
    """make test-studies builds first: here nothing is (re)built and nothing printed."""
    assert common.checkout_root() == root
    assert not common._stale("pylib")
