"""Table 1 of the castor-angle paper, read from the paper's own text, against what the
motorcycle models (linear and non-linear) and the paper's road and study take from it.

The two model files share one declaration of Table 1 (the non-linear one takes the
linear one's); this reads every value and unit of the printed table and finds it in both
generated models, so neither can drift from the paper.
"""

from __future__ import annotations

import pytest
from conftest import paper_text

import motoride

SYMBOLS = {
    # printed symbol (as the text's extraction spells it) -> the models' parameter
    "m_{usf}": "m_usf",
    "m_{usr}": "m_usr",
    "m_s": "m_s",
    "m_v": "m_v",
    "$I_{y,g}$": "I_yg",
    "k_1": "k_1",
    "c_1": "c_1",
    "k_{sr}": "k_sr",
    "C _{sr}": "c_sr",
    "а": "a",  # a Cyrillic letter in the extracted text
    "b": "b",
    "k_{tf}": "k_tf",
    "k_{tr}": "k_tr",
    "k_v": "k_v",
    "c_v": "c_v",
    "m_h": "m_h",
    "k _h": "k_h",
    "c_h": "c_h",
}
"""Every row of Table 1 that is a parameter of the motorcycle, by its printed symbol."""


def printed_table() -> dict[str, tuple[str, str]]:
    """Table 1 as the paper prints it: printed symbol -> (unit, value), both as text."""
    text = paper_text()
    head = text.index("Parameter\tDefinition\tValue")
    rows = text[head : text.index("Table 1.", head)].strip().splitlines()[1:]
    table = {}
    for row in rows:
        name, symbol, value = row.split("\t")
        table[symbol] = (name.rsplit(",", 1)[1], value)
    return table


def same_unit(printed: str, ours: str) -> bool:
    """Units equal but for spacing and the superscript (``kgm ²`` is ``kg m^2``)."""

    def plain(unit: str) -> str:
        return unit.replace("²", "^2").replace(" ", "")

    return plain(printed) == plain(ours)


@pytest.fixture(scope="module")
def table():
    return printed_table()


@pytest.mark.parametrize("name", ["motorcycle", "motorcycle_nonlinear"])
def test_every_parameter_of_table_1_is_the_models_default_in_its_unit(table, name):
    specs = motoride.model(name).parameter_specs
    assert set(SYMBOLS) <= set(table)
    for symbol, parameter in SYMBOLS.items():
        unit, value = table[symbol]
        assert specs[parameter].default == float(value), (name, parameter)
        assert same_unit(unit, specs[parameter].unit), (name, parameter, unit)
    # the seat, l = 0.25 m from the centre of mass, behind it as the matrices (16) place it
    unit, value = table["l"]
    assert specs["x_v"].default == -float(value) and same_unit(unit, specs["x_v"].unit)


def test_the_two_models_share_every_declaration_but_two_meanings():
    linear = motoride.model("motorcycle").parameter_specs
    nonlinear = motoride.model("motorcycle_nonlinear").parameter_specs
    shared = [p for p in linear if p in nonlinear]
    assert set(SYMBOLS.values()) | {"x_v", "castor_deg", "c_tf", "c_tr"} <= set(shared)
    for p in shared:
        a, b = linear[p], nonlinear[p]
        assert (a.kind, a.unit, a.default) == (b.kind, b.unit, b.default), p
    differ = {p for p in shared if linear[p].meaning != nonlinear[p].meaning}
    assert differ == {"m_usf", "k_sr"}


def test_the_papers_road_record_and_rear_inclination_are_table_1s(table):
    from motoride.paper.castor import GAMMA_DEG
    from motoride.simulation.drive import T_END

    road = motoride.Sine()
    assert road.xi_0 == float(table["ξ_0"][1])
    assert road.wavelength == float(table["Ĺ"][1])
    assert road.speed == float(table["V"][1])
    assert T_END == float(table["t"][1])
    assert GAMMA_DEG == float(table["γ"][1])
