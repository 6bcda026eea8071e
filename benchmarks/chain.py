"""An N-DOF chain model file for the derivation benchmarks and tests.

``chain_model_text(n)`` is the text of a model file ``chain_<n>.py``: masses
``m_1 .. m_n`` stacked in a line, mass 1 on a tyre (``k_1``, ``c_1``) over the
road ``xi``, mass i on mass i-1 through a spring ``k_i`` and a damper ``c_i``.
Its matrices have a closed form: M = diag(m), and K (C alike, with c) tridiagonal,
``K[i, i] = k_i + k_(i+1)`` (``k_i`` alone for the top mass), ``K[i, i+1] = -k_(i+1)``.
"""

from __future__ import annotations

from pathlib import Path

TEMPLATE = '''"""A chain of {n} masses on a tyre: mass 1 on the road, mass i on mass i-1.

All displacements positive up, from static equilibrium; the road height xi is the input.
"""

import sympy as sp

from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

z = dynamicsymbols("{coordinates}")
z = z if isinstance(z, list) else [z]
xi = dynamicsymbols("xi")
m = sp.symbols("{masses}", positive=True, seq=True)
k = sp.symbols("{stiffnesses}", positive=True, seq=True)
c = sp.symbols("{dampings}", positive=True, seq=True)
below = [xi, *z[:-1]]

MODEL = Model(
    name="{name}",
    title="{n}-DOF chain of masses on a tyre",
    source="a benchmark chain",
    conventions=__doc__,
    coordinates=tuple(z),
    coordinate_meanings=tuple(f"displacement of mass {{i + 1}}, m" for i in range({n})),
    inputs=(xi,),
    input_meanings=("road height under the tyre, m",),
    input_positions=(sp.Integer(0),),
    parameters=tuple(
        [Parameter(s, "mass", 10.0 + i, f"mass {{i + 1}}") for i, s in enumerate(m)]
        + [Parameter(s, "stiffness", 1e4 * (i + 2), f"spring {{i + 1}}") for i, s in enumerate(k)]
        + [Parameter(s, "damping", 100.0 + i, f"damper {{i + 1}}") for i, s in enumerate(c)]
    ),
    T=sum(m[i] * d(z[i]) ** 2 for i in range({n})) / 2,
    V=sum(k[i] * (z[i] - below[i]) ** 2 for i in range({n})) / 2,
    R=sum(c[i] * (d(z[i]) - d(below[i])) ** 2 for i in range({n})) / 2,
    wheels=(Wheel("wheel", z[0], xi, k[0], c[0], meaning="the tyre under mass 1"),),
    outputs=(Output("deflection", "top", z[-1] - z[0], "m", "top mass over mass 1, m"),),
    occupants=(Occupant("top", z=z[-1], meaning="the top mass"),),
)
'''


def chain_model_text(n: int) -> str:
    """The text of the model file ``chain_<n>.py`` (``n`` >= 1 masses)."""

    def names(letter: str) -> str:
        return " ".join(f"{letter}_{i + 1}" for i in range(n))

    return TEMPLATE.format(
        n=n,
        name=f"chain_{n}",
        coordinates=names("z"),
        masses=names("m"),
        stiffnesses=names("k"),
        dampings=names("c"),
    )


def write_chain_model(n: int, folder: Path) -> Path:
    """Write ``chain_<n>.py`` into ``folder``; returns its path."""
    path = Path(folder) / f"chain_{n}.py"
    path.write_text(chain_model_text(n))
    return path
