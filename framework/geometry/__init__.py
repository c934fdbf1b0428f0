"""Geometry: shapes that answer "is this point inside" and "sample me at dx", their YAML
forms, outline files, and the checks a built geometry must pass.

Python users build bodies from the same shapes the ``bodies`` case reads from YAML::

    from hydrosph.geometry import Rectangle, Subtract, Walls
    tank = Rectangle(0.0, 0.0, 0.6, 0.4)
    water = Subtract(Rectangle(0.0, 0.0, 0.6, 0.2), Rectangle(0.29, 0.0, 0.31, 0.1))
    x = water.sample(dx=0.005)                       # (n, 2) particle positions [m]
    walls = Walls(tank, layers=3, dx=0.005, open=["top"]).sample(0.005)
"""

from .shapes import (LATTICES, SIDES, Annulus, Circle, Polygon, Rectangle, Shape, Subtract,
                     Union, Walls, cell_volume, lattice_sites)

__all__ = ["Shape", "Rectangle", "Annulus", "Circle", "Polygon", "Union", "Subtract", "Walls",
           "lattice_sites", "cell_volume", "SIDES", "LATTICES"]
