"""Package list for setuptools (the rest of the configuration is in pyproject.toml).

``udewalk.robot_data`` is the repository's ``robots/`` folder (spec files and URDFs,
mapped in ``[tool.setuptools.package-dir]``); ``find_packages`` finds the rest.
"""

from setuptools import find_packages, setup

setup(packages=[*find_packages("src"), "udewalk.robot_data"])
