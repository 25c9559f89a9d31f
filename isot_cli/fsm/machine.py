"""Guarded transitions between switching states. Reads signals only, never the simulator."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from isot_cli.config.experiment import Guard, TransitionSpec


class TransitionEvent(NamedTuple):
    time: float  #: [s]
    source: str
    target: str
    cause: str  #: the transition's label, or its guards spelled out


def describe(guard: Guard) -> str:
    bound = f"> {guard.above:g}" if guard.above is not None else f"< {guard.below:g}"
    return f"{guard.signal} {bound}" + (f" for {guard.for_:g} s" if guard.for_ else "")


def holds(guard: Guard, value: float) -> bool:
    """NaN (signal not available) never satisfies a guard."""
    if value is None or math.isnan(value):
        return False
    if guard.above is not None:
        return value > guard.above
    assert guard.below is not None, "a guard has exactly one bound"
    return value < guard.below


class StateMachine:
    """The current state and the dwell timers of the guards leaving it. A transition fires on the first tick at
    which every guard of it has held continuously for its ``for`` time; transitions are tried in file order."""

    def __init__(self, transitions: Sequence[TransitionSpec], initial: str, t0: float = 0.0):
        """``transitions``: the rules (a task's ``transitions``, or a person's own); ``initial``: the state at
        ``t0`` [s]."""
        self.transitions = transitions
        self.state = initial
        self.entered = t0
        self._since: dict[tuple[int, int], float] = {}

    def update(self, t: float, signals: dict[str, float]) -> TransitionEvent | None:
        for i, transition in enumerate(self.transitions):
            if transition.from_ != self.state:
                continue
            ready = True
            for j, guard in enumerate(transition.when):
                key = (i, j)
                if holds(guard, signals.get(guard.signal, math.nan)):
                    start = self._since.setdefault(key, t)
                    ready = ready and t - start >= guard.for_ - 1e-12
                else:
                    self._since.pop(key, None)
                    ready = False
            if ready:
                cause = transition.cause or " and ".join(describe(g) for g in transition.when)
                event = TransitionEvent(t, self.state, transition.to, cause)
                self.state, self.entered = transition.to, t
                self._since.clear()
                return event
        return None
