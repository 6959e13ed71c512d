"""Speed figures against references measured in the same run (``patchsort bench``).

Every module measures one part and reports medians of repetitions with their range, and
ratios to a reference timed in the same process, the same way (a busy machine slows both
alike, so the ratio means something where an absolute figure does not):

- ``steps``: the simulator's control steps per second against the physics-only ceiling and
  the Enki peer, the split of a step, scaling with robots and pucks, start-up;
- ``peer``: finding and running the Enki peer (its script is package data,
  ``patchsort/data/enki_peer.py``);
- ``env``: the environment's step against ``Simulation.step`` (needs the ``rl`` extra);
- ``camera``: a robot frame's cost by resolution and puck count, against a physics step;
- ``localmap``: the local-map kernel and VFH+ per robot frame, against vision;
- ``video``: recording (``run`` with and without ``--video``) and the live viewer (needs
  the ``viz`` extra);
- ``timing``: what they time with (CPU-time medians, states of a trial, the machine).

Nothing here is imported by the simulation; ``patchsort.commands.bench`` is the front.
"""
