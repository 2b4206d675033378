"""``Workspace``: what the evaluation of a rod model writes (Pinocchio's Data), one per caller.

A ``RodModel`` is immutable once built and shared; the compiled kernels still need arrays to write the poses
and Jacobians of every node into while they run (and the point wrenches are added from them afterwards).
Those live here, not on the model: ``model.workspace()`` makes one that fits the model, an integrator keeps
its own, and a call given none allocates one (two small arrays: about a microsecond).
"""

from __future__ import annotations

import numpy as np


class Workspace:
    """The poses g (N, 4, 4) and body Jacobians J (N, 6, n) at the N grid nodes of one model evaluation.

    Not to be shared between threads: a kernel writes into it without the GIL."""

    __slots__ = ("J", "g")

    def __init__(self, n_nodes: int, n_dof: int) -> None:
        self.g = np.empty((n_nodes, 4, 4))
        self.J = np.empty((n_nodes, 6, n_dof))

    def fits(self, model) -> bool:
        """Whether this workspace has the shape ``model``'s kernels write (its nodes and DOF)."""
        return self.J.shape == (model.grid.n_nodes, 6, model.n_dof)

    def check(self, model) -> Workspace:
        """This workspace if it fits ``model``, else ValueError (a kernel would write past its arrays)."""
        if not self.fits(model):
            raise ValueError(
                f"workspace of {self.J.shape[0]} nodes and {self.J.shape[2]} DOF used with a model of "
                f"{model.grid.n_nodes} nodes and {model.n_dof} DOF: make one with model.workspace()"
            )
        return self
