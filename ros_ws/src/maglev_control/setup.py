from setuptools import find_packages, setup

PACKAGE = "maglev_control"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["params/*.yaml", "data/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="maglev toolkit developers",
    maintainer_email="maglev@example.org",
    description=(
        "Controller laws (PD, LQR, H-infinity, mu), their design and analysis, and the controller node that swaps them at runtime through its controller parameter."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "controller = maglev_plant.entry:controller"
        ]
    },
)
