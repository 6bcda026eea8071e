"""Writing files so that nothing a user has is lost: checked names, atomic writes, no links.

Every output of motoride goes through here:

* :func:`target` checks a name before any work is done: the name checked is
  the name written, an existing file is replaced only when asked, a folder or
  a link is never written through, and the folder must exist.
* :func:`write` writes to a temporary file in the target's own folder and
  renames it into place, so an interrupted write leaves the old file whole
  (and no file at all where there was none).
* :func:`build_folder` builds a whole folder aside and swaps it in.

Signals (SIGINT, SIGTERM) are blocked during the final renames, so an
interrupt lands either before them (old output intact) or after (new output
complete).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import stat
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from motoride.errors import FileError

__all__ = [
    "build_folder",
    "folder_target",
    "leftovers",
    "read_folder",
    "read_text",
    "refresh",
    "target",
    "write",
]

READ_LIMIT = 1 << 20
"""Largest input file motoride reads (parameter, study files), bytes."""

_NAME_MAX = 255


def _shown(name: str) -> str:
    return name if name else "''"


def target(
    path: str | os.PathLike,
    *,
    option: str = "path",
    overwrite: bool = False,
    suffixes: Sequence[str] = (),
) -> Path:
    """Check that ``path`` may be written, before any work; return it as a Path.

    Parameters
    ----------
    path
        The file to write.
    option
        How the user named it (``"--out"``), for messages.
    overwrite
        Whether an existing regular file may be replaced.
    suffixes
        Allowed file name endings (``(".png", ".pdf", ".svg")``); empty: any.

    Raises
    ------
    FileError
        An empty name, a wrong ending, a link, a folder, an existing file
        without ``overwrite``, a missing or unwritable folder, a name too long.
    """
    text = os.fspath(path)
    if not isinstance(text, str) or not text.strip():
        raise FileError(f"{option} {_shown(str(text))} is not allowed: give a file name")
    if "\0" in text:
        raise FileError(f"{option} {text!r} is not allowed: a file name cannot hold a NUL byte")
    file = Path(text)
    if suffixes and file.suffix.lower() not in suffixes:
        raise FileError(
            f"{option} {text} is not allowed: the name must end in {' or '.join(suffixes)}"
        )
    if len(os.fsencode(file.name)) > _NAME_MAX:
        raise FileError(
            f"{option} {text[:40]}... is not allowed: a file name has at most {_NAME_MAX} bytes"
        )
    folder = file.parent
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        raise FileError(f"{option} {text}: folder {folder} {what}")
    info = _not_a_link(file, option, text)
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise FileError(f"{option} {text} is a folder: give a file name")
        if not stat.S_ISREG(info.st_mode):
            raise FileError(f"{option} {text} is not a regular file: not written")
        if not overwrite:
            raise FileError(f"{option} {text} exists: not overwritten (use --force to replace it)")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise FileError(f"{option} {text}: cannot write in folder {folder}")
    return file


def _not_a_link(path: Path, option: str, text: str) -> os.stat_result | None:
    """What is at ``path`` (not followed), None for nothing; a link is refused, since
    links are never written through."""
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as error:
        raise FileError(f"{option} {text}: cannot be checked ({error.strerror})") from None
    if stat.S_ISLNK(info.st_mode):
        raise FileError(f"{option} {text} is a link: links are not written through")
    return info


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM held back for the duration (main thread, POSIX)."""
    mask = {signal.SIGINT, signal.SIGTERM}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, mask)
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write(
    path: str | os.PathLike,
    content: str | bytes | Callable[[Path], None],
    *,
    overwrite: bool = False,
    option: str = "path",
) -> Path:
    """Write ``content`` to ``path`` atomically, never through a link.

    Parameters
    ----------
    path
        Target file; checked with :func:`target` first.
    content
        Text (UTF-8), bytes, or a function that writes the file at the path
        it is given (a temporary name in the same folder).
    overwrite
        Replace an existing regular file.
    option
        How the user named the file, for messages.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    FileError
        As :func:`target`, or when the disk refuses the write (full, read only).
    """
    file = target(path, option=option, overwrite=overwrite)
    temp = None
    try:
        # An interrupt waits until the temporary's name is known to the clean-up below.
        with _signals_blocked():
            handle, temporary = tempfile.mkstemp(
                dir=file.parent, prefix=f".{file.name[:200]}.", suffix=".part"
            )
            temp = Path(temporary)
        with os.fdopen(handle, "wb") as stream:
            if callable(content):
                stream.close()
                content(temp)
            else:
                stream.write(content.encode() if isinstance(content, str) else content)
                stream.flush()
                os.fsync(stream.fileno())
        os.chmod(temp, _mode())
        with _signals_blocked():
            if overwrite:
                os.replace(temp, file)
            else:
                # A hard link fails if the name appeared meanwhile (no clobbering).
                try:
                    os.link(temp, file)
                except FileExistsError:
                    raise FileError(
                        f"{option} {file} exists: not overwritten (use --force to replace it)"
                    ) from None
                except OSError:
                    if file.exists() or file.is_symlink():
                        raise FileError(
                            f"{option} {file} exists: not overwritten (use --force to replace it)"
                        ) from None
                    os.replace(temp, file)
                temp.unlink(missing_ok=True)
    except OSError as error:
        if temp is not None:
            temp.unlink(missing_ok=True)
        reason = error.strerror or str(error)
        raise FileError(f"{option} {file}: could not be written ({reason})") from None
    except BaseException:
        if temp is not None:
            temp.unlink(missing_ok=True)
        raise
    return file


def refresh(path: str | os.PathLike, text: str, *, option: str = "path") -> bool:
    """Write ``text`` to ``path`` (atomically, as :func:`write`) unless it holds that text
    already, making its folder if need be; whether it was written.  For files motoride
    owns and regenerates (generated modules, derived documents, the audit)."""
    file = Path(path)
    file.parent.mkdir(parents=True, exist_ok=True)
    try:
        if file.is_file() and not file.is_symlink() and file.read_text() == text:
            return False
    except (OSError, UnicodeDecodeError):
        pass
    write(file, text, overwrite=file.exists(), option=option)
    return True


def folder_target(
    path: str | os.PathLike,
    *,
    option: str = "--out",
    replace_if: Callable[[Path], bool] = lambda folder: False,
) -> tuple[Path, bool]:
    """Check that a folder may be built at ``path``, before any work.

    Returns the folder and whether it exists now.  An existing folder may be
    replaced only if it is a real folder (not a link) that is empty or for
    which ``replace_if`` is true.

    Raises
    ------
    FileError
        For a target that is a file, a link, a folder of someone else's, or
        whose parent is missing, not a folder or unwritable.
    """
    text = os.fspath(path)
    if not isinstance(text, str) or not text.strip():
        raise FileError(f"{option} {_shown(str(text))} is not allowed: give a folder name")
    folder = Path(text)
    parent = folder.parent
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise FileError(f"{option} {text}: {parent} {what}")
    info = _not_a_link(folder, option, text)
    if info is not None:
        if not stat.S_ISDIR(info.st_mode):
            raise FileError(f"{option} {text} is a file: give a folder")
        if any(folder.iterdir()) and not replace_if(folder):
            raise FileError(
                f"{option} {text} holds files motoride did not write: give a new or empty folder"
            )
    if not os.access(parent, os.W_OK | os.X_OK):
        raise FileError(f"{option} {text}: cannot write in folder {parent}")
    return folder, info is not None


def build_folder(
    path: str | os.PathLike,
    build: Callable[[Path], None],
    *,
    option: str = "--out",
    replace_if: Callable[[Path], bool] = lambda folder: False,
) -> Path:
    """Build a folder aside and swap it in whole.

    ``build`` fills a new temporary folder next to ``path``; only when it
    returns is that folder renamed to ``path``.  The target is checked first
    (:func:`folder_target`).  An interrupt leaves ``path`` as it was.

    Raises
    ------
    FileError
        As :func:`folder_target`, or when the disk refuses the folder.
    """
    folder, exists = folder_target(path, option=option, replace_if=replace_if)
    parent = folder.parent
    fresh = old = None
    try:
        # An interrupt waits until the fresh folder's name is known to the clean-up below.
        with _signals_blocked():
            fresh = Path(tempfile.mkdtemp(dir=parent, prefix=_aside(folder), suffix=".part"))
        build(fresh)
        os.chmod(fresh, _mode_dir())
        with _signals_blocked():
            if exists:
                old = Path(tempfile.mkdtemp(dir=parent, prefix=_aside(folder), suffix=".old"))
                os.rmdir(old)
                os.rename(folder, old)
            os.rename(fresh, folder)
    except OSError as error:
        if fresh is not None:
            shutil.rmtree(fresh, ignore_errors=True)
        if old is not None and old.exists() and not folder.exists():
            os.rename(old, folder)
        reason = error.strerror or str(error)
        raise FileError(f"{option} {folder}: could not be written ({reason})") from None
    except BaseException:
        if fresh is not None:
            shutil.rmtree(fresh, ignore_errors=True)
        if old is not None and old.exists() and not folder.exists():
            os.rename(old, folder)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return folder


def _aside(folder: Path) -> str:
    """The name prefix of the folders :func:`build_folder` builds aside for ``folder``."""
    return f".{folder.name[:200]}."


def leftovers(path: str | os.PathLike) -> list[Path]:
    """The half-built folders that a :func:`build_folder` of ``path`` killed midway (by
    SIGKILL, a power cut) left beside it: real folders named as it names its asides,
    ``.NAME.XXXXXXXX.part`` (so never the asides of another name).  Only the caller
    knows whether such a build may still be running; it removes them when it knows none
    is."""
    folder = Path(os.fspath(path))
    prefix = _aside(folder)
    try:
        names = os.listdir(folder.parent if str(folder.parent) else ".")
    except OSError:
        return []
    out = []
    for name in sorted(names):
        middle = name[len(prefix) : -len(".part")]
        if (
            name.startswith(prefix)
            and name.endswith(".part")
            and len(middle) == 8  # tempfile's random part: 8 of [a-z0-9_]
            and all(c.islower() or c.isdigit() or c == "_" for c in middle)
        ):
            candidate = folder.parent / name
            if candidate.is_dir() and not candidate.is_symlink():
                out.append(candidate)
    return out


def _mode_dir() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o777 & ~umask


def _kind(mode: int) -> str:
    """What a file of ``mode`` is, in words."""
    for test, words in (
        (stat.S_ISREG, "a regular file"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return words
    return "not a folder"


def read_folder(path: str | os.PathLike, *, option: str = "path", what: str = "a folder") -> Path:
    """``path``, checked to be an existing folder (followed through a link) to read from.

    Raises
    ------
    FileError
        A name that does not exist, or is a file, a FIFO, a device or a socket: the
        message says which.
    """
    text = os.fspath(path)
    if not isinstance(text, str) or not text.strip():
        raise FileError(f"{option} {_shown(str(text))} is not allowed: give {what}")
    try:
        info = os.stat(text)
    except FileNotFoundError:
        raise FileError(f"{option} {text} does not exist") from None
    except OSError as error:
        raise FileError(f"{option} {text}: cannot be read ({error.strerror})") from None
    if not stat.S_ISDIR(info.st_mode):
        raise FileError(f"{option} {text} is {_kind(info.st_mode)}, not {what}")
    return Path(text)


def read_text(path: str | os.PathLike, *, option: str = "path", limit: int = READ_LIMIT) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes.

    Raises
    ------
    FileError
        A missing file, a folder, a FIFO or device, a file over the limit, one
        that cannot be read or is not UTF-8 text.
    """
    text = os.fspath(path)
    if not isinstance(text, str) or not text.strip():
        raise FileError(f"{option} {_shown(str(text))} is not allowed: give a file name")
    file = Path(text)
    try:
        info = os.stat(file)
    except FileNotFoundError:
        raise FileError(f"{option} {text} does not exist") from None
    except OSError as error:
        raise FileError(f"{option} {text}: cannot be read ({error.strerror})") from None
    if stat.S_ISDIR(info.st_mode):
        raise FileError(f"{option} {text} is a folder: give a file")
    if not stat.S_ISREG(info.st_mode):
        raise FileError(f"{option} {text} is not a regular file: not read")
    if info.st_size > limit:
        raise FileError(
            f"{option} {text} has {info.st_size} bytes, which is not allowed: at most {limit}"
        )
    try:
        with open(file, "rb") as stream:
            data = stream.read(limit + 1)
    except OSError as error:
        raise FileError(f"{option} {text}: cannot be read ({error.strerror})") from None
    if len(data) > limit:
        raise FileError(f"{option} {text} is longer than {limit} bytes: not read")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise FileError(
            f"{option} {text} is not UTF-8 text (byte {error.start} is {data[error.start]:#04x})"
        ) from None
