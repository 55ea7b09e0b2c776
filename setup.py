"""Install weaver-sandbox: ``pip install -e .`` (add ``[test]`` for the test suite)."""

from setuptools import find_packages, setup

setup(
    name="weaver-sandbox",
    version="0.1.0",
    description="Simulate, compare and drive the 30-DoF hexapod Weaver (IROS 2016) on PyBullet and Dynamixel servos",
    long_description=open("README.md", encoding="utf-8").read(),
    long_description_content_type="text/markdown",
    python_requires=">=3.10",
    packages=find_packages(include=["weaver_sandbox", "weaver_sandbox.*"]),
    include_package_data=True,
    install_requires=[
        "numpy>=1.24",
        "scipy>=1.10",
        "matplotlib>=3.7",
        "control>=0.10",
        "pybullet>=3.2.5",
        "dynamixel-sdk>=4.0.5",
        "pyserial>=3.5",
        "click>=8.1",
        "pyyaml>=6.0",
        "pydantic>=2.5",
        "tqdm>=4.66",
    ],
    extras_require={
        "test": ["pytest>=8", "pytest-xdist>=3.5", "hypothesis>=6.100", "ruff>=0.5", "import-linter>=2.1",
                 "mypy>=1.10", "jupytext>=1.16", "nbformat>=5.9", "nbclient>=0.10", "ipykernel>=6.29"],
        # the tutorials as notebooks: jupytext pairs tutorials/NN_x.py with a notebook, ipykernel runs it,
        # nbclient executes one headless (jupytext --execute); bring your own front end (JupyterLab, VS Code)
        "notebooks": ["jupytext>=1.16", "nbformat>=5.9", "nbclient>=0.10", "ipykernel>=6.29"],
        "dask": ["dask[distributed]>=2024.1"],
        "video": ["imageio>=2.30", "imageio-ffmpeg>=0.4"],  # MP4 output of weaver run --video (GIF needs none)
    },
    entry_points={
        "console_scripts": ["weaver = weaver_sandbox.entry:main"],
    },
)
