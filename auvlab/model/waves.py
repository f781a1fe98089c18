"""Wave orbital velocity v_w of the kinematics (15), by linear (Airy) wave theory.

The paper (Sec. 3.1, eq. 15) adds a wave velocity v_w = [u_w, v_w, w_w] in {I} to the
vehicle's position rate, bounded by |v_w| <= v_w_bar; Sec. 5.3 says only "wave height 1 m".
Everything else (period, direction, spectrum, depth) is this package's choice, set by
[`auvlab.settings.scenario.WaveSettings`][auvlab.settings.scenario.WaveSettings] and explained in
docs/waves.md.

Frame: {I} with xi, eta horizontal and zeta = depth, positive DOWN. A long-crested sea of
N components travelling TO the direction beta (from the xi axis toward eta) has

    surface elevation (up)   e(t, xi, eta) = sum_i a_i cos chi_i
    phase                    chi_i = k_i (xi cos beta + eta sin beta) - omega_i t + phi_i
    horizontal velocity      u_h,i = a_i omega_i A_i(zeta) cos chi_i, along (cos b, sin b)
    vertical velocity (down) w_w,i = -a_i omega_i B_i(zeta) sin chi_i

with the depth attenuations A = B = exp(-k zeta) in deep water and, for water depth h,
A = cosh k(h - zeta) / sinh kh and B = sinh k(h - zeta) / sinh kh (evaluated through
exponentials so that large kh cannot overflow). The minus sign of w_w is the depth axis:
at the surface the upward velocity equals de/dt = a omega sin chi. Because the phase
depends on where the vehicle is, the encounter frequency omega - k U cos(beta - course)
comes out of the vehicle's own motion.

Outside the water column linear theory says nothing; ``zeta`` is clamped to [0, h]
(above the mean surface the surface value is used, below the seabed the seabed value).

Wavenumbers solve the dispersion relation omega^2 = g k tanh(k h) (deep: omega^2 = g k).
Irregular seas sample a Pierson-Moskowitz or JONSWAP spectrum (DNV-RP-C205, Sec. 3.5.5)
with equal-area (default) or equal-spacing frequency bins and seeded random phases.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auvlab.errors import ParameterError, check_choice, check_positive
from auvlab.settings.scenario import GRAVITY, WaveSettings

FloatArray = NDArray[np.float64]

#: Discretisations of an irregular sea, see `wave_components()`.
BINNINGS: tuple[str, ...] = ("equal-area", "equal-spacing")

# Equal-spacing bins cover the spectrum between these energy quantiles.
_SPACING_QUANTILES = (0.001, 0.999)


# --------------------------------------------------------------------------------------
# Dispersion
# --------------------------------------------------------------------------------------
def wavenumber(omega: float, depth: float = math.inf, g: float = GRAVITY) -> float:
    """Wavenumber k (rad/m) of angular frequency ``omega`` (rad/s) from the linear
    dispersion relation omega^2 = g k tanh(k h); deep water (h = inf): k = omega^2 / g.

    Finite depth is solved in x = k h for x tanh x = y, y = omega^2 h / g: Guo's explicit
    approximation (Coastal Engineering 45, 2002, error < 0.8 %) as the start, then Newton
    steps kept inside the bracket [max(y, sqrt y), y + 1] (x tanh x is increasing, lies
    below x and x^2, and above x - 1), with bisection whenever a step leaves it.
    Converges to ~1e-15 in a few iterations for every depth, from very shallow to deep.
    """
    check_positive("omega", omega)
    if not (depth == math.inf or (math.isfinite(depth) and depth > 0)):
        raise ParameterError("depth", depth, "a number > 0 or inf")
    if depth == math.inf:
        return omega * omega / g
    y = omega * omega * depth / g
    lo, hi = max(y, math.sqrt(y)), y + 1.0
    den = -math.expm1(-((omega * math.sqrt(depth / g)) ** 2.5))
    x = y / den**0.4 if den > 0.0 else lo
    x = min(max(x, lo), hi)
    for _ in range(100):
        th = math.tanh(x)
        f = x * th - y
        if f > 0.0:
            hi = x
        else:
            lo = x
        step = f / (th + x * (1.0 - th * th))
        x_new = x - step
        if not lo <= x_new <= hi:
            x_new = 0.5 * (lo + hi)
        if abs(x_new - x) <= 1e-15 * max(1.0, x):
            x = x_new
            break
        x = x_new
    return x / depth


def _attenuation(k: FloatArray | float, zeta: FloatArray | float, depth: float,
                 ) -> tuple[FloatArray | float, FloatArray | float]:
    """(A, B): horizontal and vertical depth attenuation at depth ``zeta`` in [0, h]."""
    e1 = np.exp(-k * zeta)
    if depth == math.inf:
        return e1, e1
    e2 = np.exp(-k * (2.0 * depth - zeta))
    den = 1.0 - np.exp(-2.0 * k * depth)
    return (e1 + e2) / den, (e1 - e2) / den


# --------------------------------------------------------------------------------------
# Spectra
# --------------------------------------------------------------------------------------
def pierson_moskowitz(omega: ArrayLike, hs: float, tp: float) -> FloatArray:
    """Pierson-Moskowitz spectrum in terms of significant height ``hs`` (m) and peak
    period ``tp`` (s), DNV-RP-C205 Sec. 3.5.5.1:

        S(w) = 5/16 Hs^2 w_p^4 w^-5 exp(-5/4 (w / w_p)^-4),   w_p = 2 pi / Tp   (m^2 s/rad)

    Its zeroth moment is exactly Hs^2 / 16, its cumulative is
    Hs^2/16 exp(-5/4 (w_p / w)^4) and its maximum is at w = w_p.
    """
    w = np.asarray(omega, dtype=float)
    wp = 2.0 * math.pi / tp
    out = np.zeros_like(w)
    pos = w > 0
    r = wp / w[pos]
    out[pos] = 5.0 / 16.0 * hs * hs / wp * r**5 * np.exp(-1.25 * r**4)
    return out


def jonswap(omega: ArrayLike, hs: float, tp: float, gamma: float = 3.3) -> FloatArray:
    """JONSWAP spectrum, DNV-RP-C205 Sec. 3.5.5.2:

        S_J(w) = A_gamma S_PM(w) gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)),
        sigma = 0.07 (w <= w_p), 0.09 (w > w_p),   A_gamma = 1 - 0.287 ln(gamma).

    A_gamma is DNV's normalisation that keeps the zeroth moment close to Hs^2 / 16 (within
    about 1 % for 1 <= gamma <= 7); gamma = 1 is Pierson-Moskowitz. The components built by
    [`wave_components()`][auvlab.model.waves.wave_components] use this shape but are scaled to
    Hs^2 / 16 exactly.
    """
    w = np.asarray(omega, dtype=float)
    wp = 2.0 * math.pi / tp
    sigma = np.where(w <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)
    return (1.0 - 0.287 * math.log(gamma)) * pierson_moskowitz(w, hs, tp) * peak


def spectrum(omega: ArrayLike, settings: WaveSettings) -> FloatArray:
    """The spectral density S(omega) chosen by ``settings`` (height = Hs, period = Tp)."""
    if settings.spectrum == "jonswap":
        return jonswap(omega, settings.height, settings.period, settings.peak_enhancement)
    return pierson_moskowitz(omega, settings.height, settings.period)


def _energy_quantile(q: FloatArray, settings: WaveSettings) -> FloatArray:
    """Frequencies omega with F(omega) = q, F the normalised cumulative spectrum."""
    wp = 2.0 * math.pi / settings.period
    if settings.spectrum == "pierson-moskowitz" or settings.peak_enhancement == 1.0:
        return wp * (-1.25 / np.log(q)) ** 0.25  # inverse of exp(-5/4 (wp / w)^4)
    w = np.linspace(0.4 * wp, 30.0 * wp, 40001)
    s = spectrum(w, settings)
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(w))))
    cum /= cum[-1]
    keep = np.concatenate(([True], np.diff(cum) > 0.0))
    return np.interp(q, cum[keep], w[keep])


# --------------------------------------------------------------------------------------
# Components
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WaveComponents:
    """The sinusoids of a long-crested sea: everything [`WaveField`][auvlab.model.waves.WaveField]
    (and the C FMU) needs. Tuples, so the record is immutable, hashable and comparable.

    amplitude a_i (m), omega omega_i (rad/s), wavenumber k_i (rad/m), phase phi_i (rad);
    direction beta (rad, travelling to, from xi toward eta); water_depth h (m, inf = deep).
    No components means no waves.
    """

    amplitude: tuple[float, ...] = ()
    omega: tuple[float, ...] = ()
    wavenumber: tuple[float, ...] = ()
    phase: tuple[float, ...] = ()
    direction: float = 0.0
    water_depth: float = math.inf

    def __post_init__(self) -> None:
        n = len(self.amplitude)
        for name in ("omega", "wavenumber", "phase"):
            if len(getattr(self, name)) != n:
                raise ParameterError(f"waves.{name}", len(getattr(self, name)),
                                     f"{n} values, one per amplitude")
        for name in ("amplitude", "omega", "wavenumber", "phase"):
            vals = tuple(float(v) for v in getattr(self, name))
            if not all(math.isfinite(v) for v in vals):
                raise ParameterError(f"waves.{name}", vals, "finite numbers")
            object.__setattr__(self, name, vals)
        if any(a < 0 for a in self.amplitude):
            raise ParameterError("waves.amplitude", self.amplitude, "numbers >= 0")
        if any(w <= 0 for w in self.omega) or any(k <= 0 for k in self.wavenumber):
            raise ParameterError("waves.omega/wavenumber", (self.omega, self.wavenumber),
                                 "numbers > 0")
        if not (self.water_depth == math.inf or self.water_depth > 0):
            raise ParameterError("waves.water_depth", self.water_depth, "a number > 0 or inf")

    def __len__(self) -> int:
        return len(self.amplitude)

    def variance(self) -> float:
        """Variance of the surface elevation, sum a_i^2 / 2 (= Hs^2 / 16 for a sea)."""
        return float(sum(a * a for a in self.amplitude) / 2.0)

    def as_arrays(self) -> dict[str, FloatArray]:
        """Amplitude, omega, wavenumber and phase as float arrays (e.g. FMU parameters)."""
        return {n: np.array(getattr(self, n), dtype=float)
                for n in ("amplitude", "omega", "wavenumber", "phase")}


def wave_components(settings: WaveSettings, *, binning: str = "equal-area") -> WaveComponents:
    """The components of the sea described by ``settings``.

    The result (immutable) is remembered for equal settings (the last 256), so the
    several runs of one sea in a sweep, and the C engine's two look-ups per case, compute
    it once.

    - "none": no components.
    - "regular": one component, a = H/2, omega = 2 pi / T, phase = ``settings.phase``.
    - "irregular": ``settings.components`` = N components of the spectrum (PM or JONSWAP,
      Hs = height, Tp = period), phases uniform in [0, 2 pi) from
      ``numpy.random.default_rng(seed)``.

      ``binning="equal-area"`` (default): the whole spectrum is cut into N bins of equal
      energy m0 / N (m0 = Hs^2 / 16); omega_i is the energy median of bin i (the quantile
      (i + 1/2) / N of the cumulative spectrum) and a_i = sqrt(2 m0 / N), the exact form of
      sqrt(2 S(omega_i) d_omega_i). The variance is Hs^2 / 16 exactly, frequencies crowd
      round the peak, and they are not commensurate, so the record does not repeat.
      ``binning="equal-spacing"``: N bins of equal width d_omega between the 0.1 % and
      99.9 % energy quantiles, omega_i at bin centres, a_i = sqrt(2 S(omega_i) d_omega)
      (Faltinsen 1990, Sec. 2.3); the record repeats every 2 pi / d_omega seconds.
    """
    return _wave_components(settings, binning)


@functools.lru_cache(maxsize=256)
def _wave_components(settings: WaveSettings, binning: str) -> WaveComponents:
    check_choice("waves.binning", binning, BINNINGS)
    depth = settings.water_depth
    if settings.kind == "none":
        return WaveComponents(direction=settings.direction, water_depth=depth)
    if settings.kind == "regular":
        w = 2.0 * math.pi / settings.period
        return WaveComponents((settings.height / 2.0,), (w,), (wavenumber(w, depth),),
                              (settings.phase,), settings.direction, depth)
    n = settings.components
    m0 = settings.height**2 / 16.0
    if binning == "equal-area":
        omega = _energy_quantile((np.arange(n) + 0.5) / n, settings)
        amp = np.full(n, math.sqrt(2.0 * m0 / n))
    else:
        lo, hi = _energy_quantile(np.array(_SPACING_QUANTILES), settings)
        dw = (hi - lo) / n
        omega = lo + dw * (np.arange(n) + 0.5)
        amp = np.sqrt(2.0 * spectrum(omega, settings) * dw)
    phase = np.random.default_rng(settings.seed).uniform(0.0, 2.0 * math.pi, n)
    k = tuple(wavenumber(float(w), depth) for w in omega)
    return WaveComponents(tuple(amp), tuple(omega), k, tuple(phase), settings.direction,
                          depth)


# --------------------------------------------------------------------------------------
# Field
# --------------------------------------------------------------------------------------
_ZERO = (0.0, 0.0, 0.0)


class WaveField:
    """Linear (Airy) wave kinematics of a set of
    [`WaveComponents`][auvlab.model.waves.WaveComponents].

    ``velocity`` is the hot path (4 calls per RK4 step): plain-float math for zero or one
    component, one vectorised numpy pass over the components otherwise.
    """

    def __init__(self, components: WaveComponents) -> None:
        self.components = components
        c = components
        self._n = len(c)
        self._depth = c.water_depth
        self._deep = c.water_depth == math.inf
        self._cb = math.cos(c.direction)
        self._sb = math.sin(c.direction)
        arr = c.as_arrays()
        self._a = arr["amplitude"]
        self._w = arr["omega"]
        self._k = arr["wavenumber"]
        self._phi = arr["phase"]
        self._aw = self._a * self._w
        # chi = [k cos b, k sin b, -omega, phi] . [xi, eta, t, 1]
        self._phase_matrix = np.column_stack(
            (self._k * self._cb, self._k * self._sb, -self._w, self._phi))
        # finite depth: A, B = (e^{-k z} +- e^{k z - 2 k h}) / (1 - e^{-2 k h})
        self._negk = -self._k
        if not self._deep:
            self._off = -2.0 * self._k * self._depth
            self._awd = self._aw / (1.0 - np.exp(self._off))
        if self._n == 1:
            self._s = (float(self._aw[0]), float(self._k[0]), float(self._k[0] * self._cb),
                       float(self._k[0] * self._sb), float(self._w[0]), float(self._phi[0]))

    @classmethod
    def from_settings(cls, settings: WaveSettings, *, binning: str = "equal-area",
                      ) -> WaveField:
        """The field of ``settings``
        (see [`wave_components()`][auvlab.model.waves.wave_components])."""
        return cls(wave_components(settings, binning=binning))

    @property
    def is_calm(self) -> bool:
        """True when there are no components (kind "none")."""
        return self._n == 0

    def _clamp(self, zeta: float) -> float:
        if zeta < 0.0:
            return 0.0
        if zeta > self._depth:
            return self._depth
        return zeta

    def velocity(self, t: float, xi: float, eta: float, zeta: float) -> tuple[float, float, float]:
        """Orbital velocity (u_w, v_w, w_w) in {I} at time ``t`` and point (xi, eta, zeta),
        the v_w of eq. (15), as a plain tuple of floats (m/s); w_w > 0 means downward.
        Regular and calm seas use scalar math only (about a microsecond)."""
        n = self._n
        if n == 0:
            return _ZERO
        z = self._clamp(zeta)
        if n == 1:
            aw, k, kc, ks, w, phi = self._s
            chi = kc * xi + ks * eta - w * t + phi
            e1 = math.exp(-k * z)
            if self._deep:
                ah = av = aw * e1
            else:
                h = self._depth
                e2 = math.exp(-k * (2.0 * h - z))
                den = 1.0 - math.exp(-2.0 * k * h)
                ah = aw * (e1 + e2) / den
                av = aw * (e1 - e2) / den
            uh = ah * math.cos(chi)
            return (uh * self._cb, uh * self._sb, -av * math.sin(chi))
        phases = self._phase_matrix @ np.array((xi, eta, t, 1.0))
        decay = np.exp(self._negk * z)
        if self._deep:
            b = self._aw * decay
            uh = float(b @ np.cos(phases))
            ww = -float(b @ np.sin(phases))
        else:
            mirror = np.exp(self._k * z + self._off)
            uh = float((self._awd * (decay + mirror)) @ np.cos(phases))
            ww = -float((self._awd * (decay - mirror)) @ np.sin(phases))
        return (uh * self._cb, uh * self._sb, ww)

    def velocity_many(self, t: ArrayLike, xi: ArrayLike, eta: ArrayLike, zeta: ArrayLike,
                      ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """[`velocity()`][auvlab.model.waves.WaveField.velocity] over arrays (broadcast together);
        returns (u_w, v_w, w_w)."""
        tt, x, y, z = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                            for v in (t, xi, eta, zeta)))
        z = np.clip(z, 0.0, self._depth)
        uh = np.zeros(tt.shape)
        ww = np.zeros(tt.shape)
        for i in range(self._n):
            chi = (self._phase_matrix[i, 0] * x + self._phase_matrix[i, 1] * y
                   - self._w[i] * tt + self._phi[i])
            ah, av = _attenuation(self._k[i], z, self._depth)
            uh += self._aw[i] * ah * np.cos(chi)
            ww -= self._aw[i] * av * np.sin(chi)
        return uh * self._cb, uh * self._sb, ww

    def elevation(self, t: ArrayLike, xi: ArrayLike, eta: ArrayLike) -> FloatArray | float:
        """Surface elevation (m, positive UP) sum a_i cos chi_i; a float for scalar input."""
        tt, x, y = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (t, xi, eta)))
        out = np.zeros(tt.shape)
        for i in range(self._n):
            chi = (self._phase_matrix[i, 0] * x + self._phase_matrix[i, 1] * y
                   - self._w[i] * tt + self._phi[i])
            out += self._a[i] * np.cos(chi)
        return float(out) if out.ndim == 0 else out

    def velocity_bound(self, zeta: float = 0.0) -> float:
        """An upper bound v_w_bar of |v_w| at depths >= ``zeta`` (Sec. 3.1's bounded
        condition): sqrt((sum a w A)^2 + (sum a w B)^2), attenuations at ``zeta``."""
        if self._n == 0:
            return 0.0
        ah, av = _attenuation(self._k, self._clamp(zeta), self._depth)
        return float(math.hypot(float(np.sum(self._aw * ah)), float(np.sum(self._aw * av))))
