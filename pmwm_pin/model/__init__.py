"""The model and its kinematics: :class:`PmwmModel` and the closed-chain maths on it.

``core`` (the loaded model), ``kinematics`` (closed form), ``poses``, ``closure``,
``proximity``, ``collision``, ``template``, ``position``, ``jacobian``, ``statics``, ``drives``.
"""
