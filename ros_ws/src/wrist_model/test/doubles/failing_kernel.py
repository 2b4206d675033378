"""Test double: a stand-in for ``wrist_model.compiled.kinematics`` that numba refuses to compile (a typing
error on its first call), to see how a process copes with a kernel that does not compile. Not product code.
"""

import numba


@numba.njit(cache=False)
def kinematics_that_does_not_compile(
    q, directions, h, Phi_zanna, xi_star_zanna, magnus_c, below, tables, g, J, J_dot
):
    return q.no_such_attribute  # numba's typing fails here: TypingError
