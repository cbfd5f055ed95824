"""ikgen: closed-form inverse-kinematics solvers generated from a robot's DH table.

The package is laid out along the pipeline:

* ``ikgen.robot``   - the robot model, robot files, URDF conversion, the built-in robots;
* ``ikgen.method``  - the paper's method: structure, plans, the classifier and its basic problems;
* ``ikgen.codegen`` - lowering a plan to straight-line IR, and rendering it per backend;
* ``ikgen.runtime`` - compiling and loading a generated solver into Python;
* ``ikgen.motion``  - S-curves, Cartesian paths, following and tracking them;
* ``ikgen.cli``     - the ``ikgen`` command.
"""

import importlib as _importlib
import importlib.abc as _abc
import importlib.util as _util
import sys as _sys
import types as _types

from .errors import IkgenError, MotionError, NoClosedForm, RobotError
from .robot.model import Calibration, Joint, Robot, normalize_name, transform
from .robot.robotfile import load
from .method.classify import Plan, Step, classify
from .codegen.generate import generate
from .runtime.compile import compile
from .runtime.poses import nearest_pose
from .motion.follow import Trajectory, follow
from .method.structure import Tolerance

from ._version import __version__

# Module paths of the flat layout that programs may import (``import ikgen.scurve``,
# ``from ikgen.paths import Line``): each is the module at its new home, loaded on first use.
_MOVED = {
    "model": "ikgen.robot.model",
    "robotfile": "ikgen.robot.robotfile",
    "urdf": "ikgen.robot.urdf",
    "structure": "ikgen.method.structure",
    "classify": "ikgen.method.classify",
    "lower": "ikgen.codegen.lower",
    "ir": "ikgen.codegen.ir",
    "emit": "ikgen.codegen.render",
    "build": "ikgen.runtime.compile",
    "scurve": "ikgen.motion.scurve",
    "paths": "ikgen.motion.paths",
    "follow": "ikgen.motion.follow",
    "track": "ikgen.motion.track",
    "plot": "ikgen.motion.plot",
}


class _MovedModules(_abc.MetaPathFinder, _abc.Loader):
    """Resolves ``ikgen.<old name>`` to the module that now holds it (the same module object)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname.startswith("ikgen.") and fullname[len("ikgen."):] in _MOVED:
            return _util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        module = _importlib.import_module(_MOVED[spec.name[len("ikgen."):]])
        spec.loader_state = (module.__spec__, module.__loader__)
        return module

    def exec_module(self, module):
        # the import system gave the module this alias's spec: give it back its own
        module.__spec__, module.__loader__ = module.__spec__.loader_state


if not any(isinstance(f, _MovedModules) for f in _sys.meta_path):
    _sys.meta_path.append(_MovedModules())


class _Package(_types.ModuleType):
    """``ikgen`` itself. Importing a submodule binds it as an attribute of its package, so
    ``import ikgen.classify`` (an old module path) would replace the function
    ``ikgen.classify`` with the module: the package keeps its functions."""

    def __setattr__(self, name, value):
        if name in _MOVED and isinstance(value, _types.ModuleType) and callable(self.__dict__.get(name)):
            return
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package


def __getattr__(name: str):
    # ``ikgen.urdf`` and the other old module names as attributes: ``from ikgen import urdf``
    if name in _MOVED:
        return _importlib.import_module(_MOVED[name])
    raise AttributeError(f"module 'ikgen' has no attribute {name!r}")


__all__ = ["IkgenError", "MotionError", "NoClosedForm", "RobotError", "Calibration", "Joint", "Robot", "normalize_name",
           "transform", "load", "Plan", "Step", "classify", "generate", "compile", "nearest_pose", "Tolerance",
           "Trajectory", "follow", "__version__"]
