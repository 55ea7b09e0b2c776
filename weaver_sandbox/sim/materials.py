"""Friction of Weaver's rubber feet on the ground materials of the paper's experiments: one table.

Each :class:`FrictionPair` is the coefficient of the *pair* (rubber foot on that surface, dry), static
``mu_static`` (largest tangential/normal force ratio before a sticking foot moves) and kinetic
``mu_kinetic`` (ratio while it slides), with the range the sources span and where the numbers come
from. The values come from tribology tables and tilt-board measurements, never from the paper's
incline limits (held-out validation). Rationale and caveats: D-034, docs/parameters.md.

How the world uses them (:mod:`weaver_sandbox.sim.contact`): Bullet multiplies the two bodies'
lateral friction coefficients, so a foot link set to a pair value on a terrain body whose own
coefficient is the scenario's ``terrain.friction`` gives ``pair value x terrain.friction``; with the
default 1.0 the effective coefficient is the table's pair value.

Which material a foot stands on: :func:`surface_for_segment` maps a terrain segment's ``surface``
label (the testbed's A-D) to a table key; outside any segment the ground is :data:`DEFAULT_SURFACE`
(the paper's lab floor and inclines are carpet).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType


@dataclass(frozen=True)
class FrictionPair:
    """Dry Coulomb friction of a rubber foot on one surface (dimensionless coefficients).

    ``*_range`` is the (low, high) the sources span; ``source`` names them; ``note`` says how the
    value was chosen from them.
    """

    surface: str
    mu_static: float
    mu_kinetic: float
    mu_static_range: tuple[float, float]
    mu_kinetic_range: tuple[float, float]
    source: str
    note: str

    def __post_init__(self) -> None:
        if not 0.0 < self.mu_kinetic <= self.mu_static:
            raise ValueError(f"{self.surface}: need 0 < mu_kinetic <= mu_static, got {self.mu_kinetic}, "
                             f"{self.mu_static}")
        for name, value, (low, high) in (("mu_static", self.mu_static, self.mu_static_range),
                                         ("mu_kinetic", self.mu_kinetic, self.mu_kinetic_range)):
            if not low <= value <= high:
                raise ValueError(f"{self.surface}: {name} {value} outside its range [{low}, {high}]")


#: Kinetic/static ratio of rubber on dry concrete (0.8 / 1.0, Serway & Beichner table 5.2), used for
#: surfaces whose sources give only a static (tilt-board) coefficient.
KINETIC_OVER_STATIC = 0.8

_SERWAY = ("Serway & Beichner, Physics for Scientists and Engineers, 5th ed., table 5.2 (rubber on concrete "
           "mu_s 1.0, mu_k 0.8); Engineering ToolBox, 'Friction and friction coefficients' (rubber on dry "
           "concrete, kinetic 0.6-0.85)")

#: The material table: surface key -> rubber-foot pair.
RUBBER_ON: MappingProxyType[str, FrictionPair] = MappingProxyType({
    "carpet": FrictionPair(
        "carpet", 1.3, 1.05, (1.0, 1.8), (0.8, 1.45),
        "FRC team 1640, 'DEWBOT VIII wheel friction coefficient testing' (2011): tilt-board static "
        "coefficients of rubber / nitrile treads on competition carpet 1.34-1.83 "
        "(team1640.com/wiki/index.php/DEWBOT_VIII_Wheel_Friction_Coefficient_Testing)",
        "static: the low end of the tread measurements, since a smooth rubber sphere keys less into the pile "
        "than a treaded wheel; the range reaches down to rubber on concrete (1.0). No kinetic measurement "
        "on carpet was found: mu_k = 0.8 x mu_s (KINETIC_OVER_STATIC)."),
    "wood": FrictionPair(
        "wood", 0.8, 0.65, (0.7, 0.95), (0.55, 0.8),
        "static coefficient tables reproduced on physics reference pages: hard rubber on dry wood ~0.7, soft "
        "rubber on dry wood ~0.95 (original source not traced)",
        "static: mid-range of hard and soft rubber; kinetic = 0.8 x static (KINETIC_OVER_STATIC)."),
    "concrete": FrictionPair(
        "concrete", 1.0, 0.8, (0.8, 1.2), (0.6, 0.85), _SERWAY,
        "the textbook pair; crumbled concrete of the testbed taken as dry concrete."),
    "sand": FrictionPair(
        "sand", 0.65, 0.55, (0.55, 0.75), (0.45, 0.65),
        "dry loose sand shears inside the grain layer before rubber slides on it: effective coefficient "
        "tan(angle of repose) with the usual 30-35 deg for dry sand (standard geotechnical range, not "
        "verified against a primary source here)",
        "no terrain builder models loose sand yet (the testbed's ground is rigid): listed for completeness."),
    "pebbles": FrictionPair(
        "pebbles", 0.8, 0.65, (0.6, 1.0), (0.5, 0.8), _SERWAY,
        "rubber on the rigid stones the builders place: taken as rubber on concrete lowered for smoother, "
        "water-worn stone; assumed, no direct measurement found. Grains rolling and shifting come from the "
        "stones' own dynamics in the simulation, not from this coefficient."),
    "river_stones": FrictionPair(
        "river_stones", 0.8, 0.65, (0.6, 1.0), (0.5, 0.8), _SERWAY,
        "as pebbles (smooth water-worn stone, assumed)."),
})

#: The surface outside every terrain segment: the paper's lab floor and inclines are carpet.
DEFAULT_SURFACE = "carpet"

#: Terrain segment ``surface`` labels (sim/terrain, the testbed's A-D) -> table key.
SEGMENT_SURFACES: MappingProxyType[str, str] = MappingProxyType({
    "wooden blocks": "wood",
    "gravel and pebbles": "pebbles",
    "fine gravel and small pebbles": "pebbles",
    "bigger stones, some movable": "river_stones",
})


def friction_pair(surface: str) -> FrictionPair:
    """The table's pair for ``surface`` (a :data:`RUBBER_ON` key); ValueError naming the known keys."""
    try:
        return RUBBER_ON[surface]
    except KeyError:
        raise ValueError(f"unknown surface {surface!r}; known: {', '.join(sorted(RUBBER_ON))}") from None


def surface_for_segment(label: str) -> str:
    """Table key of a terrain segment's ``surface`` label; ValueError for a label the table lacks."""
    try:
        return SEGMENT_SURFACES[label]
    except KeyError:
        raise ValueError(f"terrain segment surface {label!r} has no friction pair; known: "
                         f"{', '.join(sorted(SEGMENT_SURFACES))}") from None
