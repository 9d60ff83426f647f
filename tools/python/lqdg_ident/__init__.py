"""lqdg-ident: the rig's parameters from a recorded flight (docs/identification.md).

Per axis: the inertia, the viscous bearing friction, the rotor time constant, the torque
scale of the thrust/drag coefficients, and the loop's measurement delay, by equation-error
least squares on the rigid-body equations with the rotor speeds, refined by output error
(scipy.optimize.least_squares) on the measured rates and angles; 95 % intervals from the
Jacobian and the residual variance. The method follows Klein & Morelli, *Aircraft System
Identification: Theory and Practice* (AIAA 2006), chapters 5 (equation error) and 6 (output
error).
"""
__version__ = "0.1.0"
