"""The robots' actuator limits lifted, for the tests of a law's theory.

A Lyapunov rate, an observer's first-order response, exact identification or an idle anti-windup hold for an
actuator that gives what the law asks; the bundled robots' torque limits (their scenarios' ``limits`` notes) cut
the high-gain transients of their first tenths of a second. These tests check the theory, so they lift them on the
truth; a law that reads the limits of its model (PID's anti-windup) has them lifted there too.
"""

UNLIMITED = [("plant.torque_limit", "none")]
UNLIMITED_MODEL = [("controller.model.torque_limit", "none")]
