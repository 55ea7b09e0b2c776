"""Install weaver-sandbox: ``pip install -e .`` (add ``[test]`` for the test suite)."""

from setuptools import find_packages, setup

#: Top-level data folders and the files of each that a wheel carries.
DATA_FOLDERS = {"scenarios": "*.yaml", "urdf": "*.urdf", "sweeps": "*.yaml"}
DATA_PACKAGES = [f"weaver_sandbox.assets.{folder}" for folder in DATA_FOLDERS]

setup(
    name="weaver-sandbox",
    version="0.1.0",
    description="Simulate, compare and drive the 30-DoF hexapod Weaver (IROS 2016) on PyBullet and Dynamixel servos",
    long_description=open("README.md", encoding="utf-8").read(),
    long_description_content_type="text/markdown",
    python_requires=">=3.10",
    # The top-level data folders ship inside the package as weaver_sandbox/assets/<folder>/ (found there by
    # weaver_sandbox.assets.data_dir), so a wheel runs `weaver run flat` from any folder.
    packages=[*find_packages(include=["weaver_sandbox", "weaver_sandbox.*"]), *DATA_PACKAGES],
    package_dir={f"weaver_sandbox.assets.{folder}": folder for folder in DATA_FOLDERS},
    # viewer_assets: the page template and script of weaver view
    package_data={"weaver_sandbox": ["py.typed"], "weaver_sandbox.hardware": ["weaver.yaml"],
                  "weaver_sandbox.viz": ["viewer_assets/*"],
                  **{f"weaver_sandbox.assets.{folder}": [pattern] for folder, pattern in DATA_FOLDERS.items()}},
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
                 "mypy>=2.5",  # 2.5: the version that reports 0 errors (D-140)
                 "jupytext>=1.16", "nbformat>=5.9", "nbclient>=0.10", "ipykernel>=6.29", "gymnasium>=1.0", "cma>=3.3"],
        # the tutorials as notebooks: jupytext pairs tutorials/NN_x.py with a notebook, ipykernel runs it,
        # nbclient executes one headless (jupytext --execute); bring your own front end (JupyterLab, VS Code)
        "notebooks": ["jupytext>=1.16", "nbformat>=5.9", "nbclient>=0.10", "ipykernel>=6.29"],
        # weaver_sandbox.envs: the Gymnasium environment; cma: tutorial 11's CMA-ES impedance search
        "gym": ["gymnasium>=1.0", "cma>=3.3"],
        "dask": ["dask[distributed]>=2024.1"],
        "video": ["imageio>=2.30", "imageio-ffmpeg>=0.4"],  # MP4 output of weaver run --video (GIF needs none)
        # weaver view: meshcat's bundled three.js viewer inlined into the page; playwright drives the system
        # Chromium in the page's tests (tests/viz/test_viewer.py)
        "view": ["meshcat>=0.3.2", "playwright>=1.40"],
    },
    entry_points={
        "console_scripts": ["weaver = weaver_sandbox.entry:main"],
    },
)
