"""skfgrow: large growth deformations of thin tissue with triangular solid-shells.

Public API::

    from skfgrow import Shell, LinearElastic, solve_static
"""
from .shell.geometry import Shell
from .shell.material import LinearElastic
from .shell.kernels import Formulation, FORMULATIONS
from .dynamics import solve_static, BackwardEuler, ShellOperators

__all__ = ["Shell", "LinearElastic", "solve_static", "BackwardEuler", "ShellOperators",
           "Formulation", "FORMULATIONS"]
__version__ = "0.1.0"
