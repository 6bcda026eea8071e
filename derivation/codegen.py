"""Generate plain-numpy modules and LaTeX/Markdown documents from model files.

Usage::

    python -m motoride.derivation.codegen [--out-dir ROOT] [MODEL ...]
        the shipped models of derivation/models/ into ROOT/generated/ and
        ROOT/derivation/out/ (what `make derive` runs)
    python -m motoride.derivation.codegen --file MODEL.py [--out DIR] [--force]
        any model file into DIR (default: beside it): <name>_generated.py,
        <name>.tex, <name>.md (what `motoride derive` runs, through
        motoride.models.loading.run_derivation, which limits the model file's time)
    python -m motoride.derivation.codegen --file MODEL.py --target c|matlab --out DIR [--force]
        the C or MATLAB/Octave code of a model file into DIR (what `motoride export`
        runs; :mod:`motoride.derivation.targets`)

The output is a pure function of the model file, this file, the templates and
the pinned SymPy and ruff versions: the same inputs give the same bytes.  SymPy
orders some internal sets by Python's string hash, so the process re-executes
itself with ``PYTHONHASHSEED=0`` before it derives anything.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import json
import os
import subprocess
import sys
import traceback
from pathlib import Path


def _reexec(argv: list[str]) -> int | None:
    """Run this module again with PYTHONHASHSEED=0 unless it already is."""
    if os.environ.get("PYTHONHASHSEED") == "0":
        return None
    env = dict(os.environ, PYTHONHASHSEED="0")
    command = [sys.executable, "-m", "motoride.derivation.codegen", *argv]
    return subprocess.call(command, env=env)


if __name__ == "__main__":  # restart with the fixed seed before importing SymPy
    _restarted = _reexec(sys.argv[1:])
    if _restarted is not None:
        sys.exit(_restarted)

from motoride import files  # noqa: E402 - after the restart above
from motoride.errors import FileError  # noqa: E402
from motoride.models.loading import PROTOCOL  # noqa: E402

from .lagrange import DerivationError  # noqa: E402
from .module_text import (  # noqa: E402
    DOCUMENT_HEADERS,
    HEADER,
    generate_package_init,
)
from .nonlinear import generate  # noqa: E402
from .spec import Model, ModelSpecError  # noqa: E402

PACKAGE = Path(__file__).resolve().parent
ROOT = PACKAGE.parent
"""The checkout's root (the parent of ``derivation/``); meaningful in a checkout only."""
GENERATED_SUFFIX = "_generated"
"""A model file ``<name>.py`` derives to ``<name>_generated.py``."""


class ModelFileError(ModelSpecError):
    """A model file that cannot be derived; the message names the file."""


# ------------------------------------------------------------------- loading models


def load_file(path: str | os.PathLike) -> Model:
    """The ``MODEL`` of a model file, checked: any problem is one line naming the file.

    Raises
    ------
    ModelFileError
        A missing or unreadable file, one over :data:`motoride.files.READ_LIMIT`
        bytes, not UTF-8 or holding a NUL byte, one that fails to run (the error
        and its line), ends the process (``sys.exit``) or is interrupted, that
        defines no ``MODEL`` or no :class:`Model`, or whose model's name differs
        from the file's name.
    """
    return _load(Path(path))[0]


def _read(file: Path) -> str:
    """The model file's text: a regular file of at most READ_LIMIT bytes of UTF-8, no NUL."""
    if not file.is_file():
        raise ModelFileError(f"{file}: no such model file")
    if file.suffix != ".py":
        raise ModelFileError(f"{file}: a model file is a Python file ending in .py")
    try:
        text = files.read_text(file, option="model file")
    except FileError as error:
        raise ModelFileError(str(error)) from None
    if text.startswith(HEADER):
        raise ModelFileError(
            f"{file} is a generated module, not a model file: derive the model file it came from"
        )
    if "\0" in text:
        line = text.count("\n", 0, text.index("\0")) + 1
        raise ModelFileError(f"{file}:{line}: holds a NUL byte: a model file is Python text")
    return text


def _load(file: Path) -> tuple[Model, bytes]:
    """The model of a model file and the file's bytes (what its module's hash is of)."""
    text = _read(file)
    module_name = (
        f"_motoride_model_{hashlib.sha256(str(file.resolve()).encode()).hexdigest()[:12]}"
    )
    spec = importlib.util.spec_from_file_location(module_name, file)
    if spec is None or spec.loader is None:  # pragma: no cover - a .py file always has one
        raise ModelFileError(f"{file}: cannot be loaded as a Python module")
    module = importlib.util.module_from_spec(spec)

    def where(error: BaseException) -> str:
        line = next(
            (f.lineno for f in reversed(traceback.extract_tb(error.__traceback__))
             if Path(f.filename) == file),
            None,
        )  # fmt: skip
        return f"{file}:{line}" if line else str(file)

    try:
        # Not inheriting this module's __future__ imports: the file runs as Python runs it.
        exec(compile(text, str(file), "exec", dont_inherit=True), module.__dict__)  # noqa: S102
    except SyntaxError as error:
        raise ModelFileError(f"{file}:{error.lineno}: syntax error: {error.msg}") from None
    except (ModelSpecError, DerivationError) as error:
        raise ModelFileError(f"{where(error)}: {error}") from None
    except SystemExit as error:
        raise ModelFileError(
            f"{where(error)}: calls sys.exit({error.code!r}) while it runs: a model file "
            "defines MODEL and does not end the process"
        ) from None
    except KeyboardInterrupt as error:
        raise ModelFileError(f"{where(error)}: KeyboardInterrupt while it ran") from None
    except Exception as error:  # noqa: BLE001 - the user's code: report it in one line
        raise ModelFileError(f"{where(error)}: {type(error).__name__}: {error}") from None
    model = module.__dict__.get("MODEL")
    if model is None:
        raise ModelFileError(f"{file}: defines no MODEL (a motoride.derivation.Model)")
    if not isinstance(model, Model):
        raise ModelFileError(
            f"{file}: MODEL is a {type(model).__name__}, not a motoride.derivation.Model"
        )
    if model.name != file.stem:
        raise ModelFileError(
            f"{file}: MODEL.name is {model.name!r} but the file is {file.name}: "
            f"name the file {model.name}.py or the model {file.stem!r}"
        )
    return model, text.encode("utf-8")


# ---------------------------------------------------------------------- writing


def write_shipped(names: list[str], root: Path) -> list[Path]:
    """Generate the shipped models ``names`` under ``root`` (generated/, derivation/out/)."""
    from .models import load, path

    written = []
    for name in names:
        model = load(name)
        source_name = f"derivation/models/{name}.py"
        result = generate(model, source_name, path(name).read_bytes())
        targets = {
            root / "generated" / f"{name}.py": result.module,
            root / "derivation" / "out" / f"{name}.tex": result.tex,
            root / "derivation" / "out" / f"{name}.md": result.markdown,
        }
        for target, text in targets.items():
            files.refresh(target, text)
            written.append(target)
    return written


def outputs_of(model_file: Path, out_dir: Path | None = None) -> dict[str, Path]:
    """Where ``motoride derive`` writes the module, the LaTeX and the Markdown of a file."""
    folder = model_file.parent if out_dir is None else out_dir
    stem = model_file.stem
    return {
        "module": folder / f"{stem}{GENERATED_SUFFIX}.py",
        "tex": folder / f"{stem}.tex",
        "markdown": folder / f"{stem}.md",
    }


def _ours(path: Path, headers: tuple[str, ...]) -> bool:
    """True if ``path`` is a regular file this generator wrote (by its first line)."""
    if path.is_symlink() or not path.is_file():
        return False
    with path.open("rb") as stream:
        first = stream.read(200)
    return any(first.startswith(h.encode()) for h in headers)


def derive_file(
    model_file: str | os.PathLike,
    out_dir: str | os.PathLike | None = None,
    *,
    force: bool = False,
) -> dict:
    """Derive one model file into ``out_dir`` (default: its folder, made if missing).

    An existing output is replaced only with ``force`` (never the model file itself).

    Returns
    -------
    dict
        ``{"model": name, "written": {"module": path, "tex": path, "markdown": path}}``.

    Raises
    ------
    ModelFileError
        For a bad model file, an ``out_dir`` that cannot be made, or an output
        that exists (without ``force``).
    """
    file = Path(model_file)
    return _derive_loaded(file, *_load(file), out_dir, force)


def _derive_loaded(file: Path, model: Model, source: bytes, out_dir, force: bool) -> dict:
    folder = file.parent if out_dir is None else Path(out_dir)
    if not folder.is_dir():
        if folder.exists() or folder.is_symlink():
            raise ModelFileError(f"--out {folder} is not a folder")
        if not folder.parent.is_dir():
            raise ModelFileError(f"--out {folder}: folder {folder.parent} does not exist")
    targets = outputs_of(file, folder)
    headers = {"module": (HEADER,), "tex": DOCUMENT_HEADERS[1:], "markdown": DOCUMENT_HEADERS[:1]}
    for key, target in targets.items():
        if target.resolve() == file.resolve():
            raise ModelFileError(f"{file}: its output {target} would replace the model file")
        if force or not (target.exists() or target.is_symlink()):
            continue
        if _ours(target, headers[key]):
            raise ModelFileError(f"{target} exists: not overwritten (use --force to replace it)")
        raise ModelFileError(
            f"{target} exists and was not written by motoride: not overwritten "
            "(use --force to replace it, or derive into another folder with --out)"
        )
    try:
        result = generate(model, _source_name(file, folder), source)
    except (ModelSpecError, DerivationError) as error:
        raise ModelFileError(f"{file}: {error}") from None
    texts = {"module": result.module, "tex": result.tex, "markdown": result.markdown}
    _write_all(folder, targets, texts, force)
    return {"model": model.name, "written": {k: str(v) for k, v in targets.items()}}


def _source_name(file: Path, folder: Path) -> str:
    """Where a module written into ``folder`` finds its model file again: the file's path
    from that folder (its absolute path when it is on another drive)."""
    try:
        return os.path.relpath(file.resolve(), folder.resolve())
    except ValueError:  # another drive
        return str(file.resolve())


def _write_all(folder: Path, targets: dict, texts: dict, force: bool) -> None:
    """Make ``folder`` if missing and write ``texts[key]`` to ``targets[key]``, each
    atomically; a file that exists is replaced only with ``force``."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ModelFileError(f"--out {folder}: cannot be made ({error.strerror})") from None
    try:
        for key, target in targets.items():
            files.write(target, texts[key], overwrite=force, option="--out")
    except FileError as error:
        raise ModelFileError(str(error)) from None


def derive_target(
    file: Path, model: Model, source: bytes, target: str, out_dir, force: bool
) -> dict:
    """Write the code of ``target`` (:data:`motoride.derivation.targets.TARGETS`) for a
    model into ``out_dir`` (made if missing), each file atomically; an existing file is
    replaced only with ``force``, and none is written unless all may be.

    Returns
    -------
    dict
        ``{"model": name, "target": target, "written": {file name: path}}``.
    """
    from .targets import generate as generate_target

    folder = Path(out_dir)
    if (folder.exists() or folder.is_symlink()) and not folder.is_dir():
        raise ModelFileError(f"--out {folder} is not a folder")
    if file.resolve().parent == (PACKAGE / "models").resolve():
        source_name = f"derivation/models/{file.name}"  # a shipped model, named as its module does
    else:
        source_name = _source_name(file, folder)
    try:
        texts = generate_target(target, model, source_name, source)
    except (ModelSpecError, DerivationError) as error:
        raise ModelFileError(f"{file}: {error}") from None
    targets = {name: folder / name for name in texts}
    for target_path in targets.values():
        if not force and (target_path.exists() or target_path.is_symlink()):
            raise ModelFileError(
                f"{target_path} exists: not overwritten (use --force to replace it, or "
                "export into another folder with --out)"
            )
    _write_all(folder, targets, texts, force)
    return {
        "model": model.name,
        "target": target,
        "written": {name: str(path) for name, path in targets.items()},
    }


def module_text(model_file: str | os.PathLike) -> str:
    """The generated module's text for a model file, written nowhere."""
    file = Path(model_file)
    return _module_of(file, *_load(file))


def _module_of(file: Path, model: Model, source: bytes) -> str:
    try:
        return generate(model, file.name, source).module
    except (ModelSpecError, DerivationError) as error:
        raise ModelFileError(f"{file}: {error}") from None


def _protocol():
    """This process's standard output, kept for the result; fd 1 itself goes nowhere, so
    that nothing a model file prints (print, os.write(1, ...)) mixes with the result."""
    stream = os.fdopen(os.dup(1), "w", encoding="utf-8")
    sys.stdout.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)
    return stream


def _run_file(args) -> int:
    """``--file``: one model file derived for a parent process
    (:func:`motoride.models.loading.run_derivation` runs it).

    On standard output: ``start`` when the model file starts running, ``loaded`` once it
    has, then the length of the result and the result (the module's text, or the paths
    written as JSON); an error is one line on standard error and status 2.
    """
    protocol = _protocol()
    try:
        protocol.write(f"{PROTOCOL[0]}\n")
        protocol.flush()
        model, source = _load(args.file)
        protocol.write(f"{PROTOCOL[1]}\n")
        protocol.flush()
        if args.print_module:
            result = _module_of(args.file, model, source)
        elif args.target is not None:
            out = Path(".") if args.out is None else args.out
            written = derive_target(args.file, model, source, args.target, out, args.force)
            result = json.dumps(written)
        else:
            written = _derive_loaded(args.file, model, source, args.out, args.force)
            result = json.dumps(written)
    except (ModelSpecError, DerivationError) as error:
        print(f"motoride derive: error: {error}", file=sys.stderr)
        return 2
    data = result.encode("utf-8")
    protocol.buffer.write(f"{len(data)}\n".encode() + data)
    protocol.flush()
    return 0


def main(argv: list[str] | None = None) -> int:
    arguments = list(sys.argv[1:] if argv is None else argv)
    code = _reexec(arguments)
    if code is not None:
        return code
    from .models import available

    parser = argparse.ArgumentParser(
        prog="python -m motoride.derivation.codegen",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("models", nargs="*", help="shipped models to generate (default: all)")
    parser.add_argument("--out-dir", type=Path, default=ROOT, help="root to write under")
    parser.add_argument("--file", type=Path, help="derive this model file instead")
    parser.add_argument("--out", type=Path, help="with --file: folder to write into")
    parser.add_argument(
        "--print-module", action="store_true", help="with --file: print the module, write nothing"
    )
    parser.add_argument("--force", action="store_true", help="with --file: replace outputs")
    parser.add_argument(
        "--target", help="with --file: write this target's code (c, matlab) into --out"
    )
    args = parser.parse_args(arguments)
    if args.file is not None:
        return _run_file(args)
    names = args.models or available()
    written = write_shipped(names, args.out_dir)
    if not args.models:
        files.refresh(args.out_dir / "generated" / "__init__.py", generate_package_init(names))
    for path in written:
        print(path.relative_to(args.out_dir))
    return 0


if __name__ == "__main__":
    _status = main()
    # Everything is written (files renamed into place) or printed: flush and leave
    # without the interpreter's teardown, which SymPy's modules and caches make slow.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_status)
