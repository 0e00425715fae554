"""The likelihood of measured signatures over (s0, sigma) and what is read off the posterior.

For signatures m (K) measured on a tissue with n interface cells, at every point theta of the
fine (s0, u) grid of a :class:`~.model.CalibrationModel`:

    r = m - mean(theta)
    var_k = max(bootstrap var_k, std_k(theta)^2 n_cal(theta) / n) + sem_k(theta)^2 + syst_k^2
            + interp_k^2
    Sigma = S^2 (D R D + C(u)),  D = diag(sqrt(var)),  R = (1 - SHRINK) R_boot + SHRINK I
    log L = -1/2 r^T Sigma^-1 r - 1/2 log det Sigma

The sampling variance is the larger of the tissue's own bootstrap and the calibration's
snapshot scatter rescaled to the number of interface cells measured (the bootstrap treats
cells as independent and can underestimate it; the rescaled scatter includes the correlations
of neighbouring cells in the model); the calibration mean's own error and any systematic error
of the measurement (e.g. voxelisation) and the interpolation error of the calibration surfaces
add to it. C(u) is a systematic covariance that keeps its own correlations between signatures
(the tissue's unknown activity, which moves them together; zero when not asked for). The correlation between signatures is that of the bootstrap, shrunk towards
independence. S^2 = max(1, chi2_min / dof) is the scale factor of signatures that disagree with
each other (the Particle Data Group's rule for inconsistent measurements): where the best fit is
worse than the stated errors allow, every error is scaled up until it is not. The prior is flat
in s0 and in u over the calibrated ranges.
"""

from __future__ import annotations

import numpy as np

#: shrinkage of the bootstrap correlation matrix towards the identity
SHRINK = 0.2
#: Delta(-2 log L) of the best sigma = 0 fit below which the data are consistent with no tension
#: (95 %, one parameter)
DETECTION_DCHI2 = 3.841


def signature_variance(model, boot_var, n_interface, *, systematics=None, s0=None, shared=None):
    """Variance of each signature about the calibration mean on the model's grid (shaped like
    ``model.mean``, or its one-s0 slice with ``s0`` given): the tissue's sampling variance or the
    model's tissue-to-tissue spread for ``n_interface`` interface cells, whichever is larger, plus
    the error of the calibration mean, the systematics, the interpolation error and the diagonal
    of a ``shared`` systematic covariance (see :func:`log_likelihood`)."""
    K = len(boot_var)
    _, std, sem, ncal = (model.mean, model.std, model.sem, model.n_cal) if s0 is None else model.at_s0(s0)
    syst = np.zeros(K) if systematics is None else np.asarray(systematics, float)
    interp = np.zeros(K) if model.interp_sd is None else np.asarray(model.interp_sd, float)
    var = np.maximum(boot_var, std**2 * (ncal[..., None] / float(n_interface))) + sem**2 + syst**2 + interp**2
    if shared is not None:
        var = var + np.diagonal(shared, axis1=-2, axis2=-1)
    return var


def log_likelihood(model, values, boot_cov, n_interface, *, systematics=None, s0=None, scale=1.0, shared=None):
    """log L on the model's grid: (len(s0 grid), len(u)) or, with ``s0`` given, (1, len(u)).
    ``scale`` multiplies the whole covariance (the scale factor of inconsistent signatures).
    ``shared`` (len(u), K, K) is a systematic covariance along u with its own correlations (the
    activity's, :func:`~.systematics.activity_covariance`), added to the covariance as it is."""
    values = np.asarray(values, float)
    K = len(values)
    boot_var = np.diag(boot_cov).copy()
    sd = np.sqrt(np.where(boot_var > 0, boot_var, 1.0))
    R = boot_cov / np.outer(sd, sd)
    R = np.where(np.isfinite(R), R, 0.0)
    np.fill_diagonal(R, 1.0)
    R = (1.0 - SHRINK) * R + SHRINK * np.eye(K)
    mean = model.mean if s0 is None else model.at_s0(s0)[0]
    var = signature_variance(model, boot_var, n_interface, systematics=systematics, s0=s0)
    D = np.sqrt(var * scale)
    cov = D[..., :, None] * R * D[..., None, :]
    if shared is not None:
        cov = cov + scale * np.asarray(shared, float)
    r = values - mean
    sol = np.linalg.solve(cov, r[..., None])[..., 0]
    chi2 = np.einsum("...k,...k->...", r, sol)
    _, logdet = np.linalg.slogdet(cov)
    return -0.5 * chi2 - 0.5 * logdet, chi2


def _trapezoid(y, x):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def quantiles(x, density, qs):
    """Quantiles of a 1D density tabulated on increasing x (piecewise linear CDF)."""
    d = np.maximum(np.asarray(density, float), 0.0)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (d[1:] + d[:-1]) * np.diff(x))])
    if cdf[-1] <= 0:
        return np.full(len(qs), np.nan)
    cdf /= cdf[-1]
    return np.interp(qs, cdf, x)


def summarize_1d(u, logpost_u, transform):
    """MAP, median, 68 / 95 % equal-tailed intervals and one-sided 95 % bounds of a 1D posterior
    given on u."""
    p = np.exp(logpost_u - logpost_u.max())
    q = quantiles(u, p, [0.5, 0.16, 0.84, 0.025, 0.975, 0.95, 0.05])
    return {"map": float(transform(u[np.argmax(p)])), "median": float(transform(q[0])),
            "ci68": [float(transform(q[1])), float(transform(q[2]))],
            "ci95": [float(transform(q[3])), float(transform(q[4]))],
            "upper95": float(transform(q[5])), "lower95": float(transform(q[6]))}, p / max(_trapezoid(p, u), 1e-300)
