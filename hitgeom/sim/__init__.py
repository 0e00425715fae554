"""The paper's 3D Voronoi model with heterotypic interfacial tension.

- :func:`energy_and_forces`: energy (paper eq. 1) and analytic forces.
- :class:`SimParams`: validated parameters, loadable from TOML.
- :class:`State`, :func:`step`: overdamped self-propelled dynamics as a pure step function.
- :func:`minimize`: FIRE, CG and L-BFGS to a stated force tolerance.
- :func:`initial_state`, :func:`lattice`, :func:`assign_types`: the paper's initial states.
- :class:`Simulation`: a run with logs, a GSD trajectory and checkpoints that resume exactly.
"""

from .dynamics import State, StepInfo, rotate_polarity, step
from .energy import energy_and_forces, energy_of, heterotypic
from .initial import assign_types, initial_state, lattice
from .minimize import MinimizeResult, minimize
from .observables import demixing, mean_square_displacement
from .params import SimParams
from .run import Simulation

__all__ = [
    "MinimizeResult", "SimParams", "Simulation", "State", "StepInfo", "assign_types", "demixing",
    "energy_and_forces", "energy_of", "heterotypic", "initial_state", "lattice",
    "mean_square_displacement", "minimize", "rotate_polarity", "step",
]
