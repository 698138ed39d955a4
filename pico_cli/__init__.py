"""The ``pico`` command: the composition root that wires the simulator to the controller.

It is the only package that imports both ``sim`` and the controller
(``pico_bt``, ``trees``, ``fsm``); they meet at :mod:`pico_bt.robot.io`.
"""
