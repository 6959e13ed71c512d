"""Pictures for people: from states and label images to RGB arrays.

The same drawings serve ``snapshot``, the live viewer, videos and the report's layout
figures: ``world`` (the table from above), ``camera`` (a robot's view with its zones and
blobs), ``frame`` (the viewer's and the recordings' whole picture of a running
simulation), ``palette`` (the colours); and the two ways a person watches a running trial,
``viewer`` (the live window, pygame imported when one opens) and ``video`` (frames written
to mp4, GIF or PNG). The drawings use PIL only; nothing here is imported by the simulation
core.
"""
