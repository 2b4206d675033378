"""The package's node executables (setup.py console_scripts): see ``wrist_model.process``."""

from wrist_model.process import start


def model_node() -> None:
    start("wrist_model.model_node:main")
