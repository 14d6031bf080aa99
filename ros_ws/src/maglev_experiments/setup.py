from glob import glob

from setuptools import find_packages, setup

PACKAGE = "maglev_experiments"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["params/*.yaml", "data/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/launch", sorted(glob("launch/*.launch.xml"))),
        ("share/" + PACKAGE + "/foxglove", sorted(glob("foxglove/*.json"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="maglev toolkit developers",
    maintainer_email="maglev@example.org",
    description=(
        "Experiment protocols (harmonic, sweep, impulse, step), the experiment and recorder nodes, bag analysis, periodic-orbit analysis and the maglev command-line tool."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "experiment = maglev_plant.entry:experiment",
            "recorder = maglev_plant.entry:recorder",
            "maglev = maglev_experiments.cli.main:main"
        ],
        # Each paper's mu problems, registered into maglev_control.robust's problem registry.
        "maglev.mu_problems": [
            "hata1998 = maglev_experiments.repro.hata1998.problem",
            "hasegawa2006 = maglev_experiments.repro.hasegawa2006.problem",
        ],
    },
)
