"""Run a campaign on Dask: a local cluster by default, or any existing Dask scheduler.

Each run is one Dask task (:func:`~hitgeom.calibrate.runner.run_calibration`) that stores its
own result the moment it finishes, so the sweep's state is the table directory itself: a
killed or interrupted sweep restarted with the same command submits only the runs without a
result and continues the unfinished ones from their checkpoints.
"""

from __future__ import annotations

import json
from pathlib import Path

from .._atomic import write_text_atomic
from .campaign import Campaign
from .runner import result_path, run_calibration
from .tasks import run_tasks
from .table import CalibrationTable


def pending_runs(campaign: Campaign, outdir) -> list:
    """The runs of ``campaign`` that have no stored result in ``outdir`` yet."""
    return [spec for spec in campaign.runs() if not result_path(outdir, spec).exists()]


#: [simulation] keys that choose how, not what, is computed: a campaign may change them between
#: resumes (the engines give the same tessellation after every step; each run records its own)
IMPLEMENTATION_KEYS = ("engine",)


def _model(table):
    return {k: v for k, v in table.items() if k not in IMPLEMENTATION_KEYS} if isinstance(table, dict) else table


def _only_new_tensions_step_finer(old: dict, mine: dict) -> bool:
    """Whether the protocols differ only by a ``dt_sigma`` given now, at or above every tension
    of the stored grid: then no stored run's protocol changes, only the new tensions' does."""
    a, b = dict(old.get("protocol", {})), dict(mine["protocol"])
    if a.pop("dt_sigma", None) is not None or b.get("dt_sigma") is None:
        return False
    top = max(old.get("campaign", {}).get("sigma", [0.0]) or [0.0])
    return b.pop("dt_sigma") >= top and a == b


def _check_campaign(campaign: Campaign, outdir: Path) -> None:
    """A table directory belongs to one campaign protocol: refuse to mix in another."""
    stored = outdir / "campaign.json"
    mine = campaign.to_dict()
    if stored.exists():
        old = json.loads(stored.read_text())
        try:  # a campaign.json written before a protocol key existed reads with that key's default
            old = Campaign.from_dict(old).to_dict()
        except ValueError:
            pass
        same = {k: _model(old.get(k)) == _model(mine[k]) for k in ("protocol", "simulation")}
        if not same["protocol"] and _only_new_tensions_step_finer(old, mine):
            same["protocol"] = True
        if not all(same.values()):
            what = ", ".join(k for k, v in same.items() if not v)
            raise ValueError(f"{outdir} holds runs of a campaign with another [{what}]; use a new output "
                             "directory (only the grid and replicates may change between resumes, and dt_sigma be "
                             "given at or above every tension already run)")
    outdir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(stored, json.dumps(mine, indent=2))


def calibrate(campaign: Campaign, outdir, *, scheduler: str | None = None, n_workers: int | None = None,
              progress: bool = True, keep_work: bool = False) -> CalibrationTable:
    """Run every pending run of ``campaign`` and write the calibration table to ``outdir``.

    Parameters
    ----------
    campaign : Campaign
    outdir : path
        Table directory; rerunning with the same directory resumes.
    scheduler : str, optional
        Address of an existing Dask scheduler (e.g. ``tcp://host:8786``, one started by
        dask-jobqueue on a SLURM cluster). Default: a local cluster with one single-threaded
        worker process per core.
    n_workers : int, optional
        Workers of the local cluster (default: the number of cores); 1 runs the runs one after
        another in this process, without a cluster.
    progress : bool
        Progress bar of runs done, with ETA (tqdm, stderr).

    Returns
    -------
    CalibrationTable
        The table of every finished run of the campaign (also written to ``outdir``).

    Raises
    ------
    ValueError
        When runs failed: after the others have finished and the table of the finished runs
        is written; the message names one failure.
    """
    outdir = Path(outdir)
    _check_campaign(campaign, outdir)
    todo = pending_runs(campaign, outdir)
    keys = {f"hitgeom-{campaign.name}-{spec.run_id}": spec.run_id for spec in todo}
    failed = run_tasks(run_calibration, todo, keys=list(keys), kwargs={"outdir": str(outdir), "keep_work": keep_work},
                       scheduler=scheduler, n_workers=n_workers, progress=progress, desc="calibrate", unit="run",
                       total=len(campaign.runs()))
    failed = {keys[k]: v for k, v in failed.items()}
    table = write_table(campaign, outdir)
    if failed:
        first = next(iter(failed.items()))
        raise ValueError(f"{len(failed)} run(s) failed (the table holds the {len(table.runs)} finished ones; "
                         f"rerun to retry them from their checkpoints), e.g. {first[0]}: {first[1]}")
    return table


def write_table(campaign: Campaign, outdir) -> CalibrationTable:
    """(Re)build the tables of ``outdir`` from the stored results of the campaign's runs."""
    results = []
    for spec in campaign.runs():
        f = result_path(outdir, spec)
        if f.exists():
            results.append(json.loads(f.read_text()))
    table = CalibrationTable.from_results(results, campaign)
    table.save(outdir)
    return table
