"""The protocol every model offers the engine and the analysis code.

A model is a :class:`Model`: three compiled functions for the engine
(:mod:`frontal.dynamics.engine` documents their contract) plus a few Python helpers.
A new model is a new file that builds one of these; nothing that calls
models changes.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable


@dataclass(frozen=True)
class Model:
    """A hybrid frontal-plane model.

    Attributes
    ----------
    name : str
        ``"fixed_hip"``, ``"fixed_ankle"`` or ``"extended"``.
    rhs, guards, reset : numba functions
        The engine contract (see :mod:`frontal.dynamics.engine`). In single support
        (phase 0) the first three guards are touchdown (swing-foot height),
        flight (stance leg force) and fall (60 deg minus the tilt), in that
        order: the Poincare map checks them at the section.
    variant : int
        Member of a model family, stored in the packed parameters.
    state_names : tuple of str
        Names of the state entries in single support (the section state).
    section_dim : int
        Length of the Poincare-section state.
    initial_state : callable
        ``initial_state(params, omega, p) -> y`` a rough section state.
    kinematics : callable
        ``kinematics(y, phase, p) -> (torso_x, torso_y, foot_x, foot_y)`` in the
        canonical frame (stance foot at the origin, swing leg on the +x side).
    default_gains : callable
        ``default_gains(params, control) -> dict`` of engine gains; ``control``
        is ``None`` (passive) or a dict of user gains.
    energy : callable or None
        ``energy(y, p) -> (kinetic, potential)`` in single support.
    points : callable or None
        ``points(y, phase, p) -> dict`` of canonical-frame positions
        (``stance_hip``, ``swing_hip``, ``torso``, ``swing_foot``; and any
        others, e.g. leg masses) as (x, y) pairs, for drawing.
    forces : callable or None
        ``forces(phase, t, y, psi, p) -> (F_stance, F_swing)`` leg forces (N).
    integrate : callable or None
        :func:`frontal.dynamics.engine.integrate` specialised to this model's functions
        (cacheable by numba, see ``frontal.dynamics.engine.SPECIALISED``); when
        ``None`` the generic engine is called with ``rhs, guards, reset``.
    integrate_variational : callable or None
        The same integrator on the state augmented with its sensitivity
        matrix (:mod:`frontal.dynamics.variational`), for exact Poincare Jacobians.
    guards_along : callable or None
        :func:`frontal.dynamics.engine.guards_along` specialised to this model's
        ``guards``: the guards at every point of a recorded run (event margins);
        when ``None`` the generic one is called with ``guards``.
    check : callable or None
        ``check(params)`` raises ``ValueError`` for parameters the model
        cannot represent (called when a map is built).
    """

    name: str
    rhs: Callable
    guards: Callable
    reset: Callable
    variant: int
    state_names: tuple
    section_dim: int
    initial_state: Callable
    kinematics: Callable
    default_gains: Callable
    energy: Callable | None = None
    points: Callable | None = None
    forces: Callable | None = None
    integrate: Callable | None = None
    integrate_variational: Callable | None = None
    guards_along: Callable | None = None
    check: Callable | None = None
    tilt_name: str = "theta"
    description: str = ""
    extra: dict = field(default_factory=dict)


_SHOOTING: dict = {}
"""Shooting tools handed down by the analysis layer (see :func:`register_shooting`)."""


def register_shooting(**tools) -> None:
    """Hand the model layer the analysis layer's shooting tools.

    :mod:`frontal.analysis.orbits` calls this when it is imported (importing
    :mod:`frontal` does) with ``MapContext``, ``newton``, ``settle`` and
    ``periodic_orbit``. A model whose ``initial_state`` has no cheap closed
    form (the extended model seeds by continuation from the fixed-hip cycle)
    looks them up with :func:`shooting`, so the model layer never imports the
    analysis layer.
    """
    _SHOOTING.update(tools)


def shooting(name: str):
    """The shooting tool ``name`` registered by :func:`register_shooting`."""
    try:
        return _SHOOTING[name]
    except KeyError:
        raise RuntimeError(f"shooting tool {name!r} is not registered: import frontal.analysis.orbits "
                           "(importing frontal does) before asking a model for a seeded "
                           "initial state") from None
