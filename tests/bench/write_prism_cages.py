#!/usr/bin/python3
"""Writes the accuracy benches' prism cages (adaptive_accuracy.CAGES: the L and U prisms) as
NAME.obj into the directory given, for the shell benches that bake them."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "nightly"))
from adaptive_accuracy import CAGES  # noqa: E402
from synthetic_cages import extrude, write_obj  # noqa: E402

for name, (poly, thick) in CAGES.items():
    V, F = extrude(poly, thick)
    write_obj(os.path.join(sys.argv[1], name + ".obj"), V, F)
