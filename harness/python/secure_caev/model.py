"""The FMU's vocabulary, read from its ``modelDescription.xml``: parameters, inputs and their
declared ranges, and what a scenario file may name.

The model core declares every parameter and input once (``caev_core::parameters``,
``caev_core::inputs``) and the FMU's model description is generated from those tables, so this
module types no name in: a scenario block is the first part of a dotted parameter name
(``battery`` of ``battery.anode.radius``), a nested table is a longer prefix
(``[battery.anode]``), and an attack channel is an input named ``attack.<channel>``.

    import secure_caev
    from secure_caev.model import Vocabulary
    vocab = Vocabulary.of(secure_caev.paths().fmu)
    vocab.blocks                       # ('cacc', 'vehicle', 'battery', ..., 'noise')
    vocab.attack_channels              # ('delta_a', 'delta_i')
    vocab.inputs["attack.delta_a"].min # the declared lower bound (-inf where none is declared)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

# Inputs named `attack.<channel>` are the attacker's channels.
ATTACK_PREFIX = "attack."


def _number(text: Any, default: float) -> float:
    return default if text is None else float(text)


@dataclass(frozen=True)
class Variable:
    """One scalar variable of the FMU: name, FMI type and causality, value reference, start and
    declared range (``-inf``/``inf`` where the model description declares none)."""

    name: str
    type: str
    causality: str
    value_reference: int
    unit: str | None
    start: float | None
    min: float
    max: float
    description: str

    @property
    def is_integer(self) -> bool:
        return self.type in ("Integer", "Enumeration", "Boolean")

    def range_text(self) -> str:
        return f"[{self.min:g}, {self.max:g}]"

    def in_range(self, value: float) -> bool:
        return self.min <= value <= self.max

    @classmethod
    def of(cls, v) -> "Variable":
        """From FMPy's ``ModelVariable``; a bound missing on the variable is taken from its
        declared type (``<TypeDefinitions>``) when that has one."""
        declared = getattr(v, "declaredType", None)
        lo = v.min if v.min is not None else getattr(declared, "min", None)
        hi = v.max if v.max is not None else getattr(declared, "max", None)
        start = None
        if v.start is not None and v.type != "String":
            start = float({"true": 1, "false": 0}.get(str(v.start), v.start))
        return cls(
            name=v.name,
            type=v.type,
            causality=v.causality,
            value_reference=v.valueReference,
            unit=v.unit if v.unit is not None else getattr(declared, "unit", None),
            start=start,
            min=_number(lo, -math.inf),
            max=_number(hi, math.inf),
            description=v.description or "",
        )


class Vocabulary:
    """Parameters and inputs of one FMU, in the order its model description declares them."""

    def __init__(self, model_description):
        self.model_description = model_description
        variables = [Variable.of(v) for v in model_description.modelVariables]
        self.variables = {v.name: v for v in variables}
        self.parameters = {v.name: v for v in variables if v.causality == "parameter"}
        self.inputs = {v.name: v for v in variables if v.causality == "input"}

    @classmethod
    def of(cls, fmu: str | Path) -> "Vocabulary":
        """The vocabulary of an ``.fmu`` (or of an unpacked ``modelDescription.xml``)."""
        from fmpy import read_model_description

        return cls(read_model_description(str(fmu)))

    @cached_property
    def blocks(self) -> tuple[str, ...]:
        """The scenario blocks: the first part of every dotted parameter name."""
        return tuple(dict.fromkeys(name.split(".", 1)[0] for name in self.parameters if "." in name))

    @cached_property
    def attack_channels(self) -> tuple[str, ...]:
        """The attack channels (``delta_a`` of the input ``attack.delta_a``)."""
        return tuple(n[len(ATTACK_PREFIX):] for n in self.inputs if n.startswith(ATTACK_PREFIX))

    def attack_input(self, channel: str) -> Variable:
        return self.inputs[ATTACK_PREFIX + channel]

    def parameters_under(self, prefix: str) -> list[str]:
        """The keys directly under a dotted prefix (``anode``, ``area``, … under ``battery``)."""
        keys = (n[len(prefix) + 1:].split(".", 1)[0] for n in self.parameters if n.startswith(prefix + "."))
        return list(dict.fromkeys(keys))

    def is_prefix(self, name: str) -> bool:
        """Whether `name` is a block or a nested table (a proper prefix of a parameter name)."""
        return any(n.startswith(name + ".") for n in self.parameters)

