from glob import glob

from setuptools import find_packages, setup

PACKAGE = "maglev_plant"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["params/*.yaml", "data/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", sorted(glob("config/*.yaml"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="maglev toolkit developers",
    maintainer_email="maglev@example.org",
    description=(
        "Nonlinear maglev plant models (steel ball, thin steel plate) and the plant node that integrates them and publishes gap, coil current, state, events and /clock."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant = maglev_plant.entry:plant"
        ]
    },
)
