"""Robots the tests borrow from example-robot-data."""


def erd_urdf_path(name: str) -> str:
    """Path of an example-robot-data URDF, found as notebooks/03-your-urdf.ipynb does (the data
    ships with the package: nothing is downloaded)."""
    import os

    from example_robot_data.robots_loader import ROBOTS
    from example_robot_data.utils import getModelPath

    loader = ROBOTS[name]
    sub = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    return os.path.normpath(os.path.join(getModelPath(sub), sub))
