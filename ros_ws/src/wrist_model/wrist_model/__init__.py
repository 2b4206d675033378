"""GVS Cosserat-rod model of the soft continuum wrist (ROS-free library; DESIGN.md §4).

``from wrist_model import RodModel, WristModel``. The package imports no ROS module; only
``wrist_model.model_node`` does.
"""

from importlib import import_module

__all__ = ["Dynamics", "RodModel", "StaticsConvergenceError", "WristDescription", "WristModel"]
_HOME = {
    "Dynamics": ".dynamics",
    "RodModel": ".rod",
    "StaticsConvergenceError": ".statics",
    "WristDescription": ".description",
    "WristModel": ".wrist",
}


def __getattr__(name: str):
    # Lazily: ``wrist_model.description`` (the geometry a tracker or a driver needs) must not load the GVS
    # code and numba with it.
    if name in _HOME:
        return getattr(import_module(_HOME[name], __name__), name)
    raise AttributeError(f"module 'wrist_model' has no attribute {name!r}")
