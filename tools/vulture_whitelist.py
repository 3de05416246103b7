"""Names vulture reports as unused that are used: read by other programs or by users.

``tests/test_layers.py`` runs vulture over the package, with the tests, tools, benchmarks
and notebooks as its users and this file: a name reported in the package is dead code.
Each name here says why it is not.
"""

# the package's lazy attributes (module __getattr__ / __dir__, PEP 562)
__getattr__  # noqa
__dir__  # noqa

# results' fields, read by users and written into summary.json through dataclasses.asdict
det_K  # noqa  (jacobian.JacobianReport)
length_scale  # noqa  (jacobian.JacobianReport)
coordinates  # noqa  (statics.CentralAxisWrench)
min_sigma_parallel_desired  # noqa  (workspace.singular.SingularityReport, and below)
min_sigma_serial_desired  # noqa
where_min_parallel  # noqa
where_min_serial  # noqa
singular_points_desired  # noqa
singular_points_workspace  # noqa
nearest_parallel  # noqa
nearest_parallel_distance  # noqa
min_sigma_parallel_box  # noqa
where_min_parallel_box  # noqa
samples_desired  # noqa
min_sigma_J_desired  # noqa
max_cond_J_desired  # noqa

# attributes other libraries read
_ = None
_.fusestatic  # noqa  (MuJoCo's compiler options, set on its spec in mjcf.py)
_.discardvisual  # noqa
_.inertiafromgeom  # noqa
_.balanceinertia  # noqa
_.integrator  # noqa  (MuJoCo's option, set on its spec in mjcf.py)
_.disableactuator  # noqa  (MuJoCo's option: the simulation's engine turns the servos off)
_.constraint_datas  # noqa  (PmwmModel: Pinocchio's constraint datas, for users)
_.df_path  # noqa  (example-robot-data's loader reads it, registry.py)
