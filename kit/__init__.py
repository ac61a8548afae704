"""kit: a teaching kit and discrete-event simulator for sonar mapping robots.

It reproduces Achour, Toumi and M'sirdi, "Building environment maps using
neural networks": one ultrasonic sensor swept by two stepper motors, probability
profiles on a grid of cells fused by a Bayes rule with a hysteresis comparator,
and two small neural nets, NN1 to steer the robot and NN2 to classify the cells.
"""

__version__ = "0.1.0"
