"""``motoride export --to fmu --fmi-version``: the command and ``write_fmu`` write one FMU.

The command's FMU and the Python call's are compared file by file inside the archive; the
version each declares is read from its modelDescription.xml, as the FMI standards place it
(the ``fmiVersion`` attribute of the root element, and FMI 3.0's ``binaries/x86_64-linux``
folder against FMI 2.0's ``binaries/linux64``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile

import pytest
from conftest import main_error

from motoride.cli import main
from motoride.export.fmu import missing_tools, write_fmu

pytest.importorskip("fmpy")
if missing_tools():
    pytest.skip(missing_tools(), allow_module_level=True)

BINARIES = {"2.0": "binaries/linux64/", "3.0": "binaries/x86_64-linux/"}
"""Where each FMI standard puts a Linux x86_64 binary (FMI 2.0 section 2.1, FMI 3.0 2.5)."""


def members(path) -> dict[str, bytes]:
    """Every file of an FMU (a zip archive) by its name in it."""
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def command(*args: str) -> None:
    """Run ``motoride ARGS`` in this process and check it succeeded."""
    assert main(list(map(str, args))) == 0


@pytest.mark.slow
@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_the_command_and_write_fmu_write_the_same_fmu(version, tmp_path, capsys):
    command("export", "quarter_car", "--to", "fmu", "--fmi-version", version,
            "--out", tmp_path / "cli")  # fmt: skip
    write_fmu("quarter_car", tmp_path / "python", fmi_version=version)
    by_command = members(tmp_path / "cli" / "quarter_car.fmu")
    by_python = members(tmp_path / "python" / "quarter_car.fmu")
    assert sorted(by_command) == sorted(by_python)
    for name in by_python:
        assert by_command[name] == by_python[name], name
    root = ET.fromstring(by_command["modelDescription.xml"])
    assert root.tag == "fmiModelDescription"
    assert root.get("fmiVersion") == version
    assert any(name.startswith(BINARIES[version]) for name in by_command)


@pytest.mark.slow
def test_the_command_writes_fmi_2_unless_told(tmp_path, capsys):
    command("export", "quarter_car", "--to", "fmu", "--out", tmp_path)
    written = members(tmp_path / "quarter_car.fmu")
    assert ET.fromstring(written["modelDescription.xml"]).get("fmiVersion") == "2.0"


def test_a_version_it_does_not_know_is_one_line(tmp_path, capsys):
    line = main_error(capsys, "export", "quarter_car", "--to", "fmu", "--fmi-version", "1.0",
                      "--out", tmp_path)  # fmt: skip
    assert "--fmi-version" in line and "2.0" in line and "3.0" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("target", ["c", "matlab", "control"])
def test_the_version_with_another_target_is_one_line(target, tmp_path, capsys):
    line = main_error(capsys, "export", "quarter_car", "--to", target, "--fmi-version", "3.0",
                      "--out", tmp_path)  # fmt: skip
    assert f"--fmi-version is not allowed with --to {target}" in line and "--to fmu" in line
    assert list(tmp_path.iterdir()) == []
