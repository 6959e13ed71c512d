"""The robots' fisheye cameras (SPEC 2, paper III-A), lowest layer first.

- ``threads``: how many threads the compiled kernels run on (one unless asked).
- ``lens``: Kannala-Brandt (default) and OCamCalib lens models, ``calib_results.txt`` I/O.
- ``zones``: the image regions defined on the floor (BZ: what the paper's camera images
  in its rows 76-90) and pixel distances as angles, for any lens, size or aspect.
- ``calibration``: per-pixel rays, ground points and areas, BZ, avoidance zones, gripper
  sample, and the zone bits the counts are kept by.
- ``measure``: the compiled per-frame measurements (blobs, zone and BZ counts).
- ``render_tables``: the renderer's static tables of a calibration and its parameters.
- ``render``: the compiled label renderer (all robots of a step in one call).
- ``look``: the surface image of a render (a puck's top or side, the own body), what the
  photo-like pictures are coloured from; made only when a picture is asked for.
- ``thresholds``: tau_match / tau_no_match derived by the paper's rule.
- ``puck_area``: a lone puck's blob area by range (how the code's controllers count pucks).
- ``occupancy``: the compiled local-map kernel (label images -> ``LocalMap``).
- ``cache``: ``camera_for(config)``, the one cache: a config's ``Camera`` (calibration,
  tables, thresholds, puck areas, map tables), built once per camera config.
- ``facts``: the controllers' ``SensorFacts`` (thresholds, lone-puck areas) of a camera.
- ``segment``: photos -> label images (colour model in CIELAB, the real gripper's masks).
- ``sensor``: label images -> one ``Percept`` per robot (``Sensor``).

The label codes are ``patchsort.labels`` (shared with the local map, on the ground floor).
No module here imports one listed after it, nor anything above the camera.
"""
