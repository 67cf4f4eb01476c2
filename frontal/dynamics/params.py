"""Model parameters: one frozen, validated dataclass in SI units.

The conventions (neutral-length profile, damping, torso offset) follow
the modelling conventions (book appendix, ``book/conventions.md``); the defaults are the paper's fixed values
(damping ratio 0.1, retraction 1/5 of l0, torso offset 0.2 m).
"""
from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace

from . import checks

GRAVITY = 9.81
"""Gravitational acceleration g (m/s²)."""

PROFILES = ("quintic", "sinusoid")
"""Available shapes of the neutral-length retraction (quintic is the paper's)."""


LIMITS = {
    "mass": (1e-6, 1e6, True, False),
    "stiffness": (0.0, 1e12, True, False),
    "leg_length": (1e-3, 1e3, False, False),
    "hip_width": (0.0, 1e3, True, False),
    "torso_offset": (0.0, 1e3, False, False),
    "damping_ratio": (0.0, 2.0, False, False),
    "retraction": (0.0, 1.0, False, True),
    "swing_fraction": (0.0, 0.5, True, False),
    "gyration_radius": (0.0, 1e3, False, False),
    "leg_mass_fraction": (0.0, 0.5, False, True),
    "leg_mass_offset": (0.0, 1e3, False, False),
}
"""Allowed range of each numeric field: (low, high, low end open, high end open).

The outer bounds (1e-6 to 1e6 kg, up to 1e3 m, ...) are far outside any legged
system; they keep the integrator's step sizes and the frequencies inside the
range that double precision resolves."""

MAX_NATURAL_FREQUENCY = 1e4
"""Largest supported omega_n = sqrt(k/m) (rad/s)."""


def _check(name: str, value, lo=None, hi=None, lo_open=False, hi_open=False):
    """Raise ``ValueError`` naming ``name`` unless ``value`` is a finite real number in range."""
    return checks.number(name, value, lo, hi, lo_open=lo_open, hi_open=hi_open)


@dataclass(frozen=True)
class ModelParams:
    """Parameters of the frontal-plane SLIP models.

    Parameters
    ----------
    mass : float
        Total mass m (kg), > 0.
    stiffness : float
        Leg stiffness k (N/m), > 0.
    leg_length : float
        Maximum (stance) neutral leg length l0 (m), > 0.
    hip_width : float
        Pelvis width w (m), hip joints at rho = w/2 from the pelvis centre, > 0.
    torso_offset : float
        Distance d (m) of the torso mass above the pelvis centre, along the
        pelvis normal, >= 0. Default 0.2 m (paper).
    damping_ratio : float
        Leg damping ratio zeta, b = 2 zeta sqrt(k m), in [0, 2]. Default 0.1.
    retraction : float
        Maximum swing retraction as a fraction of l0, Delta = retraction * l0,
        in [0, 1). Default 0.2 (0.18 m for l0 = 0.9 m, paper Fig. 2).
    swing_fraction : float
        Fraction s of the stride period spent in swing retraction, in (0, 0.5].
        Default 0.4.
    gyration_radius : float
        Torso roll radius of gyration r_g (m), I = m r_g^2, >= 0. Default 0.
    profile : str
        Shape of the retraction: ``"quintic"`` (default, paper) or ``"sinusoid"``.
    leg_mass_fraction : float
        Extended model only: fraction of the total mass carried by each leg
        as a point mass (default 0.15, i.e. 30 % in the legs).
    leg_mass_offset : float
        Extended model only: distance l_m (m) of the leg mass from its foot.
    """

    mass: float
    stiffness: float
    leg_length: float
    hip_width: float
    torso_offset: float = 0.2
    damping_ratio: float = 0.1
    retraction: float = 0.2
    swing_fraction: float = 0.4
    gyration_radius: float = 0.0
    profile: str = "quintic"
    leg_mass_fraction: float = 0.15
    leg_mass_offset: float = 0.3

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen)
        for name, (lo, hi, lo_open, hi_open) in LIMITS.items():
            set_(name, _check(name, getattr(self, name), lo, hi, lo_open, hi_open))
        checks.choice("profile", self.profile, PROFILES)
        if self.leg_mass_offset >= self.leg_length * (1 - self.retraction):
            raise ValueError(
                f"leg_mass_offset = {self.leg_mass_offset:g} must be below the fully "
                f"retracted leg length l0*(1-retraction) = "
                f"{self.leg_length * (1 - self.retraction):g} m")
        if self.equilibrium_length <= 0:
            raise ValueError(
                f"stiffness = {self.stiffness:g} N/m is too soft for mass = "
                f"{self.mass:g} kg and leg_length = {self.leg_length:g} m: the static "
                f"leg length l0 - m g / k must be > 0, i.e. stiffness > "
                f"{self.mass * GRAVITY / self.leg_length:g} N/m")
        if self.natural_frequency > MAX_NATURAL_FREQUENCY:
            raise ValueError(
                f"natural frequency sqrt(stiffness/mass) = {self.natural_frequency:g} rad/s "
                f"is outside its supported range (0, {MAX_NATURAL_FREQUENCY:g}] rad/s")
        if self.hip_width > self.leg_length:
            warnings.warn(f"hip_width = {self.hip_width:g} m is larger than leg_length = "
                          f"{self.leg_length:g} m: the models hold, but such a body is far "
                          "from any legged system the paper describes", UserWarning, stacklevel=3)

    # ---- derived quantities -------------------------------------------------
    @property
    def rho(self) -> float:
        """Half hip width rho = w/2 (m)."""
        return 0.5 * self.hip_width

    @property
    def natural_frequency(self) -> float:
        """Natural frequency omega_n = sqrt(k/m) (rad/s)."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def pendulum_length(self) -> float:
        """l = sqrt(l0^2 + rho^2) (m), the paper's pendulum length (eq. 4)."""
        return math.hypot(self.leg_length, self.rho)

    @property
    def pendulum_frequency(self) -> float:
        """omega_p = sqrt(g / l) (rad/s), l = sqrt(l0^2 + rho^2)."""
        return math.sqrt(GRAVITY / self.pendulum_length)

    @property
    def equilibrium_length(self) -> float:
        """Static leg length l_eq = l0 - m g / k (m)."""
        return self.leg_length - self.mass * GRAVITY / self.stiffness

    @property
    def damping(self) -> float:
        """Leg damping b = 2 zeta sqrt(k m) (N s/m)."""
        return 2.0 * self.damping_ratio * math.sqrt(self.stiffness * self.mass)

    @property
    def dimensionless_stiffness(self) -> float:
        """k_hat = k l / (m g), l = sqrt(l0^2 + rho^2) (paper eq. 4)."""
        return self.stiffness * self.pendulum_length / (self.mass * GRAVITY)

    @property
    def inertia(self) -> float:
        """Torso roll inertia I = m r_g^2 (kg m^2)."""
        return self.mass * self.gyration_radius ** 2

    @property
    def retraction_depth(self) -> float:
        """Maximum neutral-length retraction Delta = retraction * l0 (m)."""
        return self.retraction * self.leg_length

    # ---- conveniences -------------------------------------------------------
    def replace(self, **changes) -> "ModelParams":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def with_natural_frequency(self, omega_n: float, keep: str = "stiffness") -> "ModelParams":
        """A copy with omega_n set by changing mass (``keep="stiffness"``) or stiffness."""
        omega_n = _check("omega_n", omega_n, 0, None, lo_open=True)
        if keep == "stiffness":
            return self.replace(mass=self.stiffness / omega_n ** 2)
        if keep == "mass":
            return self.replace(stiffness=self.mass * omega_n ** 2)
        raise ValueError(f"keep must be 'stiffness' or 'mass', got {keep!r}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "ModelParams":
        if not isinstance(d, Mapping):
            raise ValueError(f"parameters must be a dict of ModelParams fields, got {d!r}")
        names = set(cls.__dataclass_fields__)
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; known: {sorted(names)}")
        return cls(**dict(d))


BENCHMARK = ModelParams(mass=80.0, stiffness=10_000.0, leg_length=0.9, hip_width=0.45)
"""The benchmark robot used throughout the book: m = 80 kg, k = 10 kN/m, l0 = 0.9 m, w = 0.45 m."""


def check_omega(omega, name="omega") -> float:
    """Validate a stride frequency (rad/s): finite, > 0."""
    return checks.number(name, omega, 0, None, lo_open=True)

