"""frontal: minimum stride frequency for frontal-plane stability of bipedal SLIP models.

Reproduces Karunanayaka & Rezazadeh, "Estimation of Minimum Stride Frequency
for the Frontal Plane Stability of Bipedal Systems". Conventions:
the book appendix "Modelling conventions" (``book/conventions.md``).
"""
from .analysis import predict
from .dynamics.params import BENCHMARK, GRAVITY, ModelParams
from .dynamics.models import MODEL_NAMES, get_model
from .analysis.orbits import OrbitResult, periodic_orbit
from .analysis.search import MinFrequencyResult, min_hip_width, min_stride_frequency
from .analysis.simulation import Trajectory, simulate, simulate_orbit
from .analysis.sweeps import map_points, sweep
from ._version import __version__


def stability_map(params, model="fixed_hip", omegas=None, **kw):
    """Stride frequency x one parameter map (see :func:`frontal.analysis.maps.stability_map`)."""
    from .analysis.maps import stability_map as _map

    return _map(params, model, omegas, **kw)


__all__ = ["ModelParams", "BENCHMARK", "GRAVITY", "MODEL_NAMES", "get_model", "predict",
           "periodic_orbit", "OrbitResult", "min_stride_frequency", "MinFrequencyResult",
           "min_hip_width", "simulate", "simulate_orbit", "Trajectory", "sweep", "map_points",
           "stability_map", "__version__"]
