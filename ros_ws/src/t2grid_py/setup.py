from setuptools import setup

setup(
    name="t2grid_py",
    version="0.1.0",
    packages=["t2grid_py"],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/t2grid_py"]),
        ("share/t2grid_py", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="rclpy scripts for t2grid",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plot_bag = t2grid_py.plot_bag:main",
            "drive = t2grid_py.drive:main",
            "live_plot = t2grid_py.live_plot:main",
        ]
    },
)
