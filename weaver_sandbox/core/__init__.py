"""The numpy core of weaver-sandbox: robot, kinematics, gait, controllers, estimation, metrics.

Nothing in this package imports PyBullet or dynamixel-sdk (``tests/repo/test_layers.py`` checks it);
``analysis`` is the one module that uses python-control. Backends (``weaver_sandbox.sim``,
``weaver_sandbox.hardware``) implement :class:`weaver_sandbox.core.interface.RobotInterface`.
"""
