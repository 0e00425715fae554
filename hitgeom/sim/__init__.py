"""The paper's 3D Voronoi model with heterotypic interfacial tension.

- :func:`energy_and_forces`: energy (paper eq. 1) and analytic forces; :func:`energy_of` the
  energy of a tessellation (optionally with the tension on chosen facets), :func:`cell_energies`
  each cell's shape and volume part.
- :class:`SimParams`: validated parameters, loadable from TOML.
- :class:`State`, :func:`step`: overdamped self-propelled dynamics as a pure step function.
- :func:`minimize`: FIRE, CG, L-BFGS, steepest descent and minimisation at fixed topology to a
  stated force tolerance; :func:`fire` and :func:`steepest_descent` minimise any objective,
  :class:`VoronoiObjective` is the model's energy as one.
- :func:`initial_state` (a :class:`State` from params and a seed), :func:`initial_configuration`,
  :func:`lattice`, :func:`assign_types`: the paper's initial states; :func:`dynamics_generator`
  the random stream a run steps with.
- :func:`save_state`, :func:`load_state`: states and configurations as npz files.
- :class:`Simulation`: a run with logs, a GSD trajectory and checkpoints that resume exactly.
"""

from .dynamics import State, StepInfo, rotate_polarity, step
from .energy import cell_energies, energy_and_forces, energy_of, heterotypic
from .initial import assign_types, dynamics_generator, initial_configuration, initial_state, lattice
from .io import load_state, save_state
from .minimize import FireResult, MinimizeResult, VoronoiObjective, fire, minimize, steepest_descent
from .observables import demixing, mean_square_displacement
from .params import SimParams
from .run import Simulation

__all__ = [
    "FireResult", "MinimizeResult", "SimParams", "Simulation", "State", "StepInfo", "VoronoiObjective",
    "assign_types", "cell_energies", "demixing", "dynamics_generator", "energy_and_forces", "energy_of", "fire",
    "heterotypic", "initial_configuration", "initial_state", "lattice", "load_state",
    "mean_square_displacement", "minimize", "rotate_polarity", "save_state", "steepest_descent", "step",
]
