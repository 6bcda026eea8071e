"""The FMI target: a linear model as an FMU, Model Exchange and Co-Simulation in one.

:func:`write_fmu` writes ``<name>.fmu`` for FMI 2.0 (the default) or FMI 3.0 (what
``motoride export --to fmu --fmi-version 3.0`` calls): ``modelDescription.xml``
(:mod:`.fmu_description`), the C sources (``sources/``: the model's C target, its glue
``model.h``, the model's core ``fmu_core.h`` and the FMI functions over it, ``fmi2.c`` or
``fmi3.c``) and the shared library built from them with the system C compiler for this
platform (``binaries/linux64/<name>.so``; ``binaries/x86_64-linux`` for FMI 3.0), against
the FMI headers fmpy ships.

The FMU's variables, in value-reference order:

* every parameter: ``causality="parameter" variability="tunable"``, its default as the
  start value, its unit, meaning and allowed range (checked again in C when it is set);
* the road inputs ``U = (u, u')``: each wheel's height and its rate (``<u>`` and
  ``<u>_dot`` for each road input u), inputs;
* the states ``x = (q, q')`` (``<q>`` and ``<q>_dot`` for each coordinate q), 0 at the
  start (static equilibrium), and their derivatives (``der(<q>)``, ``der(<q>_dot)``);
* every output the model has (:meth:`~motoride.models.LinearModel.output_names`:
  ``displacement:<q>``, ..., ``tyre_load:<wheel>``, ``deflection:<suspension>``, ...);
* with gravity, each wheel's static tyre load (``static_load:<wheel>``), a calculated
  parameter.

Model Exchange gives ``x' = A x + B U`` and ``y = C_y x + D_y U``.  Co-Simulation steps
exactly for a linear model: over each communication step h the inputs are held to first
order (their values at the step's start and their slopes: those
``fmi2SetRealInputDerivatives`` gives, ``canInterpolateInputs``; else each road height
moves with its rate input, so a road linear between samples at the communication points
is exact in FMI 3.0 too), and ``x(t + h) = Phi x + G0 U + G1 U'`` with Phi, G0 and
G1 from the matrix exponential of an augmented matrix, worked out in C (scaling and
squaring of a Pade approximant) when a parameter or the step changes.  In Model Exchange
too a road height moves with its rate from the time it was set: a master that sets the
inputs whenever it asks for derivatives sees them as set, and one that sets them only at
communication points and events (fmpy) integrates the sampled road exactly.
"""

from __future__ import annotations

import hashlib
import math
import os
import platform
import shutil
import subprocess
import tempfile
import zipfile
from importlib import resources
from pathlib import Path

from motoride.errors import ExportError, check_choice, optional_import
from motoride.export.code import write_code
from motoride.export.fmu_description import (
    VERSION,
    VERSIONS,
    identifier,
    model_description,
    model_description_3,
    variables,
)
from motoride.files import target, write
from motoride.models.linear import LinearModel
from motoride.models.make import model

__all__ = ["PLATFORMS", "build_fmu", "fmu_files", "missing_tools", "model_header", "write_fmu"]

PLATFORMS = {"2.0": "linux64", "3.0": "x86_64-linux"}
"""The folder under ``binaries/`` of the binary this builder makes, by FMI version."""

COMPILE_TIMEOUT = 120.0
"""Longest a compilation may take, s."""


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_number(value: float) -> str:
    if math.isinf(value):
        return "HUGE_VAL" if value > 0 else "-HUGE_VAL"
    return repr(float(value))


def model_header(model: LinearModel, guid: str) -> str:
    """The text of ``model.h``: the glue between ``fmu_core.h`` and the model's C target
    (``<name>.h``: its parameter struct, ``<name>_state_space``, output matrices and
    static loads)."""
    name = model.name
    upper = name.upper()
    specs = list(model.parameter_specs.values())
    loads = len(model.wheels) if model.has_gravity else 0
    named = len(model.outputs)

    def table(kind: str, name_: str, values) -> str:
        return f"static const {kind} {name_}[MR_NP] = {{{', '.join(values)}}};"

    bounds = [spec.bounds for spec in specs]
    lines = [
        f"/* Glue of the FMU of {name}: written by motoride; see fmu_core.h. */",
        "#include <math.h>",
        "#include <string.h>",
        f'#include "{name}.h"',
        "",
        f"#define MR_GUID {_c_string(guid)}",
        f"#define MR_NP {upper}_PARAMETERS",
        f"#define MR_NX (2 * {upper}_N)",
        f"#define MR_NU (2 * {upper}_M)",
        f"#define MR_NY (3 * {upper}_N + {upper}_P)",
        f"#define MR_NS {loads}",
        "",
        table("double", "mr_start", (_c_number(model.parameters[s.name]) for s in specs)),
        table("char *const", "mr_names", (_c_string(s.name) for s in specs)),
        table("char *const", "mr_units", (_c_string(s.unit) for s in specs)),
        table(
            "char *const",
            "mr_rules",
            (_c_string(f"{s.kind.replace('_deg', '')} must be {s.allowed}") for s in specs),
        ),
        table("double", "mr_lower", (_c_number(b[0]) for b in bounds)),
        table("int", "mr_lower_open", (str(int(b[1])) for b in bounds)),
        table("double", "mr_upper", (_c_number(b[2]) for b in bounds)),
        table("int", "mr_upper_open", (str(int(b[3])) for b in bounds)),
        "",
        "/* The first-order form and every output, y = (q, q', q'', named), row major. */",
        "static int mr_matrices(const double *values, double *A, double *B, double *Cy,",
        "                       double *Dy, double *loads) {",
        f"    enum {{ N = {upper}_N, NX = MR_NX, NU = MR_NU }};",
        f"    {name}_parameters p;",
        "    int i;",
        *(f"    p.{s.name} = values[{k}];" for k, s in enumerate(specs)),
        f"    if ({name}_state_space(&p, A, B)) return 1;",
        "    memset(Cy, 0, sizeof(double) * MR_NY * NX);",
        "    memset(Dy, 0, sizeof(double) * MR_NY * NU);",
        "    for (i = 0; i < 2 * N; i++) Cy[i * NX + i] = 1.0;",
        "    memcpy(Cy + 2 * N * NX, A + N * NX, sizeof(double) * N * NX);",
        "    memcpy(Dy + 2 * N * NU, B + N * NU, sizeof(double) * N * NU);",
    ]
    if named:
        lines += [
            f"    {name}_output_state_matrix(&p, Cy + 3 * N * NX);",
            f"    {name}_output_input_matrix(&p, Dy + 3 * N * NU);",
        ]
    lines.append(
        f"    if ({name}_static_loads(&p, loads)) return 1;" if loads else "    (void)loads;"
    )
    lines += ["    return 0;", "}", ""]
    return "\n".join(lines)


def missing_tools() -> str | None:
    """What building an FMU here lacks, in one line, or None: fmpy (its FMI headers), a C
    compiler, or a platform the FMU's binary folder can name."""
    try:
        import fmpy  # noqa: F401
    except ImportError:
        return (
            "motoride export --to fmu needs fmpy (its FMI headers), which is not installed: "
            "pip install 'motoride[fmu]'"
        )
    if _compiler() is None:
        return (
            f"motoride export --to fmu needs a C compiler, and {os.environ.get('CC') or 'cc'} "
            "is not on PATH: install one (gcc or clang) or name it in CC"
        )
    if platform.system() != "Linux" or platform.machine() not in ("x86_64", "AMD64"):
        return (
            "motoride export --to fmu builds FMUs on Linux on x86_64 only, not on "
            f"{platform.system()} on {platform.machine()}: export --to c gives the C code"
        )
    return None


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC") or "cc")


def _headers() -> Path:
    fmpy = optional_import("fmpy", "motoride export --to fmu", extra="fmu")
    return Path(fmpy.__file__).parent / "c-code"


def _guid(*texts: str) -> str:
    digest = hashlib.sha256("\0".join(texts).encode()).hexdigest()
    return (
        "{" + f"{digest[:8]}-{digest[8:12]}-{digest[12:16]}-{digest[16:20]}-{digest[20:32]}" + "}"
    )


LAYERS = {"2.0": ("fmu_core.h", "fmi2.c"), "3.0": ("fmu_core.h", "fmi3.c")}
"""The FMI functions of an FMU of each version (package data of motoride.export): the
model's core and the layer of that version over it, the C file last."""


def fmu_files(
    model: LinearModel, c_files: dict[str, str], fmi_version: str = VERSION
) -> dict[str, str]:
    """The text files of the FMU of ``model`` by their path in it: modelDescription.xml
    and ``sources/`` (the C target's ``c_files``, ``model.h`` and the :data:`LAYERS`)."""
    check_choice("fmi_version", fmi_version, VERSIONS, ExportError)
    here = resources.files("motoride.export")
    layer = {name: here.joinpath(name).read_text(encoding="utf-8") for name in LAYERS[fmi_version]}
    numbers = repr(sorted((k, float(v)) for k, v in model.parameters.items()))
    texts = [layer[k] for k in LAYERS[fmi_version]] + [c_files[k] for k in sorted(c_files)]
    guid = _guid(model.name, fmi_version, numbers, *texts)
    sources = [LAYERS[fmi_version][-1], *(n for n in sorted(c_files) if n.endswith(".c"))]
    if fmi_version == "2.0":
        files = {"modelDescription.xml": model_description(model, guid, sources)}
    else:
        files = {"modelDescription.xml": model_description_3(model, guid)}
    for file_name in sorted(c_files):
        files[f"sources/{file_name}"] = c_files[file_name]
    files["sources/model.h"] = model_header(model, guid)
    for file_name in layer:
        files[f"sources/{file_name}"] = layer[file_name]
    return files


def build(
    model: LinearModel, c_files: dict[str, str], fmi_version: str = VERSION
) -> dict[str, bytes]:
    """Every file of the FMU of ``model`` by its path in it, the shared library compiled.

    Raises
    ------
    ExportError
        One line naming what is missing (fmpy, a compiler) or the compiler's first error.
    """
    missing = missing_tools()
    if missing:
        raise ExportError(missing)
    texts = fmu_files(model, c_files, fmi_version)
    library = f"binaries/{PLATFORMS[fmi_version]}/{identifier(model)}.so"
    with tempfile.TemporaryDirectory(prefix="motoride-fmu-") as folder:
        root = Path(folder)
        for path, text in texts.items():
            (root / path).parent.mkdir(parents=True, exist_ok=True)
            (root / path).write_text(text, encoding="utf-8")
        (root / library).parent.mkdir(parents=True)
        sources = [str(root / "sources" / LAYERS[fmi_version][-1])] + [
            str(root / "sources" / f) for f in sorted(c_files) if f.endswith(".c")
        ]
        command = [
            _compiler(),
            "-std=c99",
            "-O2",
            "-fPIC",
            "-shared",
            "-Wall",
            f"-I{_headers()}",
            f"-I{root / 'sources'}",
            "-o",
            str(root / library),
            *sources,
            "-lm",
        ]
        try:
            done = subprocess.run(
                command, capture_output=True, text=True, timeout=COMPILE_TIMEOUT, check=False
            )
        except subprocess.TimeoutExpired:
            raise ExportError(
                f"the C compiler took more than {COMPILE_TIMEOUT:g} s on the FMU of {model.name}"
            ) from None
        if done.returncode != 0:
            first = next(
                (line for line in done.stderr.splitlines() if "error" in line),
                done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "no message",
            )
            raise ExportError(f"the C compiler failed on the FMU of {model.name}: {first.strip()}")
        binary = (root / library).read_bytes()
    files = {path: text.encode() for path, text in texts.items()}
    files[library] = binary
    return files


def _zip(files: dict[str, bytes], path: Path) -> None:
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(files):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, files[name])


def build_fmu(
    model: LinearModel,
    path: str | os.PathLike,
    c_files: dict[str, str],
    *,
    overwrite: bool = False,
    fmi_version: str = VERSION,
) -> Path:
    """Build the FMU of ``model`` from its C target and write it to ``path`` atomically.

    Parameters
    ----------
    model
        One parameter set (its values are the parameters' start values).
    path
        The ``.fmu`` file; an existing one is replaced only with ``overwrite``.
    c_files
        The model's C target: file name -> text (``<name>.h``, ``<name>.c``).
    fmi_version : {"2.0", "3.0"}
    """
    files = build(model, c_files, fmi_version)
    return write(path, lambda temporary: _zip(files, temporary), overwrite=overwrite)


def write_fmu(
    source: str | os.PathLike | LinearModel,
    out_dir: str | os.PathLike = ".",
    *,
    force: bool = False,
    timeout: float | str | None = None,
    fmi_version: str = VERSION,
) -> dict:
    """Write ``<model>.fmu`` into ``out_dir`` (made if missing): what ``motoride export
    MODEL --to fmu`` does.

    Parameters
    ----------
    source
        A shipped model's name, a model file, a module ``motoride derive`` wrote, or a
        :class:`~motoride.LinearModel` (its parameter values become the start values;
        otherwise the defaults).
    force
        Replace an FMU that exists.
    timeout
        How long the model file may run, s, when its C code is derived.
    fmi_version : {"2.0", "3.0"}
        The FMI standard it follows (``motoride export --fmi-version``; default
        :data:`~motoride.export.fmu_description.VERSION`, 2.0).

    Returns
    -------
    dict
        ``{"model": name, "target": "fmu", "written": {"<model>.fmu": path}}``.

    Raises
    ------
    ExportError, ModelError
        One line: fmpy or a C compiler missing, a model that cannot be derived, an FMU
        that exists (without ``force``), a compiler error.
    """
    check_choice("fmi_version", fmi_version, VERSIONS, ExportError)
    missing = missing_tools()
    if missing:
        raise ExportError(missing)
    chosen = source if isinstance(source, LinearModel) else model(source)
    if chosen.shape:
        variables(chosen)  # which refuses a batch in one line
    folder = Path(os.fspath(out_dir))
    name = f"{chosen.name}.fmu"
    if folder.is_dir():  # an FMU there is refused before any work
        target(folder / name, option="--out", overwrite=force)
    # The C code first: a model it refuses (a non-linear one) leaves no folder behind.
    with tempfile.TemporaryDirectory(prefix="motoride-c-") as scratch:
        write_code(chosen.source, "c", scratch, timeout=timeout)
        c_files = {f.name: f.read_text(encoding="utf-8") for f in sorted(Path(scratch).iterdir())}
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ExportError(f"--out {folder}: cannot make the folder ({error.strerror})") from None
    path = target(folder / name, option="--out", overwrite=force)
    written = build_fmu(chosen, path, c_files, overwrite=force, fmi_version=fmi_version)
    return {"model": chosen.name, "target": "fmu", "written": {name: str(written)}}
