"""An interrupt that arrives the moment a temporary name exists removes that name.

A real SIGINT is sent to this process right after the temporary file or folder is made
(inside tempfile's call, as a user's Ctrl-C may land there); the writer must still
clean up what it made: the old file or folder stays as it was and no ``.part`` is left.
"""

from __future__ import annotations

import os
import signal
import tempfile

import pytest

from motoride import files


@pytest.fixture
def interrupt_after(monkeypatch):
    """Make ``tempfile.<name>`` send this process SIGINT once it has made its path."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)

    def patch(name: str) -> None:
        real = getattr(tempfile, name)

        def made_then_interrupted(*args, **kwargs):
            result = real(*args, **kwargs)
            os.kill(os.getpid(), signal.SIGINT)
            return result

        monkeypatch.setattr(tempfile, name, made_then_interrupted)

    yield patch
    signal.signal(signal.SIGINT, previous)


def test_a_file_interrupted_as_its_temporary_is_made(tmp_path, interrupt_after):
    target = tmp_path / "out.csv"
    target.write_text("the old output\n")
    interrupt_after("mkstemp")
    with pytest.raises(KeyboardInterrupt):
        files.write(target, "new\n", overwrite=True)
    assert target.read_text() == "the old output\n"
    assert not list(tmp_path.glob(".*.part"))


def test_a_folder_interrupted_as_its_temporary_is_made(tmp_path, interrupt_after):
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "kept.txt").write_text("old\n")
    interrupt_after("mkdtemp")
    with pytest.raises(KeyboardInterrupt):
        files.build_folder(
            folder,
            lambda fresh: (fresh / "new.txt").write_text("new\n"),
            replace_if=lambda f: True,
        )
    assert sorted(p.name for p in folder.iterdir()) == ["kept.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]
