"""The torsional model: inertias joined by elements, driven by excitations (docs/architecture.md, "Layers").

A Model is immutable data. It is assembled (solvers/assembly.py) into flat arrays that one compiled
kernel integrates. Building a model validates it: unknown nodes, duplicate names, inconsistent gear
ratios and unphysical values raise errors that name the offending parameter.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ..errors import ModelError, ParameterError
from . import validation as v
from .elements import GROUND, Element, NormalForce, TwoNode
from .excitations import PrescribedMotion, TorqueExcitation


@dataclass(frozen=True, kw_only=True)
class Inertia:
    """A rotating inertia J [kg·m²] with its rest (initial) angle [rad] relative to the reference."""

    name: str
    inertia: float
    angle0: float = 0.0
    description: str = ""

    def __post_init__(self) -> None:
        v.name_ok("inertia.name", self.name)
        if self.name == GROUND:
            raise ParameterError("inertia.name", f"'{GROUND}' is reserved for the fixed frame", self.name)
        object.__setattr__(self, "inertia", v.positive(f"{self.name}.inertia", self.inertia))
        object.__setattr__(self, "angle0", v.finite(f"{self.name}.angle0", self.angle0))


@dataclass(frozen=True, kw_only=True)
class Model:
    """A torsional network.

    speed: the mean (reference) speed Ω of the root node [rad/s]; every node turns at n·Ω on average,
    n its speed ratio from the gear ratios. speed_ramp: dΩ/dt [rad/s²] for run-ups. The DMF's
    centrifugal effects use n·Ω (the issue's "the DMF spins at its mean speed"); with
    centrifugal="absolute" the friction normal forces use the node's absolute speed instead (engine
    start and stop, run at zero reference speed, where the mean speed is the unknown).
    """

    name: str
    inertias: tuple[Inertia, ...]
    elements: tuple[Element, ...] = ()
    motions: tuple[PrescribedMotion, ...] = ()
    torques: tuple[TorqueExcitation, ...] = ()
    speed: float = 0.0
    speed_ramp: float = 0.0
    root: str | None = None
    description: str = ""
    signals: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    centrifugal: str = "reference"

    def __post_init__(self) -> None:
        object.__setattr__(self, "inertias", tuple(self.inertias))
        object.__setattr__(self, "elements", tuple(self.elements))
        object.__setattr__(self, "motions", tuple(self.motions))
        object.__setattr__(self, "torques", tuple(self.torques))
        object.__setattr__(self, "speed", v.finite("speed", self.speed))
        object.__setattr__(self, "speed_ramp", v.finite("speed_ramp", self.speed_ramp))
        if self.centrifugal not in ("reference", "absolute"):
            raise ParameterError("centrifugal", "must be 'reference' or 'absolute'", self.centrifugal)
        self._check()

    # ------------------------------------------------------------------ structure
    @property
    def node_names(self) -> tuple[str, ...]:
        return tuple(i.name for i in self.inertias)

    def inertia(self, name: str) -> Inertia:
        for i in self.inertias:
            if i.name == name:
                return i
        raise ModelError(f"no inertia named {name!r}; the model has {', '.join(self.node_names)}")

    def element(self, name: str) -> Element:
        for e in self.elements:
            if e.name == name:
                return e
        raise ModelError(f"no element named {name!r}; the model has {', '.join(e.name for e in self.elements)}")

    @property
    def prescribed_nodes(self) -> tuple[str, ...]:
        return tuple(m.node for m in self.motions)

    @property
    def free_nodes(self) -> tuple[str, ...]:
        p = set(self.prescribed_nodes)
        return tuple(n for n in self.node_names if n not in p)

    def _check(self) -> None:
        names = [i.name for i in self.inertias]
        if not names:
            raise ModelError("a model needs at least one inertia")
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ModelError(f"duplicate inertia names: {sorted(dup)}")
        enames = [e.name for e in self.elements]
        dup = {n for n in enames if enames.count(n) > 1}
        if dup:
            raise ModelError(f"duplicate element names: {sorted(dup)}")
        clash = set(enames) & set(names)
        if clash:
            raise ModelError(f"names used for both an inertia and an element: {sorted(clash)}")
        known = set(names) | {GROUND}
        for e in self.elements:
            for n in e.nodes():
                if n not in known:
                    raise ParameterError(f"{e.name}.node", f"unknown node {n!r}; known nodes: {', '.join(names)}", n)
            normal = getattr(e, "normal", None)
            if isinstance(normal, NormalForce):
                for tap in normal.taps:
                    if tap.element not in enames:
                        raise ParameterError(
                            f"{e.name}.normal.taps", f"unknown spring element {tap.element!r}", tap.element
                        )
        seen = set()
        for m in self.motions:
            if m.node not in names:
                raise ParameterError("motion.node", f"unknown node {m.node!r}", m.node)
            if m.node in seen:
                raise ModelError(f"node {m.node!r} has two prescribed motions")
            seen.add(m.node)
        for t in self.torques:
            if t.node not in names:
                raise ParameterError("torque.node", f"unknown node {t.node!r}", t.node)
            if t.node in seen:
                raise ModelError(f"node {t.node!r} is prescribed: a torque on it has no effect")
        if self.root is not None and self.root not in names:
            raise ParameterError("root", f"unknown node {self.root!r}", self.root)
        self.speed_ratios()  # raises on inconsistent gear loops

    def speed_ratios(self) -> dict[str, float]:
        """Mean speed of each node relative to the root, from the elements' transmission ratios."""
        root = self.root or self.inertias[0].name
        ratio = {root: 1.0}
        adj: dict[str, list[tuple[str, float]]] = {n: [] for n in self.node_names}
        for e in self.elements:
            if isinstance(e, TwoNode) and e.b != GROUND:
                adj[e.a].append((e.b, 1.0 / e.ratio))
                adj[e.b].append((e.a, e.ratio))
            elif not isinstance(e, TwoNode):
                ns = e.nodes()
                for x in ns[1:]:
                    adj[ns[0]].append((x, 1.0))
                    adj[x].append((ns[0], 1.0))
        stack = [root]
        while stack:
            n = stack.pop()
            for m, f in adj[n]:
                want = ratio[n] * f
                if m not in ratio:
                    ratio[m] = want
                    stack.append(m)
                elif abs(ratio[m] - want) > 1e-9 * max(1.0, abs(want)):
                    raise ModelError(f"inconsistent gear ratios around node {m!r}: {ratio[m]:g} vs {want:g}")
        for n in self.node_names:  # unconnected nodes turn with the root
            ratio.setdefault(n, 1.0)
        return ratio

    # ------------------------------------------------------------------ edits (return new models)
    def replace(self, **changes: Any) -> Model:
        return dataclasses.replace(self, **changes)

    def with_speed(self, speed: float, *, ramp: float | None = None) -> Model:
        return dataclasses.replace(self, speed=speed, speed_ramp=self.speed_ramp if ramp is None else ramp)

    def with_elements(self, *added: Element) -> Model:
        return dataclasses.replace(self, elements=self.elements + tuple(added))

    def with_motions(self, *motions: PrescribedMotion) -> Model:
        nodes = {m.node for m in motions}
        kept = tuple(m for m in self.motions if m.node not in nodes)
        torques = tuple(t for t in self.torques if t.node not in nodes)
        return dataclasses.replace(self, motions=kept + tuple(motions), torques=torques)

    def free(self, node: str) -> Model:
        """Remove the prescribed motion of `node` (it becomes a free inertia)."""
        return dataclasses.replace(self, motions=tuple(m for m in self.motions if m.node != node))
