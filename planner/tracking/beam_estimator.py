"""Vortex parameters and mean flow from H-ADCP along-beam velocity bins (issue 11, item 2).

The paper's H-ADCP returns vortex parameters directly and cites Ref. [21] for the step from
the instrument's range cells to them. This module is that step. A ping gives, in each range
cell ``i`` at ``p_i`` on a beam of direction ``d_i``, the along-beam water velocity

    ``z_i = d_i · (b + Σ_j v_LO(p_i; x_j, y_j, Γ_j, δ_j)) + n_i``          (Eq. 10 for v_LO)

with ``b`` the uniform background (mean flow) and ``n_i`` the Doppler + navigation noise.
:func:`fit_beams` estimates ``b`` and the parameters ``(x, y, Γ, δ)`` of the vortices the
beams see, by nonlinear least squares (``scipy.optimize.least_squares``, trust-region
reflective with δ bounded), in three steps:

1. start from the tracker's vortices predicted to the ping time (``start``); those whose
   influence does not reach any cell (centre farther than ``influence_factor × δ`` from every
   cell) enter as fixed, known contributions (their far field Γ / 2πr is not negligible);
2. a vortex the tracker does not know is searched for in the residual: on a grid of candidate
   centres and radii the model is linear in Γ, so the best Γ and the χ² it removes
   (``(gᵀr)² / gᵀg``) are closed forms for every candidate at once; the best candidate joins the
   fit when it removes more than ``new_vortex_chi2`` (a significance threshold), up to
   ``max_new`` vortices per scan;
3. the covariance of the estimate is ``σ² (JᵀJ)⁻¹`` at the solution, inflated by the reduced
   χ² when the fit is worse than the noise (model error), so the tracker (Eq. 32-33) weighs each
   measurement by what the bins actually told.

Only vortices whose centre is determined to better than ``max_position_std_m`` are reported
(a vortex seen only through its far field gives Γ/r, not Γ and r); the background is reported
with its 2 × 2 covariance for :class:`planner.tracking.background.MeanFlowFilter`.

Units: m, s, m/s, m²/s. Shapes in each docstring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from planner.currents.fields import lamb_oseen_velocity

__all__ = ["BeamData", "BeamFit", "fit_beams", "model_along_beam"]

_SEARCH_CELLS = 400
_SEARCH_NODES = 24


@dataclass(frozen=True)
class BeamData:
    """Range cells of one or several pings.

    Attributes:
        points: (n, 2) cell centres [m].
        directions: (n, 2) unit beam direction of each cell.
        along: (n,) measured along-beam water velocity [m/s] (any known prior already taken
            out by the caller).
        noise_std_mps: standard deviation of one cell's measurement, independent per cell
            [m/s].
        common_std_mps: standard deviation per axis of a velocity error shared by every cell
            of the ping (the navigation error of the vehicle velocity the instrument removes)
            [m/s]. It is indistinguishable from the mean flow, so it adds to the background's
            covariance and nothing else.
    """

    points: np.ndarray
    directions: np.ndarray
    along: np.ndarray
    noise_std_mps: float
    common_std_mps: float = 0.0

    def __post_init__(self) -> None:
        n = np.shape(self.along)[0]
        if np.shape(self.points) != (n, 2) or np.shape(self.directions) != (n, 2):
            raise ValueError(
                f"BeamData needs points (n, 2), directions (n, 2), along (n,); got "
                f"{np.shape(self.points)}, {np.shape(self.directions)}, {np.shape(self.along)}"
            )
        if not self.noise_std_mps > 0:
            raise ValueError(f"noise_std_mps must be > 0; got {self.noise_std_mps}")


@dataclass(frozen=True)
class BeamFit:
    """Result of :func:`fit_beams`.

    Attributes:
        vortices: (m, 4) reported ``[x, y, Γ, δ]`` (the tracker's measurement rows).
        vortex_covs: (m, 4, 4) their covariances.
        background: (2,) mean flow [m/s], or None when not fitted.
        background_cov: (2, 2), or None.
        chi2: final sum of squared normalised residuals; n_bins: number of cells.
        n_new: vortices found in the residual this scan.
    """

    vortices: np.ndarray
    vortex_covs: np.ndarray
    background: np.ndarray | None
    background_cov: np.ndarray | None
    chi2: float
    n_bins: int
    n_new: int = 0


def model_along_beam(
    data: BeamData, vortices: np.ndarray, background: np.ndarray | None = None
) -> np.ndarray:
    """Along-beam velocity (n,) of ``background`` (2,) + vortices (k, 4) ``[x, y, Γ, δ]``."""
    v = np.zeros(data.points.shape)
    if background is not None:
        v = v + np.asarray(background, float)
    for x, y, g, d in np.asarray(vortices, float).reshape(-1, 4):
        v = v + lamb_oseen_velocity(data.points, np.array([x, y]), g, d)
    return np.einsum("nj,nj->n", v, data.directions)


def _along_jacobian(data: BeamData, vortices: np.ndarray, with_background: bool) -> np.ndarray:
    """d(along-beam model)/d(parameters) -> (n, 2·bg + 4 k), columns [bu, bv, (x, y, Γ, δ)_j].

    With ``c = Γ/2π``, ``K(r², δ) = (1 - e^{-s}) / r²``, ``s = r²/δ²``, the Lamb-Oseen
    velocity is ``c K (-dy, dx)``, ``(dx, dy) = p - (x, y)``; then
    ``∂v/∂x = c (2 dx dy K', -(2 dx² K' + K))``, ``∂v/∂y = c (2 dy² K' + K, -2 dx dy K')``,
    ``∂v/∂Γ = K (-dy, dx) / 2π``, ``∂v/∂δ = c (-2 e^{-s} / δ³) (-dy, dx)``, with
    ``K' = ∂K/∂r² = (s e^{-s} - (1 - e^{-s})) / r⁴`` (→ -1/(2δ⁴) at the centre).
    """
    d = data.directions
    cols = [d[:, 0], d[:, 1]] if with_background else []
    for x0, y0, g, delta in np.asarray(vortices, float).reshape(-1, 4):
        dx = data.points[:, 0] - x0
        dy = data.points[:, 1] - y0
        r2 = dx * dx + dy * dy
        d2 = delta * delta
        s = r2 / d2
        small = s < 1e-4
        s_safe = np.where(small, 1.0, s)
        r2_safe = np.where(small, 1.0, r2)
        e = np.exp(-s)
        one_m = -np.expm1(-s_safe)
        K = np.where(small, (1.0 - 0.5 * s) / d2, one_m / r2_safe)
        Kp = np.where(
            small,
            -0.5 / (d2 * d2) + s / (3.0 * d2 * d2),
            (s_safe * np.exp(-s_safe) - one_m) / (r2_safe * r2_safe),
        )
        c = g / (2.0 * np.pi)
        dvx_dx, dvy_dx = c * 2 * dx * dy * Kp, -c * (2 * dx * dx * Kp + K)
        dvx_dy, dvy_dy = c * (2 * dy * dy * Kp + K), -c * 2 * dx * dy * Kp
        kd = -2.0 * e / (d2 * delta)
        cols += [
            dvx_dx * d[:, 0] + dvy_dx * d[:, 1],
            dvx_dy * d[:, 0] + dvy_dy * d[:, 1],
            (K / (2.0 * np.pi)) * (-dy * d[:, 0] + dx * d[:, 1]),
            c * kd * (-dy * d[:, 0] + dx * d[:, 1]),
        ]
    if not cols:
        return np.zeros((data.points.shape[0], 0))
    return np.stack(cols, axis=-1)


def _unit_gamma_along(data: BeamData, centres: np.ndarray, deltas: np.ndarray) -> np.ndarray:
    """Along-beam velocity per unit Γ of candidate vortices: (c,) centres (c, 2) -> (c, n)."""
    rel = data.points[None, :, :] - centres[:, None, :]
    r2 = (rel**2).sum(-1)
    s = r2 / (deltas[:, None] ** 2)
    k = np.where(s < 1e-8, 1.0 / deltas[:, None] ** 2, -np.expm1(-s) / np.maximum(r2, 1e-300))
    k = k / (2.0 * np.pi)
    vx, vy = -k * rel[..., 1], k * rel[..., 0]
    return vx * data.directions[None, :, 0] + vy * data.directions[None, :, 1]


def _search_new_vortex(
    data: BeamData, residual: np.ndarray, spacing_m: float, margin_m: float, deltas
) -> tuple[np.ndarray, float] | None:
    """Best single new vortex for ``residual`` (n,): ([x, y, Γ, δ], χ² removed) or None.

    The search is coarse (the least-squares fit refines it): at most ``_SEARCH_CELLS`` cells
    (every k-th) and at most ``_SEARCH_NODES`` candidate centres per axis, so a 36-bearing
    pre-departure sweep costs about what one ping does.
    """
    stride = max(1, int(np.ceil(data.points.shape[0] / _SEARCH_CELLS)))
    if stride > 1:
        sub = slice(None, None, stride)
        data = BeamData(data.points[sub], data.directions[sub], data.along[sub], data.noise_std_mps)
        residual = residual[sub]
    lo = data.points.min(axis=0) - margin_m
    hi = data.points.max(axis=0) + margin_m
    spacing_m = max(spacing_m, float(np.max(hi - lo)) / _SEARCH_NODES)
    gx = np.arange(lo[0], hi[0] + 1e-9, spacing_m)
    gy = np.arange(lo[1], hi[1] + 1e-9, spacing_m)
    cx, cy = np.meshgrid(gx, gy)
    centres = np.stack((cx.ravel(), cy.ravel()), -1)
    best = None
    sigma2 = data.noise_std_mps**2
    for d in deltas:
        g = _unit_gamma_along(data, centres, np.full(len(centres), float(d)))  # (c, n)
        gg = (g * g).sum(-1)
        gr = g @ residual
        gain = np.where(gg > 0, gr * gr / np.maximum(gg, 1e-300), 0.0) / sigma2
        i = int(np.argmax(gain))
        if best is None or gain[i] > best[1]:
            best = (np.array([*centres[i], gr[i] / gg[i], float(d)]), float(gain[i]))
    return best


def fit_beams(
    data: BeamData,
    start: np.ndarray,
    *,
    background_start: np.ndarray | None = None,
    fit_background: bool = True,
    influence_factor: float = 2.0,
    max_new: int = 2,
    new_vortex_chi2: float = 100.0,
    search_spacing_m: float = 25.0,
    search_margin_m: float = 150.0,
    search_deltas: tuple[float, ...] = (40.0, 70.0, 110.0),
    delta_bounds: tuple[float, float] = (5.0, 400.0),
    max_position_std_m: float = 30.0,
) -> BeamFit:
    """Fit mean flow + vortex parameters to beam cells (see the module docstring).

    Args:
        data: the cells.
        start: (k, 4) the tracker's predicted vortices ``[x, y, Γ, δ]`` at the ping time.
        background_start: (2,) start of the mean flow (e.g. its filter's prediction).
        fit_background: estimate ``b``; otherwise ``b = 0`` (or ``background_start``) is fixed.

    Returns:
        :class:`BeamFit`.
    """
    start = np.asarray(start, float).reshape(-1, 4)
    b0 = np.zeros(2) if background_start is None else np.asarray(background_start, float)
    sigma = float(data.noise_std_mps)
    # 1. Vortices that reach the cells are fitted, the others are fixed known contributions.
    if len(start):
        dist = np.min(
            np.hypot(*(data.points[None, :, :] - start[:, None, :2]).transpose(2, 0, 1)), axis=1
        )
        near = dist <= influence_factor * np.abs(start[:, 3])
    else:
        near = np.zeros(0, bool)
    fitted = [row.copy() for row in start[near]]
    fixed = start[~near]
    z = data.along - (model_along_beam(data, fixed) if len(fixed) else 0.0)
    nb = 2 if fit_background else 0
    z_eff = z if fit_background else z - model_along_beam(data, np.zeros((0, 4)), b0)

    def unpack(theta):
        b = theta[:2] if fit_background else None
        return b, theta[nb:].reshape(-1, 4)

    def residual(theta):
        b, vort = unpack(theta)
        return (model_along_beam(data, vort, b) - z_eff) / sigma

    def jacobian(theta):
        _, vort = unpack(theta)
        return _along_jacobian(data, vort, fit_background) / sigma

    def solve(vort_list):
        theta0 = np.concatenate([b0 if fit_background else np.zeros(0)] + [v for v in vort_list])
        if theta0.size == 0:
            return theta0, residual(theta0), None
        theta0 = theta0.copy()
        theta0[nb + 3 :: 4] = np.clip(theta0[nb + 3 :: 4], *delta_bounds)
        # Levenberg-Marquardt (MINPACK): unbounded, a few times faster than the bounded
        # trust region here (no SVD of the n x p Jacobian per step). The model depends on δ
        # only through δ², so a negative δ is the same vortex; it is folded back and clipped.
        res = least_squares(
            residual, theta0, jac=jacobian, method="lm", x_scale="jac", max_nfev=200
        )
        x = res.x.copy()
        x[nb + 3 :: 4] = np.clip(np.abs(x[nb + 3 :: 4]), *delta_bounds)
        return x, residual(x), jacobian(x)

    theta, r, jac = solve(fitted)
    # 2. New vortices in the residual.
    n_new = 0
    # Search only when the residual is more than noise (most scans in flight are explained).
    while n_new < max_new and float((r**2).sum()) - max(r.size - theta.size, 1) > new_vortex_chi2:
        cand = _search_new_vortex(
            data, -r * sigma, search_spacing_m, search_margin_m, search_deltas
        )
        if cand is None or cand[1] < new_vortex_chi2:
            break
        _, vort = unpack(theta)
        trial = [v for v in vort] + [cand[0]]
        theta_t, r_t, jac_t = solve(trial)
        if (r**2).sum() - (r_t**2).sum() < new_vortex_chi2:
            break
        theta, r, jac = theta_t, r_t, jac_t
        n_new += 1
    # 3. Covariance σ² (JᵀJ)⁻¹ of the parameters (J is already in units of σ).
    b, vort = unpack(theta)
    chi2 = float((r**2).sum())
    n = r.size
    dof = max(n - theta.size, 1)
    inflate = max(1.0, chi2 / dof)
    if jac is not None and theta.size:
        jtj = jac.T @ jac
        cov = np.linalg.pinv(jtj + 1e-12 * np.eye(theta.size)) * inflate
    else:
        cov = np.zeros((theta.size, theta.size))
    rows, covs = [], []
    for j in range(len(vort)):
        sl = slice(nb + 4 * j, nb + 4 * j + 4)
        c = cov[sl, sl]
        c = 0.5 * (c + c.T)
        if np.sqrt(max(c[0, 0], c[1, 1])) <= max_position_std_m and np.all(np.diag(c) > 0):
            rows.append(vort[j])
            covs.append(c + np.diag([1e-6, 1e-6, 1e-6, 1e-6]))
    bg_cov = cov[:2, :2] + np.eye(2) * data.common_std_mps**2 if fit_background else None
    return BeamFit(
        vortices=np.array(rows).reshape(-1, 4),
        vortex_covs=np.array(covs).reshape(-1, 4, 4),
        background=None if b is None else np.asarray(b, float),
        background_cov=None if bg_cov is None else 0.5 * (bg_cov + bg_cov.T),
        chi2=chi2,
        n_bins=n,
        n_new=n_new,
    )
