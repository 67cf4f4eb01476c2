"""Model parameters: one frozen, validated dataclass in SI units.

The conventions (neutral-length profile, damping, torso offset) follow
the modelling conventions (book appendix, ``book/conventions.md``); the defaults are the paper's fixed values
(damping ratio 0.1, retraction 1/5 of l0, torso offset 0.2 m).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

GRAVITY = 9.81
"""Gravitational acceleration g (m/s²)."""

PROFILES = ("quintic", "sinusoid")
"""Available shapes of the neutral-length retraction (quintic is the paper's)."""


def _check(name: str, value, lo=None, hi=None, lo_open=False, hi_open=False):
    """Raise ``ValueError`` naming ``name`` unless ``value`` is finite and in range."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    lo_s = "(" if lo_open else "["
    hi_s = ")" if hi_open else "]"
    rng = f"{lo_s}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{hi_s if hi is not None else ')'}"
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, allowed range {rng}, got {value!r}")
    bad = (lo is not None and (v < lo or (lo_open and v == lo))) or (
        hi is not None and (v > hi or (hi_open and v == hi))
    )
    if bad:
        raise ValueError(f"{name} = {v:g} is outside its allowed range {rng}")
    return v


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
        set_("mass", _check("mass", self.mass, 0, None, lo_open=True))
        set_("stiffness", _check("stiffness", self.stiffness, 0, None, lo_open=True))
        set_("leg_length", _check("leg_length", self.leg_length, 0, None, lo_open=True))
        set_("hip_width", _check("hip_width", self.hip_width, 0, None, lo_open=True))
        set_("torso_offset", _check("torso_offset", self.torso_offset, 0, None))
        set_("damping_ratio", _check("damping_ratio", self.damping_ratio, 0, 2))
        set_("retraction", _check("retraction", self.retraction, 0, 1, hi_open=True))
        set_("swing_fraction",
             _check("swing_fraction", self.swing_fraction, 0, 0.5, lo_open=True))
        set_("gyration_radius", _check("gyration_radius", self.gyration_radius, 0, None))
        set_("leg_mass_fraction",
             _check("leg_mass_fraction", self.leg_mass_fraction, 0, 0.5, hi_open=True))
        set_("leg_mass_offset", _check("leg_mass_offset", self.leg_mass_offset, 0, None))
        if self.profile not in PROFILES:
            raise ValueError(f"profile must be one of {PROFILES}, got {self.profile!r}")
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
        names = set(cls.__dataclass_fields__)
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; known: {sorted(names)}")
        return cls(**d)


BENCHMARK = ModelParams(mass=80.0, stiffness=10_000.0, leg_length=0.9, hip_width=0.45)
"""The benchmark robot used throughout the book: m = 80 kg, k = 10 kN/m, l0 = 0.9 m, w = 0.45 m."""


def check_omega(omega, name="omega") -> float:
    """Validate a stride frequency (rad/s)."""
    return _check(name, omega, 0, None, lo_open=True)

