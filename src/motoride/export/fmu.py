"""The FMU target: where its builder plugs in.

:func:`write_fmu` is what ``motoride export MODEL --to fmu`` calls; until an FMU
builder is part of motoride it refuses in one line.
"""

from __future__ import annotations

import os

from motoride.errors import ExportError

__all__ = ["write_fmu"]


def write_fmu(
    source: str | os.PathLike,
    out_dir: str | os.PathLike = ".",
    *,
    force: bool = False,
    timeout: float | str | None = None,
) -> dict:
    """Write an FMU of a model into ``out_dir`` (arguments as
    :func:`motoride.export.code.write_code`); returns ``{"model", "target", "written"}``.

    Raises
    ------
    ExportError
        Always, for now: this motoride cannot build FMUs yet.
    """
    raise ExportError(
        "--to fmu is not available in this motoride: export --to c and build the FMU "
        "from the C code"
    )
