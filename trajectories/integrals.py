"""The power model's feature integrals over pieces of constant jerk, exactly.

On a piece of length ``h`` with rate ``w(t) = v + a t + j t^2 / 2`` and acceleration
``al(t) = a + j t`` the integrands of :func:`trajectories.power.group_kinematics` are
polynomials between the instants where ``w`` or ``al`` change sign, so their integrals are
closed-form: ``int |w|``, ``int max(0, al w)``, ``int al^2`` and ``int al sgn(w)`` (the moving
time comes from the phases). Vectorised over any number of pieces. What
:func:`trajectories.energy` integrates at a sample rate (trapezoid rule) is this in the limit
of an infinite rate.
"""

from __future__ import annotations

import numpy as np


def _roots(c0: np.ndarray, c1: np.ndarray, c2: np.ndarray, h: np.ndarray) -> np.ndarray:
    """(m, 2) the real roots of ``c0 + c1 t + c2 t^2`` inside (0, h), NaN where none."""
    out = np.full((c0.size, 2), np.nan)
    quad = np.abs(c2) > 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = c1 * c1 - 4.0 * c2 * c0
        sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        # the numerically stable pair of roots
        q = -0.5 * (c1 + np.copysign(sq, c1))
        r1 = np.where(quad, q / c2, np.where(c1 != 0.0, -c0 / c1, np.nan))
        r2 = np.where(quad, c0 / q, np.nan)
    out[:, 0], out[:, 1] = r1, r2
    out[~((out > 0.0) & (out < h[:, None]))] = np.nan
    return out


def _poly_integral(coef: np.ndarray, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Integrals over [t0, t1] of polynomials ``sum_k coef[:, k] t^k`` (m, K), by Horner."""
    k = coef.shape[1]

    def anti(t):
        acc = coef[:, k - 1] / k
        for i in range(k - 2, -1, -1):
            acc = coef[:, i] / (i + 1) + t * acc
        return t * acc

    return anti(t1) - anti(t0)


def piece_features(v: np.ndarray, a: np.ndarray, j: np.ndarray, h: np.ndarray) -> np.ndarray:
    """(m, 4): ``int |w|``, ``int max(0, al w)``, ``int al^2``, ``int al sgn(w)`` over m
    pieces (initial rate ``v``, acceleration ``a``, jerk ``j``, length ``h``)."""
    v, a, j, h = (np.asarray(x, dtype=float).ravel() for x in (v, a, j, h))
    m = v.size
    out = np.zeros((m, 4))
    out[:, 2] = _poly_integral(np.stack([a * a, 2.0 * a * j, j * j], axis=1), np.zeros(m), h)
    # breakpoints: where w or al change sign inside a piece (few pieces have one)
    cuts = np.concatenate([_roots(v, a, 0.5 * j, h), _roots(a, j, np.zeros(m), h)[:, :1]],
                          axis=1)
    split = np.isfinite(cuts).any(axis=1)
    whole = np.flatnonzero(~split)
    out[whole, 0], out[whole, 1], out[whole, 3] = _signed(
        v[whole], a[whole], j[whole], np.zeros(whole.size), h[whole])
    part = np.flatnonzero(split)
    if part.size:
        hp = h[part]
        bounds = np.sort(np.concatenate([np.zeros((part.size, 1)), cuts[part], hp[:, None]],
                                        axis=1), axis=1)
        bounds = np.where(np.isnan(bounds), hp[:, None], bounds)  # NaN sorts last: empty
        for k in range(bounds.shape[1] - 1):
            got = _signed(v[part], a[part], j[part], bounds[:, k], bounds[:, k + 1])
            out[part, 0] += got[0]
            out[part, 1] += got[1]
            out[part, 3] += got[2]
    return out


def _signed(v, a, j, t0, t1):
    """``int |w|``, ``int max(0, al w)``, ``int al sgn(w)`` over [t0, t1], on which neither
    ``w`` nor ``al`` changes sign."""
    mid = 0.5 * (t0 + t1)
    sw = np.sign(v + mid * (a + 0.5 * j * mid))
    w = np.stack([v, a, 0.5 * j], axis=1)
    power = np.stack([a * v, a * a + j * v, 1.5 * a * j, 0.5 * j * j], axis=1)  # al w
    i_w = _poly_integral(w, t0, t1)
    i_p = _poly_integral(power, t0, t1)
    i_a = _poly_integral(np.stack([a, j], axis=1), t0, t1)
    return sw * i_w, np.where((i_p > 0.0) & (t1 > t0), i_p, 0.0), sw * i_a
