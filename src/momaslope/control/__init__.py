"""Controllers: the task-space law written once (eqs. 11, 17), the neural-fuzzy system (eqs. 10, 14, 16, 19),
the ANFC and its baselines, and the design of the NFS's initial parameters."""

from momaslope._lazy import lazy_exports

#: Every public name and the module that defines it (imported on first use).
_EXPORTS = {
    "ANFC": ".anfc",
    "ComputedTorque": ".baselines",
    "ControlOutput": ".protocol",
    "Controller": ".protocol",
    "DEFAULT_INPUTS": ".anfc",
    "INPUT_BLOCKS": ".anfc",
    "NeuralFuzzySystem": ".nfs",
    "NullSpaceController": ".null_space",
    "Reference": "..reference",
    "SlidingMode": ".baselines",
    "TaskSpaceController": ".task_space",
    "TaskSpacePID": ".baselines",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
