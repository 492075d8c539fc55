"""Evaluation conditions beyond the paper's ideal loop: true stiffness, sampling, noise, limits.

The paper evaluates its force controllers with an exactly known contact stiffness, a
continuous-time control law, a noise-free force measurement and unlimited drives.
:class:`EvaluationConditions` collects the departures from that ideal, each off by default, so
``EvaluationConditions()`` is the paper's evaluation model.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass

import numpy as np

from rtverify._validate import check_positive

__all__ = ["EvaluationConditions", "DISCRETISATIONS", "DEFAULT_NOISE_SAMPLE_PERIOD_S"]

#: Discretisation methods of a continuous controller (see ``EvaluationConditions``).
DISCRETISATIONS = ("tustin", "zoh")
#: Hold period of the sensor noise of a continuous-time law (s): a 10 kHz force sensor.
DEFAULT_NOISE_SAMPLE_PERIOD_S = 1.0e-4
#: Relative tolerance of "T_s is an integer multiple of the noise period".
_MULTIPLE_RTOL = 1.0e-9


def _optional_positive(name: str, value) -> float | None:
    return None if value is None else check_positive(name, value)


def _is_multiple(big: float, small: float) -> bool:
    m = round(big / small)
    return m >= 1 and abs(big - m * small) <= _MULTIPLE_RTOL * big


@dataclass(frozen=True)
class EvaluationConditions:
    """Conditions under which a force controller is evaluated (all off by default).

    Parameters
    ----------
    stiffness_N_per_m : float or None
        True environment stiffness K_e of the surface (N/m), > 0. The control law (the
        −K_e⁻¹ scaling of the force command and the compensation) keeps the nominal
        ``EnvironmentParams.stiffness_N_per_m`` (paper: 10⁶ N/m). None: the true stiffness is
        the nominal one.
    sample_period_s : float or None
        Sampling period T_s (s) of the digital force controller, > 0. The continuous
        controller is discretised (``discretisation``), its input is sampled at t_j = j T_s
        and its output held (zero-order hold). None: continuous-time control.
    delay_samples : int
        Computation delay d ≥ 0 (samples): the output computed from the sample at t_j is
        applied from t_{j+d} on. Needs ``sample_period_s`` when > 0.
    discretisation : {'tustin', 'zoh'}
        'tustin': bilinear transform s → c (z − 1)/(z + 1), c = 2/T_s, or, with
        ``prewarp_rad_s`` = ω_p, c = ω_p / tan(ω_p T_s / 2) (exact at ω_p; Franklin, Powell &
        Workman, Digital Control of Dynamic Systems, §6.3). 'zoh': the exact zero-order-hold
        equivalent (step invariance). An ideal derivative (PD with δ = ∞) has no discrete
        equivalent by either method and is the backward difference (e_j − e_{j−1})/T_s.
    prewarp_rad_s : float or None
        Prewarping frequency ω_p of the Tustin transform (rad/s), in (0, π/T_s); only with
        ``discretisation='tustin'`` and ``sample_period_s``. None: no prewarping (c = 2/T_s).
    sample_whole_law : bool
        False: only the force controller K is sampled; the rest of the hybrid law (computed
        torque, trajectory loop, force compensation) runs in continuous time. True: the whole
        commanded drive value τ is computed at the sample instants and held. Needs
        ``sample_period_s``.
    noise_std_N : float
        Standard deviation σ ≥ 0 (N) of the force-sensor noise, added to each Cartesian
        component of the measured contact force F_e (used by the force controller and the
        compensation −Jᵀ F_e; the reported force errors stay the true ones). 0: no noise.
    noise_sample_period_s : float or None
        Hold period T_n (s) of the noise: band-limited white noise, an independent N(0, σ²)
        sample per component held over each interval [k T_n, (k+1) T_n), two-sided power
        spectral density σ² T_n sinc²(ω T_n / 2) (bandwidth ≈ π/T_n). None: T_s when
        sampled (the sensor is read once per sample), else
        ``DEFAULT_NOISE_SAMPLE_PERIOD_S`` (10⁻⁴ s). With ``sample_period_s``, T_s must be an
        integer multiple of T_n.
    seed : int
        Seed (≥ 0) of the noise sequence (numpy PCG64). The sequence depends on the seed
        only, not on the scenario's batch: equal seeds give every controller the same noise.
    torque_limit : float, pair of float, or None
        Drive limits (L_1, L_2): |F| ≤ L_1 (N) on the prismatic drive and |M| ≤ L_2 (N·m) on
        the rotational drive, each > 0 (``inf`` allowed: that drive unlimited); a single value
        is used for both drives. The commanded value is clipped before the drive lag. None:
        unlimited.

    Notes
    -----
    Only the conditions that are set change the evaluation model: ``EvaluationConditions()``
    is the paper's (``is_default`` is True) and the simulator then runs the unchanged
    continuous-time path.
    """

    stiffness_N_per_m: float | None = None
    sample_period_s: float | None = None
    delay_samples: int = 0
    discretisation: str = "tustin"
    prewarp_rad_s: float | None = None
    sample_whole_law: bool = False
    noise_std_N: float = 0.0
    noise_sample_period_s: float | None = None
    seed: int = 0
    torque_limit: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("stiffness_N_per_m", _optional_positive("stiffness_N_per_m", self.stiffness_N_per_m))
        Ts = _optional_positive("sample_period_s", self.sample_period_s)
        set_("sample_period_s", Ts)
        d = self.delay_samples
        if isinstance(d, bool) or not isinstance(d, (numbers.Integral, np.integer)):
            raise TypeError(f"`delay_samples` must be an int >= 0, got {type(d).__name__}")
        if d < 0:
            raise ValueError(f"`delay_samples` must be an int >= 0, got {d!r}")
        set_("delay_samples", int(d))
        if d > 0 and Ts is None:
            raise ValueError("`delay_samples` > 0 needs `sample_period_s` (a sampled controller)")
        if self.discretisation not in DISCRETISATIONS:
            raise ValueError(f"`discretisation` must be one of {DISCRETISATIONS}, "
                             f"got {self.discretisation!r}")
        wp = _optional_positive("prewarp_rad_s", self.prewarp_rad_s)
        if wp is not None:
            if self.discretisation != "tustin":
                raise ValueError("`prewarp_rad_s` applies only to discretisation='tustin'")
            if Ts is None:
                raise ValueError("`prewarp_rad_s` needs `sample_period_s` (a sampled controller)")
            if not wp < math.pi / Ts:
                raise ValueError(f"`prewarp_rad_s` must be in (0, pi/sample_period_s = "
                                 f"{math.pi / Ts:.6g}) rad/s, got {wp!r}")
        set_("prewarp_rad_s", wp)
        if not isinstance(self.sample_whole_law, (bool, np.bool_)):
            raise TypeError(f"`sample_whole_law` must be a bool, got "
                            f"{type(self.sample_whole_law).__name__}")
        set_("sample_whole_law", bool(self.sample_whole_law))
        if self.sample_whole_law and Ts is None:
            raise ValueError("`sample_whole_law` needs `sample_period_s` (a sampled controller)")
        sigma = self.noise_std_N
        if isinstance(sigma, bool) or not isinstance(sigma, (numbers.Real, np.floating,
                                                             np.integer)):
            raise TypeError(f"`noise_std_N` must be a real number >= 0, got "
                            f"{type(sigma).__name__}")
        if not (math.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"`noise_std_N` must be finite and >= 0, got {sigma!r}")
        set_("noise_std_N", float(sigma))
        Tn = _optional_positive("noise_sample_period_s", self.noise_sample_period_s)
        if Tn is not None and Ts is not None and not _is_multiple(Ts, Tn):
            raise ValueError(f"`noise_sample_period_s` = {Tn:g} s must divide "
                             f"`sample_period_s` = {Ts:g} s (T_s an integer multiple of it)")
        set_("noise_sample_period_s", Tn)
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, (numbers.Integral, np.integer)):
            raise TypeError(f"`seed` must be an int >= 0, got {type(seed).__name__}")
        if seed < 0:
            raise ValueError(f"`seed` must be an int >= 0, got {seed!r}")
        set_("seed", int(seed))
        set_("torque_limit", self._coerce_limit(self.torque_limit))

    @staticmethod
    def _coerce_limit(lim) -> tuple[float, float] | None:
        if lim is None:
            return None
        vals = np.ravel(np.asarray(lim, dtype=object))
        if vals.size not in (1, 2):
            raise ValueError(f"`torque_limit` must be one value or two (prismatic N, rotational "
                             f"N m), got {vals.size} values")
        out = tuple(check_positive(f"torque_limit[{k}]", v, allow_inf=True)
                    for k, v in enumerate(vals))
        return (out[0], out[0]) if len(out) == 1 else out

    # ------------------------------------------------------------------ derived quantities
    @property
    def is_default(self) -> bool:
        """True when no condition departs from the paper's evaluation model."""
        return (self.stiffness_N_per_m is None and self.sample_period_s is None
                and self.noise_std_N == 0.0 and not self._limited)

    @property
    def _limited(self) -> bool:
        return self.torque_limit is not None and not all(math.isinf(v)
                                                         for v in self.torque_limit)

    @property
    def sampled(self) -> bool:
        """True for a sampled-data (digital) force controller."""
        return self.sample_period_s is not None

    @property
    def noisy(self) -> bool:
        """True when force-sensor noise is injected (σ > 0)."""
        return self.noise_std_N > 0.0

    @property
    def noise_period_s(self) -> float:
        """Hold period T_n of the noise actually used (s) (see ``noise_sample_period_s``)."""
        if self.noise_sample_period_s is not None:
            return self.noise_sample_period_s
        if self.sample_period_s is not None:
            return self.sample_period_s
        return DEFAULT_NOISE_SAMPLE_PERIOD_S

    @property
    def noise_bandwidth_rad_s(self) -> float:
        """Nominal noise bandwidth π/T_n (rad/s), the Nyquist frequency of the hold."""
        return math.pi / self.noise_period_s

    @property
    def noise_psd_N2_s(self) -> float:
        """Two-sided low-frequency power spectral density σ² T_n of one component (N²·s)."""
        return self.noise_std_N**2 * self.noise_period_s

    def true_stiffness(self, nominal_N_per_m: float) -> float:
        """True K_e (N/m): ``stiffness_N_per_m`` or, if None, the given nominal value."""
        return nominal_N_per_m if self.stiffness_N_per_m is None else self.stiffness_N_per_m

    @property
    def limits(self) -> tuple[float, float]:
        """(L_1, L_2) with ``inf`` for an unlimited drive."""
        return (math.inf, math.inf) if self.torque_limit is None else self.torque_limit

    def as_dict(self) -> dict:
        """Every field as JSON-ready values (``inf`` limits as None)."""
        d = asdict(self)
        if self.torque_limit is not None:
            d["torque_limit"] = [None if math.isinf(v) else v for v in self.torque_limit]
        d["noise_period_s"] = self.noise_period_s if self.noisy else None
        return d
