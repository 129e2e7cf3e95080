"""Autopilot personas of the SITL: how the simulated drone answers as FLOAT, PX4 or ArduPilot.

One place to add an autopilot: write its persona (a `Persona` subclass) and list it in `PERSONAS`;
its mode table and ground-side rules live in `floatgs.link.autopilots`.
"""

from __future__ import annotations

from floatgs.link.personas.ardupilot import ArduPilotPersona
from floatgs.link.personas.base import Persona
from floatgs.link.personas.float import FloatPersona
from floatgs.link.personas.px4 import Px4Persona

PERSONAS: dict[str, type[Persona]] = {p.autopilot.key: p for p in (FloatPersona, Px4Persona, ArduPilotPersona)}


def persona_class(name: str) -> type[Persona]:
    try:
        return PERSONAS[name]
    except KeyError:
        raise ValueError(f"autopilot {name!r}: expected one of {', '.join(PERSONAS)}") from None
