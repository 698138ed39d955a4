"""Building a pytransitions machine from a declaration: :func:`pico_bt.common.machines.make_machine`.

The builder lives in ``pico_bt/common/`` so that the skills' own phase
machines (inside ``pico_bt``, which may not import ``fsm``) are built by the
same code as the planning machines; this module keeps the name the planning
machines have always imported.
"""
from __future__ import annotations

from pico_bt.common.machines import make_machine

__all__ = ["make_machine"]
