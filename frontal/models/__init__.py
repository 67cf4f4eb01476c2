"""Model registry: ``get_model("fixed_hip")``, ``"fixed_ankle"``, ``"extended"``."""
from __future__ import annotations

import importlib

from .base import Model

MODEL_NAMES = ("fixed_hip", "fixed_ankle", "extended")
_MODULES = {"fixed_hip": ".fixed_hip", "fixed_ankle": ".fixed_ankle", "extended": ".extended"}


def canonical_name(name: str) -> str:
    key = str(name).strip().lower().replace("-", "_").replace(" ", "_")
    if key not in _MODULES:
        raise ValueError(f"model must be one of {', '.join(MODEL_NAMES)}, got {name!r}")
    return key


def get_model(name) -> Model:
    """The :class:`Model` called ``name`` (a :class:`Model` passes through)."""
    if isinstance(name, Model):
        return name
    key = canonical_name(name)
    try:
        mod = importlib.import_module(_MODULES[key], __name__)
    except ModuleNotFoundError as exc:  # extended model not built yet
        raise ValueError(f"model {key!r} is not available: {exc}") from None
    return mod.MODEL


__all__ = ["Model", "MODEL_NAMES", "get_model", "canonical_name"]
