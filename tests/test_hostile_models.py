"""A hostile model file: any name a Python identifier allows gives the right matrices, and every
file that cannot be derived (or loaded) is one line naming it, with nothing of a user's lost.

The expected matrices are worked out by hand below from the energies of a bounce-pitch
body on two springs, never taken from motoride's own output.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, assert_user_error, main_error, run_cli

import motoride

# ------------------------------------------------------------- a model of any names

ROLES = ("m", "I", "kf", "kr", "c", "a", "b")
"""Mass, pitch inertia, front and rear stiffness, damping (both ends), front and rear
distance of the springs from the centre of mass."""

VALUES = {"m": 250.0, "I": 120.0, "kf": 21000.0, "kr": 18000.0, "c": 1300.0, "a": 1.2, "b": 1.5}

PLAIN = dict(zip(ROLES, ("m_b", "I_b", "k_f", "k_r", "c_s", "a_f", "b_r"), strict=True))

SOURCE = '''\
"""A bounce-pitch body on two springs: a model whose names are chosen by the test."""
import sympy as sp
from motoride.derivation import Model, Occupant, Output, Parameter, d, dynamicsymbols

{coordinates} = dynamicsymbols("{coordinate_names}")
u_f, u_r = dynamicsymbols("u_f u_r")
m, I, kf, kr, c, a, b = (sp.Symbol(name) for name in {names!r})
{prelude}
MODEL = Model(
    name="{name}",
    title="{title}",
    conventions="displacements up from equilibrium; pitch nose up",
    coordinates=(z, th),
    coordinate_meanings=("bounce, m", "pitch, rad"),
    inputs=(u_f, u_r),
    input_meanings=("road under the front spring, m", "road under the rear spring, m"),
    input_positions=(a, -b),
    parameters=(
        Parameter(m, "mass", {m}, "body mass"),
        Parameter(I, "inertia", {I}, "pitch inertia"),
        Parameter(kf, "stiffness", {kf}, "front spring"),
        Parameter(kr, "stiffness", {kr}, "rear spring"),
        Parameter(c, "damping", {c}, "each damper"),
        Parameter(a, "length", {a}, "front spring ahead of the centre of mass"),
        Parameter(b, "length", {b}, "rear spring behind the centre of mass"),
    ),
    T={T},
    V=(kf * (z + a * th - u_f) ** 2 + kr * (z - b * th - u_r) ** 2) / 2,
    R=c * ((d(z) + a * d(th) - d(u_f)) ** 2 + (d(z) - b * d(th) - d(u_r)) ** 2) / 2,
    rotations=(th,),
    outputs=(
        Output("deflection", "engine_mount", z + a * th - u_f, "m", "front spring, extension"),
        Output("deflection", "rear_mount", z - b * th - u_r, "m", "rear spring, extension"),
    ),
    occupants=(Occupant("driver_seat", z=z),),
    gravity=m * z,
)
'''


def hostile_source(
    names: dict[str, str] = PLAIN,
    name: str = "bouncer",
    *,
    coordinates: str = "z th",
    T: str = "(m * d(z) ** 2 + I * d(th) ** 2) / 2",
    prelude: str = "",
    title: str = "bounce and pitch",
) -> str:
    return SOURCE.format(
        coordinates="z, th",
        coordinate_names=coordinates,
        names=tuple(names[r] for r in ROLES),
        prelude=prelude,
        name=name,
        title=title,
        T=T,
        **VALUES,
    )


def write_model(folder: Path, names: dict[str, str] = PLAIN, name="bouncer", **kwargs) -> Path:
    path = folder / f"{name}.py"
    path.write_text(hostile_source(names, name, **kwargs))
    return path


def by_hand(m, I, kf, kr, c, a, b) -> dict[str, np.ndarray]:  # noqa: E741 - the inertia
    """M q'' + C q' + K q = K_u u + C_u u' of the bounce-pitch body, q = (z, th), from
    T = (m z'^2 + I th'^2)/2, V = kf (z + a th - u_f)^2/2 + kr (z - b th - u_r)^2/2 and
    R = c ((z' + a th' - u_f')^2 + (z' - b th' - u_r')^2)/2, differentiated by hand."""
    return {
        "M": np.array([[m, 0.0], [0.0, I]]),
        "K": np.array([[kf + kr, a * kf - b * kr], [a * kf - b * kr, a * a * kf + b * b * kr]]),
        "C": c * np.array([[2.0, a - b], [a - b, a * a + b * b]]),
        "K_u": np.array([[kf, kr], [a * kf, -b * kr]]),
        "C_u": c * np.array([[1.0, 1.0], [a, -b]]),
    }


HOSTILE_NAMES = {
    # the generated module's own names, and SymPy's temporaries
    "module names": dict(
        zip(ROLES, ("numpy", "out", "float", "np", "math", "_x0", "_x1"), strict=True)
    ),
    # names of the runtime's own arguments
    "runtime names": dict(
        zip(
            ROLES,
            ("self", "p", "params", "abs", "functools", "parameter", "parameters"),
            strict=True,
        )
    ),  # fmt: skip
    # the first fresh name of each of the above taken as well
    "second choices": dict(
        zip(ROLES, ("numpy", "numpy_", "out", "out_", "dtype", "_x", "_x_0"), strict=True)
    ),
}


@pytest.fixture(scope="module")
def derived(tmp_path_factory):
    """Each name set's model derived once (in this process), by its name set's key."""
    from motoride.derivation.codegen import derive_file

    out = {}
    for key, names in HOSTILE_NAMES.items():
        folder = tmp_path_factory.mktemp(key.replace(" ", "_"))
        result = derive_file(write_model(folder, names))
        out[key] = (names, Path(result["written"]["module"]))
    return out


@pytest.mark.parametrize("key", list(HOSTILE_NAMES))
def test_any_identifier_is_a_parameter_name(derived, key):
    names, module_path = derived[key]
    values = {names[role]: VALUES[role] for role in ROLES}
    changed = {**values, names["kf"]: 25000.0, names["a"]: 1.1}
    car = motoride.model(str(module_path), params=changed)
    expected = by_hand(**{role: changed[names[role]] for role in ROLES})
    for key_, matrix in expected.items():
        np.testing.assert_allclose(getattr(car, key_), matrix, rtol=1e-13, err_msg=key_)
    # The derivatives of the generated module, by name: dK/dkf = [[1, a], [a, a^2]].
    slope = car.derivative(names["kf"])
    np.testing.assert_allclose(slope.K, [[1.0, 1.1], [1.1, 1.21]], rtol=1e-13)
    module = motoride.models.loading.generated_module(str(module_path))
    np.testing.assert_allclose(
        module.derivatives(names["kf"], **changed)["K"], slope.K, rtol=1e-13
    )
    np.testing.assert_allclose(module.matrices(**changed)["K"], expected["K"], rtol=1e-13)
    # A copy with one parameter changed, whatever its name.
    again = car.with_parameters(**{names["m"]: 300.0, names["b"]: 1.4})
    assert again.M[0, 0] == 300.0
    np.testing.assert_allclose(
        again.C, by_hand(**{r: changed[names[r]] for r in ROLES} | {"b": 1.4})["C"], rtol=1e-13
    )


def test_the_generated_module_names_nothing_a_model_chose(derived):
    """Inside a function, every name is an argument or one of the generator's own, and those
    are disjoint from the model's (the CSE temporaries included)."""
    import ast

    names, module_path = derived["second choices"]
    tree = ast.parse(module_path.read_text())
    for function in (node for node in tree.body if isinstance(node, ast.FunctionDef)):
        arguments = {arg.arg for arg in function.args.kwonlyargs}
        if not arguments:
            continue
        assigned = {
            target.id
            for node in ast.walk(function)
            if isinstance(node, ast.Assign)
            for target in node.targets
            if isinstance(target, ast.Name)
        }
        assert not (assigned - arguments) & set(names.values()), function.name


def test_a_parameter_named_t_is_refused_in_one_line(tmp_path):
    path = write_model(tmp_path, dict(PLAIN, m="t"))
    line = assert_user_error(run_cli("derive", path), "bouncer.py", "'t' is reserved for time")
    assert "Traceback" not in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bouncer.py"]


def test_reserved_and_unreadable_names_are_refused():
    import sympy as sp

    from motoride.derivation import DerivationError, ModelSpecError, Parameter, dynamicsymbols

    for name, message in (
        ("t", "'t' is reserved for time"),
        ("__debug__", "is not allowed"),
        ("\ufb01", "Python reads it as 'fi'"),  # the ligature: NFKC makes it two letters
        ("lambda", "must be a Python identifier"),
    ):
        with pytest.raises(ModelSpecError, match=message):
            Parameter(sp.Symbol(name), "mass", 1.0, "x")
    for names in ("z:front", "a:c", "z_u z-b"):
        with pytest.raises(DerivationError, match="must be a Python identifier"):
            dynamicsymbols(names)


def test_a_coordinate_named_t_or_a_definition_named_t_is_refused(tmp_path):
    from motoride.derivation import ModelSpecError
    from motoride.derivation.codegen import load_file

    path = write_model(tmp_path, coordinates="t th")
    with pytest.raises(ModelSpecError, match="name 't' is reserved for time"):
        load_file(path)
    path = write_model(
        tmp_path,
        T="(m * d(z) ** 2 + I * d(th) ** 2) / 2",
        prelude='_t = sp.Symbol("t")\n',
    )
    text = path.read_text().replace(
        "    gravity=m * z,", "    gravity=m * z,\n    definitions=((_t, m),),"
    )
    path.write_text(text)
    with pytest.raises(ModelSpecError, match="definition name 't' is reserved for time"):
        load_file(path)


def test_a_coordinate_in_no_energy_is_named(tmp_path):
    from motoride.derivation import ModelSpecError
    from motoride.derivation.codegen import derive_file

    path = write_model(tmp_path)
    text = path.read_text().replace("coordinates=(z, th),", "coordinates=(z, th, y),")
    text = text.replace('"pitch, rad"),', '"pitch, rad", "lateral, m"),')
    text = text.replace(
        'u_f, u_r = dynamicsymbols("u_f u_r")', 'u_f, u_r, y = dynamicsymbols("u_f u_r y")'
    )
    path.write_text(text)
    with pytest.raises(ModelSpecError, match="coordinate y appears in no energy") as error:
        derive_file(path)
    assert "constant" not in str(error.value)


# -------------------------------------------------------------- running model files

BAD_FILES = {
    "sys.exit(0)": ("import sys\nsys.exit(0)\n", "bad.py:2: calls sys.exit(0)"),
    "sys.exit(3)": ("import sys\nsys.exit(3)\n", "bad.py:2: calls sys.exit(3)"),
    "os._exit(0)": ("import os\nos._exit(0)\n", "bad.py: the model file ended the process"),
    "os._exit(5)": ("import os\nos._exit(5)\n", "bad.py: the model file ended the process"),
    "KeyboardInterrupt": ("x = 1\nraise KeyboardInterrupt\n", "bad.py:2: KeyboardInterrupt"),
    "NUL byte": ("x = 1\ny = 2\0\n", "bad.py:2: holds a NUL byte"),
    "not UTF-8": ("x = '\udcff'\n", "bad.py is not UTF-8 text"),
    "not an identifier": (
        'from motoride.derivation import dynamicsymbols\nz = dynamicsymbols("z:front")\n',
        "name 'z:front' is not allowed: must be a Python identifier",
    ),
}


def _write_bad(folder: Path, text: str) -> Path:
    path = folder / "bad.py"
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    return path


QUICK_BAD_FILES = ("sys.exit(3)", "NUL byte")
"""The cases the quick loop runs (each starts a child interpreter); make test runs all."""


@pytest.mark.parametrize(
    "case",
    [pytest.param(c, marks=() if c in QUICK_BAD_FILES else pytest.mark.slow) for c in BAD_FILES],
)
def test_a_model_file_that_misbehaves_is_one_line(tmp_path, capsys, case):
    """``motoride derive`` in this process; the model file runs in its child as always."""
    text, message = BAD_FILES[case]
    path = _write_bad(tmp_path, text)
    assert message in main_error(capsys, "derive", path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.py"]


@pytest.mark.slow
def test_a_model_file_that_misbehaves_is_a_model_error_from_the_api(tmp_path):
    for case in ("os._exit(0)", "sys.exit(3)", "NUL byte"):
        text, message = BAD_FILES[case]
        path = _write_bad(tmp_path, text + f"# {case}\n")
        with pytest.raises(
            motoride.ModelError, match=message.replace("(", r"\(").replace(")", r"\)")
        ):
            motoride.model(str(path))


@pytest.mark.slow
def test_prints_of_a_model_file_disturb_nothing(tmp_path):
    path = write_model(tmp_path, prelude='print("hello")\nimport os\nos.write(1, b"wrote x\\n")\n')
    result = run_cli("derive", path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split("\n")[:3] == [
        f"wrote {tmp_path / name}"
        for name in ("bouncer_generated.py", "bouncer.tex", "bouncer.md")
    ]
    assert "hello" not in result.stdout and "wrote x" not in result.stdout
    (tmp_path / "bouncer_generated.py").unlink()
    car = motoride.model(str(path), params={"k_f": 25000.0})  # derived on the fly
    np.testing.assert_allclose(car.K, by_hand(**(VALUES | {"kf": 25000.0}))["K"], rtol=1e-13)


ENDLESS = "import time\nwhile True:\n    time.sleep(0.01)\n"
BUSY = "import itertools\nsum(itertools.count())\n"  # a loop in C: no signal is looked at


@pytest.mark.slow
@pytest.mark.parametrize(
    ("body", "how", "shown"),
    [
        (ENDLESS, {"env": dict(os.environ, MOTORIDE_MODEL_TIMEOUT="1.5")}, "1.5 s"),
        pytest.param(BUSY, {"options": ["--timeout", "1"]}, "1 s", marks=pytest.mark.slow),
    ],
    ids=["sleeping, by the variable", "busy in C, by the option"],
)
def test_a_model_file_that_never_ends_is_stopped(tmp_path, body, how, shown):
    path = _write_bad(tmp_path, body)
    result = run_cli("derive", path, *how.get("options", []), env=how.get("env"), timeout=60)
    line = assert_user_error(result, "bad.py", shown, "stopped")
    assert "MOTORIDE_MODEL_TIMEOUT" in line and "--timeout" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.py"]
    assert not running(path), "the model's process is stopped, not left running"


def running(path: Path) -> list[str]:
    """The processes whose command line names ``path`` (Linux), to see none is left behind."""
    if not Path("/proc/self/cmdline").exists():
        return []
    found = []
    for process in Path("/proc").iterdir():
        try:
            command = (process / "cmdline").read_bytes()
        except OSError:
            continue
        if str(path).encode() in command:
            found.append(command.decode(errors="replace"))
    return found


@pytest.mark.slow
def test_a_model_given_by_path_that_never_ends_is_stopped(tmp_path, monkeypatch):
    path = _write_bad(tmp_path, ENDLESS)
    monkeypatch.setenv("MOTORIDE_MODEL_TIMEOUT", "1")
    with pytest.raises(motoride.ModelError, match=r"bad\.py.* 1 s"):
        motoride.model(str(path))
    monkeypatch.setenv("MOTORIDE_MODEL_TIMEOUT", "soon")
    with pytest.raises(motoride.ModelError, match="MOTORIDE_MODEL_TIMEOUT='soon' is not allowed"):
        motoride.model(str(path))
    result = run_cli("params", "--model", path, env=dict(os.environ, MOTORIDE_MODEL_TIMEOUT="-1"))
    assert_user_error(result, "MOTORIDE_MODEL_TIMEOUT='-1' is not allowed")


def test_the_default_timeout_is_documented():
    from motoride.models import loading

    assert loading.MODEL_TIMEOUT > 0
    assert loading.TIMEOUT_VARIABLE == "MOTORIDE_MODEL_TIMEOUT"
    help_text = run_cli("derive", "--help").stdout
    assert "MOTORIDE_MODEL_TIMEOUT" in help_text and f"{loading.MODEL_TIMEOUT:g}" in help_text


def test_a_huge_model_file_is_refused_unread(tmp_path):
    from motoride.files import READ_LIMIT

    path = tmp_path / "huge.py"
    with path.open("wb") as stream:  # sparse: 2 GB that take no room
        stream.truncate(2 << 30)
    with pytest.raises(
        motoride.ModelError, match=f"huge.py has {2 << 30} bytes.*at most {READ_LIMIT}"
    ):
        motoride.model(str(path))
    line = assert_user_error(run_cli("derive", path), "huge.py", f"at most {READ_LIMIT}")
    assert "huge.py" in line
    generated = tmp_path / "big_generated.py"
    with generated.open("wb") as stream:
        stream.write(b"# Generated by motoride from big.py")
        stream.truncate(2 << 30)
    with pytest.raises(motoride.ModelError, match="big_generated.py has"):
        motoride.model(str(generated))


# ----------------------------------------------------------------- derive's outputs


@pytest.mark.slow
def test_derive_makes_its_out_folder(tmp_path):
    path = write_model(tmp_path)
    result = run_cli("derive", path, "--out", tmp_path / "new")
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == [
        "bouncer.md",
        "bouncer.tex",
        "bouncer_generated.py",
    ]
    assert_user_error(run_cli("derive", path, "--out", tmp_path / "no" / "such"), "does not exist")
    assert not (tmp_path / "no").exists()


@pytest.mark.slow
def test_derive_replaces_nothing_without_force(tmp_path):
    path = write_model(tmp_path)
    assert run_cli("derive", path).returncode == 0
    notes = tmp_path / "bouncer.md"
    edited = notes.read_text() + "\nmy notes\n"
    notes.write_text(edited)
    before = snapshot(tmp_path)
    line = assert_user_error(run_cli("derive", path), "exists: not overwritten", "--force")
    assert "bouncer" in line
    assert snapshot(tmp_path) == before
    mine = tmp_path / "elsewhere"
    mine.mkdir()
    (mine / "bouncer.tex").write_text("my own paper")
    assert_user_error(
        run_cli("derive", path, "--out", mine),
        "bouncer.tex exists and was not written by motoride",
    )
    assert sorted(p.name for p in mine.iterdir()) == ["bouncer.tex"]
    result = run_cli("derive", path, "--force")
    assert result.returncode == 0, result.stderr
    assert "my notes" not in notes.read_text()
    assert path.read_text() == before["bouncer.py"].decode(), "never the model file"


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


@pytest.mark.slow
def test_a_stale_generated_module_is_named(tmp_path):
    path = write_model(tmp_path)
    out = tmp_path / "out"
    assert run_cli("derive", path, "--out", out).returncode == 0
    module = out / "bouncer_generated.py"
    result = run_cli("params", "--model", module)
    assert result.returncode == 0 and result.stderr == "", result.stderr
    path.write_text(path.read_text().replace("21000.0", "22000.0"))
    result = run_cli("params", "--model", module)
    assert result.returncode == 0, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "warning" in lines[0], result.stderr
    assert "bouncer.py" in lines[0] and "changed" in lines[0] and "motoride derive" in lines[0]
    with pytest.warns(motoride.errors.StaleModelWarning, match="bouncer.py"):
        motoride.models.loading.generated_module(str(module.resolve()))
    # The source gone: nothing to compare with, nothing said.
    path.unlink()
    assert run_cli("params", "--model", module).stderr == ""


# ------------------------------------------------------------------------ LaTeX


def _compile(tex: Path, folder: Path) -> None:
    result = subprocess.run(
        ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "-no-shell-escape",
         "-output-directory", str(folder), str(tex)],
        capture_output=True, text=True, timeout=120, check=False, cwd=folder,
    )  # fmt: skip
    errors = [line for line in result.stdout.splitlines() if line.startswith("!")]
    assert result.returncode == 0, f"{tex.name}: {errors or result.stdout[-2000:]}"
    assert (folder / tex.with_suffix(".pdf").name).stat().st_size > 0


def _pdflatex() -> None:
    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex is missing (Debian: apt-get install texlive-latex-base)")


@pytest.mark.parametrize("tex", sorted((ROOT / "derivation" / "out").glob("*.tex")), ids=str)
def test_every_committed_tex_compiles(tmp_path, tex):
    _pdflatex()
    _compile(tex, tmp_path)


def test_the_tex_of_a_model_with_underscores_and_symbols_compiles(tmp_path):
    _pdflatex()
    from motoride.derivation.codegen import derive_file

    title = r"50% of a car & its #1 {body}: \ ~ ^ $ _x"
    names = dict(HOSTILE_NAMES["module names"], b="out_")
    result = derive_file(write_model(tmp_path, names, title=title.replace("\\", "\\\\")))
    tex = Path(result["written"]["tex"])
    assert r"\text{engine\_mount}" in tex.read_text() or r"\text{engine mount}" in tex.read_text()
    _compile(tex, tmp_path)


def test_ci_installs_pdflatex():
    run = (ROOT / ".ci" / "run").read_text()
    assert "texlive-latex-base" in run and "apt-get update" in run
    assert run.index("texlive-latex-base") < run.index("make test")


def test_the_hostile_model_is_the_textbook_one():
    """The hand-worked matrices above against SymPy's own Lagrange's method (no Rayleigh
    function there: the damping forces enter as generalized forces -dR/dq')."""
    import sympy as sp
    from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

    z, th, u_f, u_r = dynamicsymbols("z th u_f u_r")
    m, I, kf, kr, c, a, b = sp.symbols("m I kf kr c a b")  # noqa: E741
    t = dynamicsymbols._t
    T = (m * z.diff(t) ** 2 + I * th.diff(t) ** 2) / 2
    V = (kf * (z + a * th - u_f) ** 2 + kr * (z - b * th - u_r) ** 2) / 2
    R = c * ((z.diff(t) + a * th.diff(t) - u_f.diff(t)) ** 2
             + (z.diff(t) - b * th.diff(t) - u_r.diff(t)) ** 2) / 2  # fmt: skip
    method = LagrangesMethod(T - V, [z, th])
    method.form_lagranges_equations()
    damping = sp.Matrix([R.diff(q.diff(t)) for q in (z, th)])  # -(generalized force)
    equations = (method.eom + damping).applyfunc(sp.expand)
    values = dict(zip((m, I, kf, kr, c, a, b), (VALUES[r] for r in ROLES), strict=True))
    expected = by_hand(**VALUES)
    for key, sign, variables in (
        ("M", 1, [z.diff(t, 2), th.diff(t, 2)]),
        ("C", 1, [z.diff(t), th.diff(t)]),
        ("K", 1, [z, th]),
        ("K_u", -1, [u_f, u_r]),
        ("C_u", -1, [u_f.diff(t), u_r.diff(t)]),
    ):
        matrix = sign * equations.jacobian(variables)
        np.testing.assert_allclose(
            np.array(matrix.subs(values), dtype=float), expected[key], rtol=1e-13, err_msg=key
        )
