"""Model registry: ``get_model("fixed_hip")``, ``"fixed_ankle"``, ``"extended"``."""
from __future__ import annotations

import dataclasses
import importlib

from .base import Model

MODEL_NAMES = ("fixed_hip", "fixed_ankle", "extended")
_MODULES = {"fixed_hip": ".fixed_hip", "fixed_ankle": ".fixed_ankle", "extended": ".extended"}


def canonical_name(name: str) -> str:
    key = str(name).strip().lower().replace("-", "_").replace(" ", "_")
    if key not in _MODULES:
        raise ValueError(f"model must be one of {', '.join(MODEL_NAMES)}, got {name!r}")
    return key


_SPECIALISED = {"extended": "._engine_extended"}
_CACHE: dict = {}


def get_model(name) -> Model:
    """The :class:`Model` called ``name`` (a :class:`Model` passes through).

    Models whose file does not bind its own specialised integrators get the
    generated ones (``frontal/dynamics/models/_engine_<module>.py``, see
    :data:`frontal.dynamics.engine.SPECIALISED`) attached here.
    """
    if isinstance(name, Model):
        return name
    key = canonical_name(name)
    if key in _CACHE:
        return _CACHE[key]
    try:
        mod = importlib.import_module(_MODULES[key], __name__)
    except ModuleNotFoundError as exc:  # extended model not built yet
        raise ValueError(f"model {key!r} is not available: {exc}") from None
    model = mod.MODEL
    if model.integrate is None and key in _SPECIALISED:
        eng = importlib.import_module(_SPECIALISED[key], __name__)
        model = dataclasses.replace(model, integrate=eng.integrate,
                                    integrate_variational=eng.integrate_variational,
                                    guards_along=eng.guards_along)
    _CACHE[key] = model
    return model


__all__ = ["Model", "MODEL_NAMES", "get_model", "canonical_name"]
