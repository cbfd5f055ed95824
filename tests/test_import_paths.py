"""The flat module paths of earlier versions still import, as the modules at their new homes,
and importing one never replaces a function of the package (``ikgen.classify``, ``ikgen.follow``)."""

import subprocess
import sys

import pytest

import ikgen

OLD = sorted(ikgen._MOVED)


@pytest.mark.parametrize("old", OLD)
def test_old_module_path_is_the_new_module(old):
    # a fresh interpreter: this one has imported most modules already
    code = (f"import importlib, ikgen; f = {{k: getattr(ikgen, k) for k in ikgen.__all__}}\n"
            f"m = importlib.import_module('ikgen.{old}')\n"
            f"assert m is importlib.import_module(ikgen._MOVED['{old}']), m\n"
            f"assert m.__spec__.name == ikgen._MOVED['{old}'], m.__spec__\n"
            f"assert {{k: getattr(ikgen, k) for k in ikgen.__all__}} == f, 'a public name changed'\n"
            f"exec('from ikgen.{old} import *')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_names_users_import_from_old_paths():
    code = ("import ikgen.classify, ikgen.follow, ikgen.scurve, ikgen.paths\n"
            "from ikgen import urdf, robotfile, scurve, paths\n"
            "from ikgen.classify import Plan, Step, classify, _jacobian_rank\n"
            "from ikgen.paths import Line, Arc, load_path\n"
            "from ikgen.build import C_FLAGS, cache_dir\n"
            "from ikgen.model import dh_matrix\n"
            "from ikgen.structure import axis_relations\n"
            "assert callable(ikgen.classify) and callable(ikgen.follow)\n"
            "assert ikgen.classify(ikgen.load('ur5')).max_solutions == 8\n"
            "assert urdf is ikgen.robot.urdf and scurve.law\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such"):
        ikgen.no_such
