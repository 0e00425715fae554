"""A calibration campaign: the (s0, sigma) grid, replicates and the steady-state protocol.

A campaign file is TOML::

    [campaign]
    name = "default"
    seed = 2026                  # campaign seed; each run's seed derives from it and its grid point
    replicates = 2               # independent runs per grid point
    s0 = [5.3, 5.4, 5.5, 5.6, 5.7]
    sigma = [0.0, 0.03, 0.1, 0.3, 1.0, 2.0, 4.0]

    [protocol]
    equilibrate_steps = 10000    # bilayer start -> steady state (not measured)
    snapshots = 5                # measured snapshots per run ...
    snapshot_every = 2000        # ... this many steps apart (well separated)

    [simulation]                 # any SimParams field except s0, sigma, seed, steps, initial
    n = 512
    kinetic = true
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .._toml import read_toml
from ..sim.params import SimParams

#: SimParams fields a campaign sets per run; the [simulation] table may not set them
_PER_RUN = ("s0", "sigma", "seed", "steps", "initial", "types", "trajectory_every", "checkpoint_every")


@dataclass(frozen=True)
class RunSpec:
    """One simulation of a campaign: a grid point, a replicate and its parameters."""

    run_id: str
    s0: float
    sigma: float
    replicate: int
    params: SimParams
    equilibrate_steps: int
    snapshot_every: int
    snapshots: int

    @property
    def snapshot_steps(self) -> list[int]:
        """The steps at which the run is measured."""
        return [self.equilibrate_steps + k * self.snapshot_every for k in range(1, self.snapshots + 1)]


@dataclass(frozen=True)
class Campaign:
    """A sweep of bilayer steady-state simulations over (s0, sigma) x replicates.

    Parameters
    ----------
    s0, sigma : tuple of float
        Grid of preferred shape indices and heterotypic tensions (sigma >= 0, in units of
        the energy per l0^2 as in the model).
    replicates : int
        Independent runs per grid point (different seeds).
    equilibrate_steps, snapshot_every, snapshots : int
        Protocol: the run is measured at ``equilibrate_steps + k * snapshot_every`` for
        ``k = 1 .. snapshots``.
    base : SimParams
        Everything else of the model (n, v0, Dr, dt, kv, kinetic ...).
    seed : int
        Campaign seed.
    name : str
    """

    s0: tuple
    sigma: tuple
    replicates: int = 2
    equilibrate_steps: int = 10000
    snapshot_every: int = 2000
    snapshots: int = 5
    base: SimParams = field(default_factory=SimParams)
    seed: int = 0
    name: str = "campaign"

    def __post_init__(self):
        def fail(msg):
            raise ValueError(f"campaign: {msg}")

        for name in ("s0", "sigma"):
            vals = getattr(self, name)
            if len(vals) == 0:
                fail(f"the {name} grid is empty")
            if any(not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) for v in vals):
                fail(f"{name} must be a list of numbers; got {list(vals)}")
            if len(set(vals)) != len(vals):
                fail(f"{name} has repeated values: {list(vals)}")
        if min(self.sigma) < 0:
            fail("sigma must be >= 0")
        for name in ("replicates", "equilibrate_steps", "snapshot_every", "snapshots", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                fail(f"{name} must be an integer; got {v!r}")
        if self.replicates < 1 or self.snapshots < 1 or self.snapshot_every < 1 or self.equilibrate_steps < 0:
            fail("replicates, snapshots and snapshot_every must be >= 1, equilibrate_steps >= 0")
        object.__setattr__(self, "s0", tuple(sorted(float(v) for v in self.s0)))
        object.__setattr__(self, "sigma", tuple(sorted(float(v) for v in self.sigma)))
        for s0 in self.s0:  # let SimParams judge every grid value now, not hours into a sweep
            replace(self.base, s0=s0)

    @classmethod
    def from_toml(cls, path) -> "Campaign":
        return cls.from_dict(read_toml(path, "campaign"), source=str(path))

    @classmethod
    def from_dict(cls, data: dict, source: str = "campaign") -> "Campaign":
        unknown = sorted(set(data) - {"campaign", "protocol", "simulation"})
        if unknown:
            raise ValueError(f"{source}: unknown table(s) {', '.join(unknown)}; use [campaign], [protocol], [simulation]")
        camp = dict(data.get("campaign", {}))
        for key in ("s0", "sigma"):
            if key not in camp:
                raise ValueError(f"{source}: [campaign] needs a list {key} = [...]")
        proto = dict(data.get("protocol", {}))
        known = {"equilibrate_steps", "snapshot_every", "snapshots"}
        if set(proto) - known:
            raise ValueError(f"{source}: unknown [protocol] key(s) {', '.join(sorted(set(proto) - known))}; "
                             f"known: {', '.join(sorted(known))}")
        simd = dict(data.get("simulation", {}))
        fixed = sorted(set(simd) & set(_PER_RUN))
        if fixed:
            raise ValueError(f"{source}: [simulation] may not set {', '.join(fixed)} (the campaign sets them per run)")
        known_c = {"name", "seed", "replicates", "s0", "sigma"}
        if set(camp) - known_c:
            raise ValueError(f"{source}: unknown [campaign] key(s) {', '.join(sorted(set(camp) - known_c))}")
        base = SimParams.from_dict({**simd, "initial": "bilayer", "log_every": simd.get("log_every", 500)})
        return cls(s0=tuple(camp["s0"]), sigma=tuple(camp["sigma"]), replicates=camp.get("replicates", 2),
                   seed=camp.get("seed", 0), name=str(camp.get("name", Path(source).stem)), base=base, **proto)

    def to_dict(self) -> dict:
        sim = {k: v for k, v in self.base.to_dict().items() if k not in _PER_RUN}
        return {"campaign": {"name": self.name, "seed": self.seed, "replicates": self.replicates,
                             "s0": list(self.s0), "sigma": list(self.sigma)},
                "protocol": {"equilibrate_steps": self.equilibrate_steps, "snapshot_every": self.snapshot_every,
                             "snapshots": self.snapshots},
                "simulation": sim}

    @property
    def steps(self) -> int:
        """Steps of every run."""
        return self.equilibrate_steps + self.snapshots * self.snapshot_every

    def run_seed(self, s0: float, sigma: float, replicate: int) -> int:
        """The seed of one run: a function of the campaign seed and the run's own values only,
        so that adding grid points never changes the runs already made."""
        key = [self.seed, int(round(s0 * 1e6)), int(round(sigma * 1e9)), replicate]
        return int(np.random.SeedSequence(key).generate_state(1, dtype=np.uint32)[0])

    def runs(self) -> list[RunSpec]:
        """Every run of the campaign, replicates last (so a partial sweep covers the grid first);
        the first replicate in grid order, later ones in :func:`spread_order` (so a partial
        replicate samples the whole grid)."""
        out = []
        ckpt = math.gcd(self.snapshot_every, self.equilibrate_steps) if self.equilibrate_steps else self.snapshot_every
        grid = [(s0, sigma) for s0 in self.s0 for sigma in self.sigma]
        for rep in range(self.replicates):
            for s0, sigma in (grid if rep == 0 else [grid[k] for k in spread_order(len(grid))]):
                    p = replace(self.base, s0=s0, sigma=sigma, seed=self.run_seed(s0, sigma, rep),
                                steps=self.steps, initial="bilayer", types="default",
                                trajectory_every=0, checkpoint_every=ckpt)
                    out.append(RunSpec(run_id=run_id(s0, sigma, rep), s0=s0, sigma=sigma, replicate=rep,
                                       params=p, equilibrate_steps=self.equilibrate_steps,
                                       snapshot_every=self.snapshot_every, snapshots=self.snapshots))
        return out


def spread_order(n: int) -> list[int]:
    """A permutation of range(n) that strides through it by the integer nearest n / golden ratio
    coprime with n, so that any prefix is spread evenly over the sequence."""
    if n <= 2:
        return list(range(n))
    target = n / ((1 + 5 ** 0.5) / 2)
    stride = min((k for k in range(1, n) if math.gcd(k, n) == 1), key=lambda k: abs(k - target))
    return [(k * stride) % n for k in range(n)]


def run_id(s0: float, sigma: float, replicate: int) -> str:
    """File-system-safe name of a run, e.g. ``s0-5.500_sigma-0.3000_r1``."""
    return f"s0-{s0:.3f}_sigma-{sigma:.4f}_r{replicate}"
