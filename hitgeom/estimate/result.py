"""What an estimate returns: numbers, a JSON record, a short table and a figure."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..signatures_registry import SIGMA_FLOOR

#: consistency p-value below which a tissue is reported unlike the calibrated model rather than
#: given a tension: 1 in 1000 of the model's own tissues would be; none of the 280 estimates of
#: held-out model runs through the seven realistic label paths is (smallest p 0.009), while a
#: tense sphere is (p ~ 1e-40; docs/validation.md)
UNLIKE_MODEL_P = 1e-3
#: model-free readings showing a tense interface that make a "below detection" tissue unlike the
#: model
TENSE_READINGS = 2


def model_free_record(readings: pd.DataFrame | None) -> dict | None:
    """The model-free readings as a JSON-ready mapping reading -> value, interval, n, direction."""
    if readings is None:
        return None
    return {r["reading"]: {"value": _finite(r["value"]), "ci95": [_finite(r["ci_low"]), _finite(r["ci_high"])],
                           "n": int(r["n"]), "with_tension": r["with_tension"]}
            for r in readings.to_dict("records")}


def _finite(v):
    return float(v) if np.isfinite(v) else None


class TooFewCells(ValueError):
    """Too few interface cells for an estimate; carries what could be read (``to_dict()``, the
    ``estimate.json`` record with verdict ``too_few_cells``)."""

    def __init__(self, message: str, *, n_interface_cells: int, needed: int, exclusions: dict,
                 model_free: pd.DataFrame | None = None):
        super().__init__(message)
        self.n_interface_cells = int(n_interface_cells)
        self.needed = int(needed)
        self.exclusions = exclusions
        self.model_free = model_free

    def to_dict(self) -> dict:
        return {"verdict": "too_few_cells", "statement": str(self), "sigma": None, "s0": None,
                "n_interface_cells": self.n_interface_cells, "needed_interface_cells": self.needed,
                "exclusions": self.exclusions, "model_free": model_free_record(self.model_free)}


@dataclass(frozen=True)
class EstimateResult:
    """The posterior of sigma (and s0) for one tissue (read-only: a changed copy is
    ``dataclasses.replace(result, ...)``).

    Attributes
    ----------
    sigma : dict
        ``map`` (mode of the marginal posterior in u = log10(sigma + 0.01)), ``median``, ``ci68``
        and ``ci95`` (equal-tailed), ``upper95`` (one-sided 95 % bound), ``below_detection``
        (True when sigma = 0 fits as well as the best fit, Delta chi2 < 3.84, or when the
        one-sided 95 % bound lies below the smallest positive sigma of the table),
        ``delta_chi2_sigma0``; at the other end ``lower95`` (one-sided 95 % bound),
        ``delta_chi2_top`` (of the best fit at the table's largest sigma), ``upper_open`` (that
        fit is within Delta chi2 < 3.84 of the best: the upper ends of the intervals are the
        table's, not the data's) and ``above_range`` (open, and the fit still improves at the
        table's largest sigma: the tissue reads at or above the calibrated range).
    s0 : dict
        ``map``, ``median``, ``ci68``, ``ci95``, ``given``.
    per_signature : DataFrame
        Each signature's value, sampling sd, calibrated value at the best fit and its own sigma
        estimate (median, 68 % interval).
    consistency : dict
        chi2 of the best fit, its degrees of freedom, p-value, ``consistent`` (p >= 0.01).
        Below p = :data:`UNLIKE_MODEL_P` the :attr:`verdict` is ``unlike_model``.
    warnings : list of str
    activity_covariance : (len(u), K, K) ndarray or None
        The activity systematic's covariance along the tension axis that the error budget
        included (``estimate(..., activity="unknown")``), None when it was left out.
    model_free : DataFrame or None
        The model-free readings of the tissue (:func:`hitgeom.measure.model_free_readings`):
        each with its value, interval and how it moves with tension.
    tense_readings : tuple
        The model-free readings that show the interface tense: their 95 % interval lies above
        every untensed tissue of the calibration ((reading, value, ci_low, untensed max) each).
        Two of them make a "below detection" tissue unlike the model.
    """

    sigma: dict
    s0: dict
    per_signature: pd.DataFrame
    consistency: dict
    warnings: list
    n_interface_cells: int
    counts: dict
    signatures: tuple
    values: np.ndarray
    covariance: np.ndarray
    u: np.ndarray
    sigma_grid: np.ndarray
    s0_grid: np.ndarray
    log_posterior: np.ndarray
    posterior_u: np.ndarray
    calibration: dict
    model: object = field(repr=False, default=None)
    systematics: np.ndarray | None = None
    activity_covariance: np.ndarray | None = field(repr=False, default=None)
    model_free: pd.DataFrame | None = None
    tense_readings: tuple = ()

    @property
    def verdict(self) -> str:
        """What the estimate says, in one word: ``unlike_model`` (the signatures disagree with
        each other beyond what the model allows: consistency p < :data:`UNLIKE_MODEL_P`; no
        tension is read off), ``below_detection``, ``above_range`` (the tissue reads at or above
        the table's largest tension, which bounds it from below only) or ``estimate``."""
        if self.consistency["p_value"] < UNLIKE_MODEL_P or self._tense_yet_undetected:
            return "unlike_model"
        if self.sigma["below_detection"]:
            return "below_detection"
        return "above_range" if self.sigma.get("above_range") else "estimate"

    @property
    def _tense_yet_undetected(self) -> bool:
        """The calibrated signatures read no tension while two model-free readings or more show
        the interface tense: the tissue is unlike the model, not untensed."""
        return bool(self.sigma["below_detection"]) and len(self.tense_readings) >= TENSE_READINGS

    @property
    def statement(self) -> str:
        """One sentence a biologist can quote."""
        s = self.sigma
        if self.verdict == "unlike_model":
            c = self.consistency
            if c["p_value"] < UNLIKE_MODEL_P:
                text = (f"unlike the calibrated model: the signatures disagree with each other (chi2 = {c['chi2']:.0f} "
                        f"for {c['dof']} dof, p = {c['p_value']:.1e}), so no tension of the model describes this "
                        "tissue")
            else:
                tense = ", ".join(f"{k} {v:.3g} (95 % {'below' if b < m else 'above'} {b:.3g}; untensed model "
                                  f"tissues {'at least' if b < m else 'at most'} {m:.3g})"
                                  for k, v, b, m in self.tense_readings)
                text = (f"unlike the calibrated model: its signatures read no tension (sigma < {s['upper95']:.3g} at "
                        f"95 %), yet the interface is tense by the model-free readings: {tense}")
            responses = self.responses()
            if responses:
                text += "; " + responses
            return text
        top = float(np.max(self.sigma_grid))
        if s["below_detection"]:
            either = (f"; the data do not exclude the table's largest tension, {top:g}, either"
                      if s.get("upper_open") else "")
            return f"below detection: sigma < {s['upper95']:.3g} at 95 % (consistent with no tension{either})"
        if self.verdict == "above_range":
            return (f"at or above the calibrated range: sigma > {s['lower95']:.3g} at 95 % in units of the model's "
                    f"energy per l0^2 (the table ends at sigma = {top:g} and cannot say how much higher)")
        text = (f"sigma = {s['median']:.3g} (68 %: {s['ci68'][0]:.3g}-{s['ci68'][1]:.3g}; "
                f"95 %: {s['ci95'][0]:.3g}-{s['ci95'][1]:.3g}) in units of the model's energy per l0^2")
        if s.get("upper_open"):
            text += f"; the data do not exclude the table's largest tension ({top:g}), which sets the upper ends"
        return text

    def responses(self) -> str:
        """Which signatures depart from the model's no-tension values, and which way: as the
        model's tension moves them, or against it (empty when none departs)."""
        per = self.per_signature
        if "response" not in per:
            return ""
        parts = []
        for kind, words in (("as_tension", "respond as tension would"),
                            ("beyond_model", "depart further than any tension of the model moves them"),
                            ("against_tension", "depart the way no tension of the model moves them")):
            rows = per[per["response"] == kind]
            if len(rows):
                items = ", ".join(f"{r.signature} {'+' if r.departure_z > 0 else '-'}{abs(r.departure_z):.0f} sd"
                                  for r in rows.itertuples())
                parts.append(f"{items} {words}")
        return "; ".join(parts)

    def to_dict(self) -> dict:
        """JSON-ready record (``estimate.json``); ``sigma.map``, ``sigma.ci68``, ``sigma.ci95`` and
        ``s0.map`` are the stable entry points."""
        per = {r["signature"]: {k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                                for k, v in r.items() if k != "signature"}
               for r in self.per_signature.to_dict("records")}
        return {"verdict": self.verdict, "statement": self.statement, "sigma": self.sigma, "s0": self.s0,
                "tense_readings": [{"reading": k, "value": v, "ci95_bound": b, "untensed_extreme": m}
                                   for k, v, b, m in self.tense_readings],
                "units": {"sigma": "model energy per l0^2 (k_v = 1, unit mean cell volume)", "s0": "dimensionless",
                          "sigma_interpolation": f"log10(sigma + {SIGMA_FLOOR})"},
                "n_interface_cells": self.n_interface_cells, "counts": self.counts,
                "signatures": per, "consistency": self.consistency, "warnings": self.warnings,
                "calibration": self.calibration, "activity_systematic": self.activity_covariance is not None,
                "model_free": model_free_record(self.model_free)}

    def report(self) -> str:
        """The estimate as text (what ``hitgeom estimate`` prints): the statement; sigma and s0
        unless the tissue is unlike the model; each signature's value, its calibrated value
        without tension, its departure and direction, and its own sigma; the model-free
        readings."""
        s, s0, c = self.sigma, self.s0, self.consistency
        lines = [self.statement]
        if self.verdict != "unlike_model":
            lines.append(f"sigma: MAP {s['map']:.3g}, median {s['median']:.3g}, 68 % [{s['ci68'][0]:.3g}, "
                         f"{s['ci68'][1]:.3g}], 95 % [{s['ci95'][0]:.3g}, {s['ci95'][1]:.3g}]")
            lines.append(f"s0: {s0['map']:.3f} (given)" if s0["given"] else
                         f"s0: MAP {s0['map']:.3f}, 68 % [{s0['ci68'][0]:.3f}, {s0['ci68'][1]:.3f}] (from the data)")
        lines.append(f"consistency of the signatures: chi2 = {c['chi2']:.1f} for {c['dof']} dof (p = {c['p_value']:.2g})")
        lines.append("intervals include the tissue's unknown activity (its systematic; --activity table leaves it out)"
                     if self.activity_covariance is not None else
                     "intervals assume the tissue's activity is the calibration's (no activity systematic)")
        per = self.per_signature
        cols = ["signature", "value", "calibrated_no_tension", "departure_z", "response", "sigma_median"]
        tab = per[[k for k in cols if k in per]].rename(columns={"calibrated_no_tension": "no_tension",
                                                                 "departure_z": "departure_sd",
                                                                 "sigma_median": "own_sigma"})
        lines.append(tab.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
        if self.model_free is not None:
            mf = self.model_free
            lines.append("model-free readings (95 %; how each moves with tension, whatever the mechanics):")
            lines += [f"  {r.reading:20s} {r.value:.3g} [{r.ci_low:.3g}, {r.ci_high:.3g}]  {r.with_tension} with tension"
                      for r in mf.itertuples()]
        return "\n".join(lines)

    def table(self) -> pd.DataFrame:
        """A short table: the joint estimate and each signature's own."""
        s = self.sigma
        rows = [{"estimate": "all signatures", "sigma_median": s["median"], "ci68_low": s["ci68"][0],
                 "ci68_high": s["ci68"][1], "ci95_low": s["ci95"][0], "ci95_high": s["ci95"][1]}]
        for r in self.per_signature.itertuples():
            if np.isfinite(r.sigma_median):
                rows.append({"estimate": r.signature, "sigma_median": r.sigma_median,
                             "ci68_low": r.sigma_ci68_low, "ci68_high": r.sigma_ci68_high,
                             "ci95_low": np.nan, "ci95_high": np.nan})
        return pd.DataFrame(rows)

    def figure(self, path=None, *, title: str | None = None):
        """Each signature's calibration curve at the estimated s0 with the measured band, and the
        posterior of sigma; saved to ``path`` when given. Returns the matplotlib figure."""
        import matplotlib

        if path is not None:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        m = self.model
        names = list(self.signatures)
        ncols = 3
        nrows = int(np.ceil((len(names) + 1) / ncols))
        fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.2 * nrows), squeeze=False)
        x = self.sigma_grid + SIGMA_FLOOR
        mean, std, _, ncal = m.at_s0(self.s0["map"])
        band = std[0] * np.sqrt(ncal[0][:, None] / self.n_interface_cells)
        lo, hi = self.sigma["ci68"]
        for k, name in enumerate(names):
            ax = axes.flat[k]
            ax.plot(x, mean[0, :, k], color="C0", label=f"calibration, s0 = {self.s0['map']:.2f}")
            ax.fill_between(x, mean[0, :, k] - band[:, k], mean[0, :, k] + band[:, k], color="C0", alpha=0.25)
            v, sd = self.values[k], np.sqrt(self.covariance[k, k])
            syst2 = 0.0 if self.systematics is None else float(self.systematics[k]) ** 2
            if self.activity_covariance is not None:  # at the estimate's tension
                j = int(np.argmin(np.abs(self.sigma_grid - self.sigma["median"])))
                syst2 += float(self.activity_covariance[j, k, k])
            syst = np.sqrt(syst2)
            tot = np.sqrt(sd**2 + syst2)
            if syst > 0:
                ax.axhspan(v - tot, v + tot, color="C3", alpha=0.12, label="+ systematic")
            ax.axhspan(v - sd, v + sd, color="C3", alpha=0.25)
            ax.axhline(v, color="C3", lw=1, label="measured (bootstrap sd)")
            ax.axvspan(lo + SIGMA_FLOOR, hi + SIGMA_FLOOR, color="0.5", alpha=0.15)
            ax.set_xscale("log")
            ax.set_title(name, fontsize=9)
            ax.set_xlabel(f"sigma + {SIGMA_FLOOR}")
        axes.flat[0].legend(fontsize=7)
        ax = axes.flat[len(names)]
        ax.plot(x, self.posterior_u, color="k")
        ax.axvspan(lo + SIGMA_FLOOR, hi + SIGMA_FLOOR, color="0.5", alpha=0.3, label="68 %")
        ax.set_xscale("log")
        ax.set_xlabel(f"sigma + {SIGMA_FLOOR}")
        ax.set_ylabel("posterior density in log10")
        ax.set_title(self.statement if len(self.statement) < 60 else "posterior of sigma", fontsize=9)
        ax.legend(fontsize=7)
        for a in list(axes.flat)[len(names) + 1:]:
            a.axis("off")
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=110)
            plt.close(fig)
        return fig
