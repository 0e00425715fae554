"""Parameters of the 3D Voronoi model and of a simulation run, validated at construction."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

from .._toml import read_toml

INITIAL_STATES = ("bilayer", "random", "bcc", "fcc", "hexagonal_prisms", "hcp")
TYPE_RULES = ("default", "random", "slab", "sphere")
#: the kept triangulations a kinetic run can use (SimParams.engine)
ENGINES = ("kinetic", "periodic")


@dataclass(frozen=True)
class SimParams:
    """Everything that defines a run of the paper's model (paper eq. 1, SM eqs. S1-S2).

    Units: the mean cell volume is 1 (lengths in l0), time in units of the mobility (mu = 1).

    Parameters
    ----------
    n : int
        Number of cells.
    s0 : float
        Preferred shape index (dimensionless; the rigidity transition is near 5.41).
    kv : float
        Volume stiffness k_v (paper: 1).
    sigma : float
        Heterotypic interfacial tension, counted once per heterotypic facet.
    v0 : float
        Self-propulsion speed (paper: 0.1).
    Dr : float
        Rotational diffusion constant D_r of the polarity (paper: 1).
    dt : float
        Time step (paper: 0.01).
    seed : int
        Seed of the random stream (initial state, polarities and noise).
    steps : int
        Number of dynamics steps of a run.
    initial : str
        Initial state: one of ``INITIAL_STATES``.
    types : str
        Type assignment: "default" (the initial state's own: bilayer = z-slabs, others random
        halves), "random", "slab" (half the box along z), "sphere" (type 1 inside a sphere of
        half the cells).
    log_every, trajectory_every, checkpoint_every : int
        Intervals in steps; 0 switches a writer off (checkpoints cannot be switched off).
    interactions : bool
        False turns the Voronoi forces off (free self-propelled particles, a test).
    kinetic : bool
        Keep the Delaunay triangulation between steps and repair it by flips and local
        re-triangulation (:class:`hitgeom.geometry.kinetic.KineticTriangulation`) instead of
        rebuilding it (the default: 2-2.5x faster per step at N = 512-32768, see
        docs/performance.md); the forces are those of a fresh build to ~1e-12. It is rebuilt at
        every checkpoint, so a resumed run stays bit for bit the same. False rebuilds every step.
    engine : {"kinetic", "periodic"}
        Which kept triangulation ``kinetic`` runs on: "kinetic", the Delaunay triangulation of
        the points and an image shell (:class:`~hitgeom.geometry.kinetic.KineticTriangulation`),
        or "periodic", the periodic triangulation of the points alone
        (:class:`~hitgeom.geometry.periodic.PeriodicEngine`; ~1.6x faster per step at N = 512,
        docs/performance.md). Both give a fresh build's tessellation after every step, so a
        campaign may switch between resumes (:mod:`hitgeom.calibrate.sweep`); a run that did is
        no longer bit for bit an uninterrupted one.
    """

    n: int = 512
    s0: float = 5.5
    kv: float = 1.0
    sigma: float = 0.0
    v0: float = 0.1
    Dr: float = 1.0
    dt: float = 0.01
    seed: int = 0
    steps: int = 1000
    initial: str = "bilayer"
    types: str = "default"
    log_every: int = 100
    trajectory_every: int = 1000
    checkpoint_every: int = 1000
    interactions: bool = True
    kinetic: bool = True
    engine: str = "kinetic"

    def __post_init__(self):
        def fail(msg):
            raise ValueError(f"SimParams: {msg}")

        for name in ("n", "seed", "steps", "log_every", "trajectory_every", "checkpoint_every"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                fail(f"{name} must be an integer; got {v!r}")
        for name in ("s0", "kv", "sigma", "v0", "Dr", "dt"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                fail(f"{name} must be a finite number; got {v!r}")
        if self.n < 2:
            fail(f"n must be at least 2 cells; got {self.n}")
        if self.seed < 0:
            fail(f"seed must be >= 0; got {self.seed}")
        if self.steps < 0:
            fail(f"steps must be >= 0; got {self.steps}")
        if self.kv < 0 or self.v0 < 0 or self.Dr < 0:
            fail("kv, v0 and Dr must be >= 0")
        if self.sigma < 0:
            fail(f"sigma must be >= 0 (a tension); got {self.sigma}")
        if not 3.0 < self.s0 < 10.0:
            fail(f"s0 = {self.s0} is not a 3D shape index (the sphere has 4.836; try 5.0-6.0)")
        if not 0 < self.dt <= 0.1:
            fail(f"dt must be in (0, 0.1] (paper: 0.01); got {self.dt}")
        if self.initial not in INITIAL_STATES:
            fail(f"initial must be one of {', '.join(INITIAL_STATES)}; got {self.initial!r}")
        if self.types not in TYPE_RULES:
            fail(f"types must be one of {', '.join(TYPE_RULES)}; got {self.types!r}")
        for name in ("log_every", "trajectory_every"):
            if getattr(self, name) < 0:
                fail(f"{name} must be >= 0 (0 switches it off)")
        if self.checkpoint_every < 1:
            fail("checkpoint_every must be >= 1")
        for name in ("interactions", "kinetic"):
            if not isinstance(getattr(self, name), bool):
                fail(f"{name} must be true or false; got {getattr(self, name)!r}")
        if self.engine not in ENGINES:
            fail(f"engine must be one of {', '.join(map(repr, ENGINES))}; got {self.engine!r}")

    # ------------------------------------------------------------------ files
    @classmethod
    def from_dict(cls, d: dict) -> "SimParams":
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ValueError(
                f"SimParams: unknown parameter(s) {', '.join(unknown)}; known: {', '.join(sorted(names))}"
            )
        return cls(**d)

    @classmethod
    def from_toml(cls, path) -> "SimParams":
        """Read a ``[simulation]`` table (or a flat file) of parameters."""
        data = read_toml(path, "config")
        return cls.from_dict(data.get("simulation", data))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_toml(self) -> str:
        lines = ["[simulation]"]
        for k, v in self.to_dict().items():
            if isinstance(v, bool):
                val = "true" if v else "false"
            elif isinstance(v, str):
                val = f'"{v}"'
            else:
                val = repr(v)
            lines.append(f"{k} = {val}")
        return "\n".join(lines) + "\n"

    def replace(self, **changes) -> "SimParams":
        return dataclasses.replace(self, **changes)
