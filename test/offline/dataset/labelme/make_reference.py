#!/usr/bin/python3
"""Writes NAME.reference.png beside each NAME.json of this folder with labelme's own
rasteriser, labelme.utils.shapes_to_label (Debian's labelme, 5.1.1 on Debian 12): the reference
that test_labelme.cpp holds `ir_terrain labels import` to. Lines, line strips and points are left
out, as the import leaves them out (they mark no area).

    apt-get install labelme && test/offline/dataset/labelme/make_reference.py
"""
import json
import pathlib

import labelme.utils
import numpy as np
import PIL.Image

VALUES = {"unlabelled": 0, "grass": 1, "trees": 2, "road": 3}
AREAS = ("polygon", "rectangle", "circle")

here = pathlib.Path(__file__).resolve().parent
for path in sorted(here.glob("*.json")):
    data = json.loads(path.read_text())
    size = (data["imageHeight"], data["imageWidth"])
    shapes = [s for s in data["shapes"] if (s.get("shape_type") or "polygon") in AREAS]
    labels, _ = labelme.utils.shapes_to_label(size, shapes, VALUES)
    out = path.with_suffix(".reference.png")
    PIL.Image.fromarray(labels.astype(np.uint8)).save(out)
    print(f"{out.name}: labelme {labelme.__version__}, {len(shapes)} shapes")
