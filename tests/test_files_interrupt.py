"""An interrupt that arrives the moment a temporary name exists removes that name.

A real SIGINT is sent to a fresh interpreter right after its temporary file or folder is
made (inside tempfile's call, as a user's Ctrl-C may land there); the writer must still
clean up what it made: the old file or folder stays as it was and no ``.part`` is left.
A fresh, single-threaded interpreter, as a command is (its BLAS on one thread): the
signals are held back in the thread that writes, which a process with other threads
(a test runner's) does not give.
"""

from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import os, signal, sys, tempfile
from pathlib import Path
from motoride import files

where, what = Path(sys.argv[1]), sys.argv[2]
name = "mkstemp" if what == "file" else "mkdtemp"
real = getattr(tempfile, name)

def made_then_interrupted(*args, **kwargs):
    result = real(*args, **kwargs)
    os.kill(os.getpid(), signal.SIGINT)
    return result

setattr(tempfile, name, made_then_interrupted)
try:
    if what == "file":
        files.write(where / "out.csv", "new\\n", overwrite=True)
    else:
        files.build_folder(
            where / "results",
            lambda fresh: (fresh / "new.txt").write_text("new\\n"),
            replace_if=lambda folder: True,
        )
except KeyboardInterrupt:
    print("interrupted")
"""


def _run(tmp_path, what: str) -> str:
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(tmp_path), what],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_a_file_interrupted_as_its_temporary_is_made(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("the old output\n")
    assert _run(tmp_path, "file") == "interrupted"
    assert target.read_text() == "the old output\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_a_folder_interrupted_as_its_temporary_is_made(tmp_path):
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "kept.txt").write_text("old\n")
    assert _run(tmp_path, "folder") == "interrupted"
    assert sorted(p.name for p in folder.iterdir()) == ["kept.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]
