"""The C target, compiled by the system's C compiler, against the numpy modules.

Each shipped model's C code is written by ``motoride.export.write_code``, compiled
with ``cc -Wall -Werror -std=c99`` together with a driver written here (it fills the
parameter struct field by field from the command line and prints every matrix), and
its numbers compared with the generated numpy module's at random parameters.
"""

from __future__ import annotations

import importlib
import shutil
import subprocess

import numpy as np
import pytest

import motoride
from motoride.export import write_code
from motoride.generated import MODELS as SHIPPED
from motoride.models.loading import generated_module
from motoride.models.nonlinear import is_nonlinear

MODELS = tuple(n for n in SHIPPED if not is_nonlinear(generated_module(n)))
"""The shipped linear models: the code targets refuse a non-linear one (tested apart)."""

CC = shutil.which("cc")
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (cc) on this machine")

MATRICES = (
    ("mass_matrix", "M"),
    ("damping_matrix", "C"),
    ("stiffness_matrix", "K"),
    ("input_stiffness_matrix", "K_u"),
    ("input_damping_matrix", "C_u"),
    ("input_positions", "x_u"),
    ("output_state_matrix", "C_y"),
    ("output_input_matrix", "D_y"),
    ("gravity_force", "F_g"),
)


def _driver(name: str, module) -> str:
    """A C program: parameters from argv in PARAMETERS order, every matrix printed."""
    upper = name.upper()
    lines = [
        "#include <stdio.h>",
        "#include <stdlib.h>",
        f'#include "{name}.h"',
        "static void show(const char *key, const double *x, int count) {",
        '    int i; printf("%s", key);',
        '    for (i = 0; i < count; i++) printf(" %.17g", x[i]);',
        '    printf("\\n");',
        "}",
        "int main(int argc, char **argv) {",
        f"    {name}_parameters p;",
        f"    static double out[4 * {upper}_N * ({upper}_N + {upper}_M + {upper}_P) + 64];",
        f"    {name}_default_parameters(&p);",
        f"    if (argc != 1 && argc != {len(module.PARAMETERS) + 1}) return 3;",
        "    if (argc > 1) {",
    ]
    lines += [
        f"        p.{row[0]} = strtod(argv[{k + 1}], NULL);"
        for k, row in enumerate(module.PARAMETERS)
    ]
    lines.append("    }")
    matrices = module.matrices(**{row[0]: row[3] for row in module.PARAMETERS})
    for function, key in MATRICES:
        size = matrices[key].size
        lines.append(f'    {name}_{function}(&p, out); show("{key}", out, {size});')
    lines += [
        f"    if ({name}_state_space(&p, out, out + 4 * {upper}_N * {upper}_N)) return 4;",
        f'    show("A", out, 4 * {upper}_N * {upper}_N);',
        f'    show("B", out + 4 * {upper}_N * {upper}_N, 4 * {upper}_N * {upper}_M);',
    ]
    if module.GRAVITY is not None:
        lines += [
            f"    if ({name}_static_loads(&p, out)) return 5;",
            f'    show("loads", out, {len(module.WHEELS)});',
        ]
    lines += ["    return 0;", "}", ""]
    return "\n".join(lines)


FAST = "quarter_car"
"""The one model whose C code is compiled in the quick loop; every other is slow."""


@pytest.fixture(
    scope="module",
    params=[
        name if name == FAST else pytest.param(name, marks=pytest.mark.slow) for name in MODELS
    ],
)
def program(request, tmp_path_factory):
    """(model name, numpy module, path of the compiled driver)."""
    name = request.param
    folder = tmp_path_factory.mktemp(f"c_{name}")
    written = write_code(name, "c", folder)
    assert sorted(written["written"]) == [f"{name}.c", f"{name}.h"]
    module = importlib.import_module(f"motoride.generated.{name}")
    (folder / "driver.c").write_text(_driver(name, module))
    binary = folder / "driver"
    compiled = subprocess.run(
        [CC, "-Wall", "-Werror", "-std=c99", "-O2", "-o", str(binary)]
        + [str(folder / f"{name}.c"), str(folder / "driver.c"), "-lm"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert compiled.returncode == 0, compiled.stderr
    return name, module, binary


def _run(binary, values=()) -> dict[str, np.ndarray]:
    done = subprocess.run(
        [str(binary), *(repr(float(v)) for v in values)],
        capture_output=True,
        text=True,
        check=True,
    )
    rows = [line.split() for line in done.stdout.splitlines()]
    return {row[0]: np.array([float(x) for x in row[1:]]) for row in rows}


def _random_parameters(module, rng) -> dict[str, float]:
    """Every parameter drawn around its default: positive ones within a factor of 2,
    zero dampings up to 500 N s/m, angles in [0, 60) deg, positions of either sign."""
    values = {}
    for name, kind, _, default, _ in module.PARAMETERS:
        if kind == "angle_deg":
            values[name] = rng.uniform(0.0, 60.0)
        elif kind == "position":
            values[name] = rng.uniform(-1.0, 1.0)
        elif default == 0.0:
            values[name] = rng.uniform(0.0, 500.0)
        else:
            values[name] = default * rng.uniform(0.5, 2.0)
    return values


def test_the_defaults_are_the_tables(program):
    """With no arguments the struct holds the model file's defaults: the same matrices."""
    name, module, binary = program
    ours = _run(binary)
    theirs = module.matrices(**{row[0]: row[3] for row in module.PARAMETERS})
    for _, key in MATRICES:
        np.testing.assert_allclose(ours[key], theirs[key].ravel(), rtol=1e-14, atol=0)


def test_matrices_at_random_parameters(program):
    """M, C, K and every other matrix equal the numpy module's to 1e-14 relative."""
    name, module, binary = program
    rng = np.random.default_rng(20261220)
    for _ in range(5):
        values = _random_parameters(module, rng)
        ours = _run(binary, [values[row[0]] for row in module.PARAMETERS])
        theirs = module.matrices(**values)
        for _, key in MATRICES:
            expected = theirs[key].ravel()
            scale = np.abs(expected).max(initial=0.0)
            # Relative entry by entry; an entry that cancels to near zero, relative to its
            # matrix's largest.
            np.testing.assert_allclose(
                ours[key], expected, rtol=1e-14, atol=1e-14 * scale, err_msg=f"{name} {key}"
            )


def test_state_space_and_static_loads(program):
    """A, B (C's own elimination) and the static loads agree with motoride's (LAPACK)."""
    name, module, binary = program
    rng = np.random.default_rng(7)
    values = _random_parameters(module, rng)
    ours = _run(binary, [values[row[0]] for row in module.PARAMETERS])
    model = motoride.model(name, **values)
    ss = model.state_space()
    for key, theirs in (("A", ss.A), ("B", ss.B)):
        scale = np.abs(theirs).max()
        np.testing.assert_allclose(ours[key], theirs.ravel(), rtol=1e-12, atol=1e-12 * scale)
    if module.GRAVITY is not None:
        loads = model.static_loads
        expected = np.array([loads[w[0]] for w in module.WHEELS])
        np.testing.assert_allclose(ours["loads"], expected, rtol=1e-12)
        # The loads carry the whole weight (an independent check of the static solve).
        weight = module.GRAVITY * sum(
            values[row[0]] for row in module.PARAMETERS if row[1] == "mass"
        )
        np.testing.assert_allclose(ours["loads"].sum(), weight, rtol=1e-12)
