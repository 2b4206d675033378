"""wrist_model.process.start: a stop while a node starts, or inside a C call, is a stop; a failure is not."""

import sys
import types

import pytest

from wrist_model import process


def _module(main):
    module = types.ModuleType("process_test_double")
    module.main = main
    sys.modules["process_test_double"] = module
    return "process_test_double:main"


def test_a_keyboard_interrupt_turned_into_another_error_is_a_stop():
    def main(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as interrupt:
            raise TypeError("Unable to convert function return value to a Python type!") from interrupt

    with pytest.raises(SystemExit) as stopped:
        process.start(_module(main))
    assert stopped.value.code == 0


def test_a_handle_on_a_context_shut_down_is_a_stop():
    class RCLError(RuntimeError):
        pass

    def main(args):
        raise RCLError("failed to create service: rcl node's context is invalid")

    with pytest.raises(SystemExit) as stopped:
        process.start(_module(main))
    assert stopped.value.code == 0


def test_any_other_failure_goes_through():
    def main(args):
        raise TypeError("a real bug")

    with pytest.raises(TypeError, match="a real bug"):
        process.start(_module(main))
