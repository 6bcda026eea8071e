"""Exporting a non-linear model to an FMU is refused in one line and leaves nothing
behind: the folder ``--out`` names is not made for a model the C target refuses."""

from __future__ import annotations

import pytest

from motoride.errors import MotorideError
from motoride.export.fmu import missing_tools, write_fmu


@pytest.mark.slow
def test_a_refused_fmu_leaves_no_folder(tmp_path):
    if missing_tools():
        pytest.skip(missing_tools())
    out = tmp_path / "made" / "here"
    with pytest.raises(MotorideError, match="non-linear") as error:
        write_fmu("motorcycle_nonlinear", out)
    assert "\n" not in str(error.value)
    assert not (tmp_path / "made").exists()
