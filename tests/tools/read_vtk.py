#!/usr/bin/python3
"""Reads a .vtp or .pvd file with VTK 9 (python3-vtk9) and prints it as JSON.

Used by tests/unit/test_pictures_vtk.cpp to check that wetsilo's VTK files are
readable by a real VTK reader, not only by our own expectations.

  read_vtk.py FILE.vtp  -> {"n_points", "n_cells", "points": [[x, y, z]...],
                            "point_data": {name: [...]}, "cell_data": {...},
                            "field_data": {...}, "cells": [[ids]...]}
  read_vtk.py FILE.pvd  -> {"datasets": [{"timestep", "part", "file",
                            "n_points", "n_cells"}...]}  (each file read too)
Exit status 2 if VTK reports an error or the file holds no data set.
"""
import json
import os
import sys
import xml.etree.ElementTree as ET

from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader


class ErrorObserver:
    def __init__(self):
        self.messages = []

    def __call__(self, obj, event):
        self.messages.append(event)


def array_values(arr):
    n, c = arr.GetNumberOfTuples(), arr.GetNumberOfComponents()
    if c == 1:
        return [arr.GetValue(i) for i in range(n)]
    return [list(arr.GetTuple(i)) for i in range(n)]


def read_vtp(path):
    reader = vtkXMLPolyDataReader()
    errors = ErrorObserver()
    reader.AddObserver(vtkCommand.ErrorEvent, errors)
    reader.GetExecutive().AddObserver(vtkCommand.ErrorEvent, errors)
    reader.SetFileName(path)
    reader.Update()
    data = reader.GetOutput()
    if errors.messages or data is None or reader.GetErrorCode() != 0:
        print(f"read_vtk.py: VTK could not read {path}", file=sys.stderr)
        sys.exit(2)
    pts = data.GetPoints()
    points = [list(pts.GetPoint(i)) for i in range(data.GetNumberOfPoints())] if pts else []
    cells = []
    for i in range(data.GetNumberOfCells()):
        ids = data.GetCell(i).GetPointIds()
        cells.append([ids.GetId(k) for k in range(ids.GetNumberOfIds())])

    def arrays(attrs):
        return {attrs.GetArrayName(k): array_values(attrs.GetArray(k))
                for k in range(attrs.GetNumberOfArrays()) if attrs.GetArray(k) is not None}

    return {
        "n_points": data.GetNumberOfPoints(),
        "n_cells": data.GetNumberOfCells(),
        "points": points,
        "cells": cells,
        "point_data": arrays(data.GetPointData()),
        "cell_data": arrays(data.GetCellData()),
        "field_data": arrays(data.GetFieldData()),
    }


def read_pvd(path):
    root = ET.parse(path).getroot()
    if root.get("type") != "Collection":
        print(f"read_vtk.py: {path} is not a VTK Collection", file=sys.stderr)
        sys.exit(2)
    base = os.path.dirname(os.path.abspath(path))
    out = []
    for ds in root.iter("DataSet"):
        d = read_vtp(os.path.join(base, ds.get("file")))
        out.append({"timestep": float(ds.get("timestep")), "part": int(ds.get("part", "0")),
                    "file": ds.get("file"), "n_points": d["n_points"], "n_cells": d["n_cells"]})
    return {"datasets": out}


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(1)
    path = sys.argv[1]
    result = read_pvd(path) if path.endswith(".pvd") else read_vtp(path)
    json.dump(result, sys.stdout)


if __name__ == "__main__":
    main()
