"""The robots' fisheye cameras (SPEC 2, paper III-A).

- ``lens``: Kannala-Brandt (default) and OCamCalib lens models, ``calib_results.txt`` I/O.
- ``calibration``: per-pixel rays, ground points and areas, BZ, avoidance zones, gripper
  sample, computed once per camera config (``calibration_for``).
- ``render_tables``: the renderer's static tables of a calibration (``render_tables_for``).
- ``thresholds``: tau_match / tau_no_match derived by the paper's rule.
- ``render``: the compiled label renderer (all robots of a step in one call).
- ``measure``: the compiled per-frame measurements (blobs, zone and BZ counts).
- the label codes are ``patchsort.labels`` (shared with the local map, on the ground floor).
- ``sensor``: label images -> one ``Percept`` per robot (``Sensor``).
- ``occupancy``: the compiled local-map kernel (label images -> ``LocalMap``).
"""
