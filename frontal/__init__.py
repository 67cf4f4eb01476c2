"""frontal: minimum stride frequency for frontal-plane stability of bipedal SLIP models.

Reproduces Karunanayaka & Rezazadeh, "Estimation of Minimum Stride Frequency
for the Frontal Plane Stability of Bipedal Systems". Conventions:
the book appendix "Modelling conventions" (``book/conventions.md``).
"""
from . import predict
from .params import BENCHMARK, GRAVITY, ModelParams
from .models import MODEL_NAMES, get_model
from .orbits import OrbitResult, periodic_orbit
from .search import MinFrequencyResult, min_hip_width, min_stride_frequency
from .simulation import Trajectory, simulate, simulate_orbit
from .sweeps import map_points, sweep
from ._version import __version__


def stability_map(params, model="fixed_hip", omegas=None, **kw):
    """Stride frequency x one parameter map (see :func:`frontal.maps.stability_map`)."""
    from .maps import stability_map as _map

    return _map(params, model, omegas, **kw)


__all__ = ["ModelParams", "BENCHMARK", "GRAVITY", "MODEL_NAMES", "get_model", "predict",
           "periodic_orbit", "OrbitResult", "min_stride_frequency", "MinFrequencyResult",
           "min_hip_width", "simulate", "simulate_orbit", "Trajectory", "sweep", "map_points",
           "stability_map", "__version__"]
