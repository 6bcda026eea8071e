"""`make derive` is reproducible and its committed output is current."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.slow


def _derive_into(folder: Path, hash_seed: str) -> dict[str, bytes]:
    env = dict(os.environ, PYTHONHASHSEED=hash_seed)
    for module in ("motoride.derivation.codegen", "motoride.derivation.audit"):  # make derive
        subprocess.run(
            [sys.executable, "-m", module, "--out-dir", str(folder)],
            cwd=ROOT,
            env=env,
            check=True,
            capture_output=True,
        )
    return {
        str(path.relative_to(folder)): path.read_bytes()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    first = _derive_into(tmp_path_factory.mktemp("first"), "1")
    second = _derive_into(tmp_path_factory.mktemp("second"), "random")
    return first, second


def test_two_runs_give_the_same_bytes(two_runs):
    first, second = two_runs
    assert first.keys() == second.keys()
    for name in first:
        assert first[name] == second[name], name


def test_committed_output_is_what_derive_writes(two_runs):
    first, _ = two_runs
    assert any(name.startswith("generated/") for name in first)
    assert any(name.startswith("derivation/out/") for name in first)
    for name, content in first.items():
        assert (ROOT / name).read_bytes() == content, f"{name} is stale: run `make derive`"
    committed = {
        str(p.relative_to(ROOT))
        for folder in ("generated", "derivation/out")
        for p in (ROOT / folder).glob("*")
        if p.is_file()
    }
    assert committed <= set(first), (
        "files in generated/ or derivation/out/ that derive does not write"
    )


def test_generated_modules_pass_ruff(two_runs):
    ruff = Path(sys.executable).with_name("ruff")
    result = subprocess.run(
        [str(ruff), "check", "generated"], cwd=ROOT, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout


def test_markdown_uses_display_math_blocks():
    text = (ROOT / "derivation" / "out" / "motorcycle.md").read_text()
    assert text.count("$$") % 2 == 0 and text.count("$$") >= 2 * 20
    for heading in ("Kinetic energy", "Potential energy", "Rayleigh", "Equations of motion"):
        assert heading in text
    tex = (ROOT / "derivation" / "out" / "motorcycle.tex").read_text()
    assert tex.count(r"\begin{equation*}") == tex.count(r"\end{equation*}") >= 20


def test_the_derivation_package_loads_sympy_only_when_asked():
    """``python -m motoride.derivation.codegen`` restarts itself with a fixed hash seed
    before SymPy loads; a model file's names still import from the package."""
    code = (
        "import sys, motoride.derivation as d\n"
        "before = 'sympy' in sys.modules\n"
        "from motoride.derivation import Model, dynamicsymbols\n"
        "print(before, 'sympy' in sys.modules, Model.__name__, 'Model' in dir(d))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True", "Model", "True"]
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        import motoride.derivation

        motoride.derivation.nothing  # noqa: B018


def _printer_cases():
    """Expressions of every shipped model and a few edge cases, with the model's names."""
    import sympy as sp

    from motoride.derivation.lagrange import dynamicsymbols, t
    from motoride.derivation.models import available, load

    for name in available():
        model = load(name)
        names = model.latex_names
        for expr in (model.T, model.V, model.R):
            yield expr, names
        yield sp.Matrix(model.coordinates), names
        if model.nonlinear:  # its equations are M(q) q'' = f: no M, C, K
            continue
        derivation = model.derive()
        yield from ((expr, names) for expr in derivation.equations)
        for key in ("M", "C", "K", "K_u", "C_u"):
            yield getattr(derivation, key), names
    q, theta_r = dynamicsymbols("q theta_r")
    a = sp.Symbol("alpha_1")
    edge = [
        q.diff(t, 3) + q.diff(t, 4) + q.diff(t, 5),  # dots up to four, then d^5/dt^5
        q.diff(t) ** 2 + theta_r.diff(t, 2) ** 3 + theta_r**2 / q,
        sp.sin(q) * sp.exp(a * q.diff(t)) + sp.Abs(theta_r),
        sp.Function("f")(t, a) + sp.Function("g")(2 * t),  # not functions of time alone
        sp.Derivative(q**2, t) + sp.Derivative(sp.Function("f")(t, a), t),  # carried out, kept
        sp.Derivative(sp.Abs(q), t) + sp.Derivative(q, t, a) + sp.exp(q) ** 2,
    ]
    for expr in edge:
        yield expr, {}


def test_the_latex_printer_writes_what_sympy_mechanics_vlatex_writes():
    import sympy as sp
    from sympy.physics.vector.printing import vlatex

    from motoride.derivation.documents import latex_of

    for expr, names in _printer_cases():
        if isinstance(expr, sp.MatrixBase):
            expected = vlatex(expr, symbol_names=names, mat_str="bmatrix", mat_delim="")
        else:
            expected = vlatex(expr, symbol_names=names)
        assert latex_of(expr, names) == expected


def test_deriving_a_model_file_loads_neither_numpy_nor_sympy_physics(tmp_path):
    source = (ROOT / "derivation" / "models" / "quarter_car.py").read_text()
    model = tmp_path / "my_car.py"
    model.write_text(source.replace('"quarter_car"', '"my_car"'))
    code = (
        "import sys\n"
        "from motoride.derivation import codegen\n"
        f"text = codegen.module_text({str(model)!r})\n"
        "print(text.startswith(codegen.HEADER), 'numpy' in sys.modules,"
        " 'sympy.physics' in sys.modules)\n"
    )
    env = dict(os.environ, PYTHONHASHSEED="0")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.split() == ["True", "False", "False"]
