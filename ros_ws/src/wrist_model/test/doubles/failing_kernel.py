"""Test double: a stand-in for ``wrist_model.compiled.kinematics`` that numba refuses to compile (a typing
error on its first call), to see how a process copes with a kernel that does not compile. Not product code.
It takes whatever arguments the real kernel takes, so that the failure is numba's typing, not a call with
the wrong number of arguments.
"""

import numba


@numba.njit(cache=False)
def kinematics_that_does_not_compile(*args):
    return args[0].no_such_attribute  # numba's typing fails here: TypingError
