"""The switching state machine (paper Fig. 3A, Algorithm 1): guards over named signals, with dwell times."""

from isot_cli.fsm.machine import StateMachine, TransitionEvent

__all__ = ["StateMachine", "TransitionEvent"]
