"""modelDescription.xml of the FMU of a linear model (FMI 2.0): its variables and structure.

One :class:`Variable` per parameter, road input (heights, then rates), state, state
derivative, output and (with gravity) static tyre load, in value-reference order; the
value reference of each is its position, as ``fmi2.c`` reads them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from motoride import __version__
from motoride.errors import ExportError
from motoride.models.linear import LinearModel

__all__ = [
    "VERSION",
    "VERSIONS",
    "Variable",
    "identifier",
    "model_description",
    "model_description_3",
    "variables",
]

VERSIONS = ("2.0", "3.0")
"""The FMI versions an FMU is written for."""

VERSION = "2.0"
"""The FMI version written unless another is asked for (Python and ``motoride export``)."""


@dataclass(frozen=True)
class Variable:
    """One variable of the FMU, as modelDescription.xml lists it."""

    name: str
    causality: str
    variability: str
    unit: str
    description: str
    start: float | None = None
    initial: str | None = None
    derivative: int | None = None  # 1-based index of the state this is the derivative of
    bounds: tuple[float, float] | None = None


def identifier(model: LinearModel) -> str:
    """The model's C identifier (the FMU's modelIdentifier)."""
    name = re.sub(r"\W", "_", model.name, flags=re.ASCII)
    return name if re.match(r"[A-Za-z_]", name) else f"model_{name}"


def variables(model: LinearModel) -> tuple[Variable, ...]:
    """Every variable of the FMU of ``model``, in value-reference order (the value
    reference of each is its position)."""
    if model.shape:
        raise ExportError(
            f"an FMU is made of one parameter set, not a batch of shape {model.shape}: "
            "pick one member (model.member(i))"
        )
    found: list[Variable] = []
    for name, spec in model.parameter_specs.items():
        lower, _, upper, _ = spec.bounds
        found.append(
            Variable(
                name,
                "parameter",
                "tunable",
                spec.unit,
                f"{spec.meaning}; allowed: {spec.allowed}",
                float(model.parameters[name]),
                "exact",
                bounds=(lower, upper),
            )
        )
    under = {wheel.input: wheel.meaning for wheel in model.wheels}  # "front wheel"
    for rate in (False, True):
        for u in model.inputs:
            where = under.get(u, f"input {u}").removeprefix("the ")
            meaning = f"road height under the {where}, m"
            found.append(
                Variable(
                    f"{u}_dot" if rate else u,
                    "input",
                    "continuous",
                    "m/s" if rate else "m",
                    f"rate of the {meaning[:-3]}, m/s" if rate else meaning,
                    0.0,
                )
            )
    states = model.state_space().states
    n = model.n
    for k, name in enumerate(states):
        quantity = "velocity" if k >= n else "displacement"
        q = model.coordinates[k % n]
        found.append(
            Variable(
                name,
                "local",
                "continuous",
                model.unit(quantity, q),
                f"{quantity} of {model.coordinate_meaning(q)} (a state)",
                0.0,
                "exact",
            )
        )
    first_state = len(found) - 2 * n
    for k, name in enumerate(states):
        quantity = "acceleration" if k >= n else "velocity"
        q = model.coordinates[k % n]
        found.append(
            Variable(
                f"der({name})",
                "local",
                "continuous",
                model.unit(quantity, q),
                f"derivative of {name}",
                initial="calculated",
                derivative=first_state + k + 1,
            )
        )
    for name in model.output_names():
        found.append(
            Variable(
                name,
                "output",
                "continuous",
                model.output_unit(name),
                model.output_meaning(name),
                initial="calculated",
            )
        )
    if model.has_gravity:
        for wheel in model.wheels:
            found.append(
                Variable(
                    f"static_load:{wheel.name}",
                    "calculatedParameter",
                    "tunable",
                    "N",
                    f"static load of the {wheel.name} tyre under gravity, N",
                    initial="calculated",
                )
            )
    names = [v.name for v in found]
    if len(set(names)) != len(names):
        twice = sorted({name for name in names if names.count(name) > 1})
        raise ExportError(
            f"model {model.name} cannot be an FMU: the variable name(s) {', '.join(twice)} "
            "would appear twice (a parameter named like a coordinate or an input)"
        )
    return tuple(found)


def _number(value: float) -> str:
    return repr(float(value))


def model_description(model: LinearModel, guid: str, sources: Sequence[str] = ("fmi2.c",)) -> str:
    """The text of modelDescription.xml of the FMU of ``model`` (FMI 2.0); ``sources``:
    the C files in its ``sources/`` to compile."""
    name = identifier(model)
    listed = variables(model)
    units = sorted({v.unit for v in listed if v.unit})
    files = [
        "    <SourceFiles>",
        *(f"      <File name={quoteattr(name)}/>" for name in sources),
        "    </SourceFiles>",
    ]
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<fmiModelDescription",
        '  fmiVersion="2.0"',
        f"  modelName={quoteattr(model.name)}",
        f"  guid={quoteattr(guid)}",
        f"  description={quoteattr(model.title)}",
        f'  generationTool="motoride {__version__}"',
        '  variableNamingConvention="flat"',
        '  numberOfEventIndicators="0">',
        f"  <ModelExchange modelIdentifier={quoteattr(name)}"
        ' completedIntegratorStepNotNeeded="true" canGetAndSetFMUstate="false"'
        ' canSerializeFMUstate="false" providesDirectionalDerivative="false">',
        *files,
        "  </ModelExchange>",
        f"  <CoSimulation modelIdentifier={quoteattr(name)}"
        ' canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true"'
        ' maxOutputDerivativeOrder="0" canGetAndSetFMUstate="false"'
        ' canSerializeFMUstate="false" providesDirectionalDerivative="false">',
        *files,
        "  </CoSimulation>",
        *_common(units),
    ]
    for vr, v in enumerate(listed):
        real = _value_attributes(v, v.derivative)  # the state's index (from 1)
        lines.append(f"    <!-- index {vr + 1} -->")
        lines.append(f"    <ScalarVariable {' '.join(_attributes(vr, v))}>")
        lines.append(f"      <Real {' '.join(real)}/>".replace(" />", "/>"))
        lines.append("    </ScalarVariable>")
    lines.append("  </ModelVariables>")
    index = {v.name: k + 1 for k, v in enumerate(listed)}
    outputs = [index[v.name] for v in listed if v.causality == "output"]
    derivatives = [index[v.name] for v in listed if v.derivative is not None]
    unknown = sorted(
        outputs
        + derivatives
        + [index[v.name] for v in listed if v.causality == "calculatedParameter"]
    )
    lines.append("  <ModelStructure>")
    for tag, indices in (
        ("Outputs", outputs),
        ("Derivatives", derivatives),
        ("InitialUnknowns", unknown),
    ):
        lines.append(f"    <{tag}>")
        lines.extend(f'      <Unknown index="{k}"/>' for k in indices)
        lines.append(f"    </{tag}>")
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def _attributes(vr: int, v: Variable) -> list[str]:
    """A variable's name, value reference, description, causality, variability and
    initial, as either version writes them."""
    attributes = [
        f"name={quoteattr(v.name)}",
        f'valueReference="{vr}"',
        f"description={quoteattr(v.description)}",
        f'causality="{v.causality}"',
        f'variability="{v.variability}"',
    ]
    if v.initial is not None:
        attributes.append(f'initial="{v.initial}"')
    return attributes


def _value_attributes(v: Variable, derivative: int | None) -> list[str]:
    """A real variable's unit, start, ``derivative`` (the state it is the derivative of,
    as the version names it) and bounds."""
    attributes = []
    if v.unit:
        attributes.append(f"unit={quoteattr(v.unit)}")
    if v.start is not None:
        attributes.append(f'start="{_number(v.start)}"')
    if derivative is not None:
        attributes.append(f'derivative="{derivative}"')
    if v.bounds is not None:
        lower, upper = v.bounds
        if math.isfinite(lower):
            attributes.append(f'min="{_number(lower)}"')
        if math.isfinite(upper):
            attributes.append(f'max="{_number(upper)}"')
    return attributes


def _common(units: Sequence[str]) -> list[str]:
    """The unit definitions, log categories and default experiment (either version)."""
    return [
        "  <UnitDefinitions>",
        *(f"    <Unit name={quoteattr(unit)}/>" for unit in units),
        "  </UnitDefinitions>",
        "  <LogCategories>",
        '    <Category name="logStatusError" description="a call that failed, and why"/>',
        '    <Category name="logAll" description="everything"/>',
        "  </LogCategories>",
        '  <DefaultExperiment startTime="0.0" stopTime="10.0"/>',
        "  <ModelVariables>",
    ]


def model_description_3(model: LinearModel, guid: str) -> str:
    """The text of modelDescription.xml of the FMU of ``model`` for FMI 3.0: the same
    variables and value references, and the independent variable ``time`` after them."""
    name = identifier(model)
    listed = variables(model)
    units = sorted({v.unit for v in listed if v.unit} | {"s"})
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<fmiModelDescription",
        '  fmiVersion="3.0"',
        f"  modelName={quoteattr(model.name)}",
        f"  instantiationToken={quoteattr(guid)}",
        f"  description={quoteattr(model.title)}",
        f'  generationTool="motoride {__version__}"',
        '  variableNamingConvention="flat">',
        f"  <ModelExchange modelIdentifier={quoteattr(name)}"
        ' needsCompletedIntegratorStep="false" canGetAndSetFMUState="false"'
        ' canSerializeFMUState="false"/>',
        f"  <CoSimulation modelIdentifier={quoteattr(name)}"
        ' canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="false"'
        ' canSerializeFMUState="false"/>',
        *_common(units),
    ]
    for vr, v in enumerate(listed):
        state = None if v.derivative is None else v.derivative - 1  # the state's reference
        attributes = _attributes(vr, v) + _value_attributes(v, state)
        lines.append(f"    <Float64 {' '.join(attributes)}/>")
    lines.append(
        f'    <Float64 name="time" valueReference="{len(listed)}" causality="independent"'
        ' variability="continuous" unit="s" description="simulation time"/>'
    )
    lines.append("  </ModelVariables>")
    outputs = [vr for vr, v in enumerate(listed) if v.causality == "output"]
    derivatives = [vr for vr, v in enumerate(listed) if v.derivative is not None]
    calculated = [vr for vr, v in enumerate(listed) if v.causality == "calculatedParameter"]
    lines.append("  <ModelStructure>")
    lines.extend(f'    <Output valueReference="{vr}"/>' for vr in outputs)
    lines.extend(f'    <ContinuousStateDerivative valueReference="{vr}"/>' for vr in derivatives)
    lines.extend(
        f'    <InitialUnknown valueReference="{vr}"/>'
        for vr in sorted(outputs + derivatives + calculated)
    )
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"
