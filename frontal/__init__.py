"""frontal: minimum stride frequency for frontal-plane stability of bipedal SLIP models.

Reproduces Karunanayaka & Rezazadeh, "Estimation of Minimum Stride Frequency
for the Frontal Plane Stability of Bipedal Systems". Conventions:
``shared/MODEL_NOTES.md`` (summarised in the book's Models chapter).
"""
from .params import BENCHMARK, GRAVITY, ModelParams
from .models import MODEL_NAMES, get_model
from .orbits import OrbitResult, periodic_orbit

__version__ = "0.1.0"

__all__ = ["ModelParams", "BENCHMARK", "GRAVITY", "MODEL_NAMES", "get_model",
           "periodic_orbit", "OrbitResult", "__version__"]
